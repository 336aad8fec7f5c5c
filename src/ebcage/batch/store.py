"""The results folder of a batch: Parquet tables written incrementally and atomically.

Layout of ``results/`` (everything a reader needs; only this module writes it)::

    batch.json          the batch as last run: {"ebcage", "name", "spec", "base_dir", "jobs": [
                        {"id", "seed", "content", "params", "base_dir"}, ...]} (jobs in batch order)
    jobs.parquet        the jobs table, one row per job (see JOB_COLUMNS; plus one column per grid key)
    cages.parquet       the cages table, one row per cage of a finished job (see CAGE_COLUMNS)
    parts/              rows not yet merged into the two tables: jobs-<n>.parquet, cages-<n>.parquet
    jobs/<job_id>.json  the full result of each job: {"job", "status", "result" (the ebcage result
                        JSON of `ebcage synth --out`), "simulation", "timings", "attempt_id"} or, when
                        it failed, {"job", "status": "failed", "reason", "error", "detail"}

Every finished job is committed as one small part file (written to a temporary name and
renamed), so a killed batch loses at most the jobs in flight; parts are merged into the two
tables at the end of a run (and read together with them before).  A job may have several
rows over resumed runs (a failed one retried): the newest (``finished_at``) wins, and only
cages of that attempt (``attempt_id``) are kept.  Read the folder with :func:`load` and
:func:`load_cages` (pandas), or ``pyarrow.parquet.read_table`` after the run.

Jobs table columns: ``job_id``, ``status`` ("done" or "failed"), ``reason`` (failed: error,
soundness, timeout, memory, crashed, worker-died), ``error`` (one line), ``part``, ``gripper``,
``potential`` (specs as run, or files relative to the batch file), ``part_spec``, ``gripper_spec``
(the entries as the batch file lists them, before grid values), ``scene`` (a scene entry), the grid
values (one column per grid key, e.g. ``gripper.opening``), ``replicate``, ``seed``, ``samples``,
``analyses``, ``best_energy`` (the certified lower bound of the best cage; inf for a complete
cage, null when no cage), ``best_complete``, ``upper_bound`` (escape-path upper bound of the best
cage, with the ``upper`` analysis), ``cages``, ``complete_cages``, ``colliding``, ``sim_trials``,
``sim_rate``, ``sim_contradictions`` (with ``simulate``), ``time_synth``, ``time_upper``,
``time_simulate``, ``time_job`` (seconds), ``cpu_job`` (CPU seconds of the job's process
during the job, all its threads), ``worker``, ``attempt_id``, ``finished_at`` (UTC),
``result_path`` (relative to the folder).
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import uuid
from pathlib import Path
from typing import Any, Dict, Iterable, List, Optional, Union

from .._checks import need_extra
from .._files import is_file, lookup_error, read_json, write_bytes_atomic, write_text_atomic
from .._version import __version__
from ..errors import ParameterError

__all__ = ["Store", "load", "load_cages", "folder_files", "JOB_COLUMNS", "CAGE_COLUMNS", "VOLATILE_COLUMNS",
           "pyarrow_modules"]

JOB_COLUMNS = {
    "job_id": "string", "status": "string", "reason": "string", "error": "string", "part": "string",
    "gripper": "string", "part_spec": "string", "gripper_spec": "string", "potential": "string",
    "scene": "string", "replicate": "int64", "seed": "int64",
    "samples": "int64", "analyses": "string", "best_energy": "float64", "best_complete": "bool",
    "upper_bound": "float64", "cages": "int64", "complete_cages": "int64", "colliding": "int64",
    "sim_trials": "int64", "sim_rate": "float64", "sim_contradictions": "int64", "time_synth": "float64",
    "time_upper": "float64", "time_simulate": "float64", "time_job": "float64", "cpu_job": "float64",
    "worker": "string", "attempt_id": "string", "finished_at": "timestamp", "result_path": "string",
}
CAGE_COLUMNS = {
    "job_id": "string", "attempt_id": "string", "rank": "int64", "x": "float64", "y": "float64",
    "theta": "float64", "energy": "float64", "complete": "bool", "birth": "float64", "death": "float64",
    "upper": "float64", "angle": "float64", "normalized_energy": "float64",
}
#: The columns every reader of a folder uses (checked in each table read).
_KEY_JOB_COLUMNS = {k: JOB_COLUMNS[k] for k in ("job_id", "status", "seed", "attempt_id", "finished_at")}
_KEY_CAGE_COLUMNS = {k: CAGE_COLUMNS[k] for k in ("job_id", "attempt_id", "rank")}
#: Columns that differ between two runs of the same batch (times, where and when it ran).
VOLATILE_COLUMNS = ("time_synth", "time_upper", "time_simulate", "time_job", "cpu_job", "worker", "attempt_id",
                    "finished_at")


def pyarrow_modules():
    """``(pyarrow, pyarrow.parquet, pandas)``, or a clear error naming the extra."""
    pandas = need_extra("pandas", "batch", "batch results")
    pyarrow = need_extra("pyarrow", "batch", "batch results")
    return pyarrow, need_extra("pyarrow.parquet", "batch", "batch results", package="pyarrow"), pandas


def _arrow_type(pa, name: str):
    return {"string": pa.string(), "int64": pa.int64(), "float64": pa.float64(), "bool": pa.bool_(),
            "timestamp": pa.timestamp("us", tz="UTC")}[name]


def _grid_type(values: Iterable[Any]) -> str:
    values = [v for v in values if v is not None]
    if values and all(isinstance(v, bool) for v in values):
        return "bool"
    if values and all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return "int64"
    if values and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return "float64"
    return "string"


def _table(pa, rows: List[Dict[str, Any]], columns: Dict[str, str]):
    arrays, fields = [], []
    for name, kind in columns.items():
        t = _arrow_type(pa, kind)
        vals = [r.get(name) for r in rows]
        if kind == "timestamp":
            vals = [None if v is None else int(round(v * 1e6)) for v in vals]
            arrays.append(pa.array(vals, type=pa.int64()).cast(t))
        elif kind == "string":
            arrays.append(pa.array([None if v is None else str(v) for v in vals], type=t))
        else:
            arrays.append(pa.array(vals, type=t))
        fields.append(pa.field(name, t))
    return pa.Table.from_arrays(arrays, schema=pa.schema(fields))


def _to_bytes(pa, pq, table) -> bytes:
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    return sink.getvalue().to_pybytes()


#: How the results folder is named in messages: the API's parameter ``out`` (the command line
#: says ``--out`` instead, see :func:`ebcage.cli.in_flags`).
RESULTS_FOLDER = "the results folder out="
GIVE_OUT = "give out=FOLDER"


class Store:
    """The results folder of one running batch (see the module docstring for the layout).

    Holds an exclusive lock on ``results/.lock`` while open, so two batches never write the
    same folder at once.
    """

    def __init__(self, root: Union[str, Path], grid: Optional[Dict[str, List[Any]]] = None) -> None:
        self.pa, self.pq, self.pd = pyarrow_modules()
        self.root = Path(root)
        why = lookup_error(self.root)
        if why is not None:
            raise ParameterError(f"{RESULTS_FOLDER}cannot write {str(self.root)!r}: {why}")
        if self.root.exists() and not self.root.is_dir():
            raise ParameterError(f"{RESULTS_FOLDER}{str(self.root)!r} is a file, not a folder")
        if self.root.is_dir() and any(self.root.iterdir()) and not (self.root / "batch.json").exists():
            raise ParameterError(f"{RESULTS_FOLDER}{str(self.root)!r} is not empty and holds no batch results "
                                 "(batch.json); give a new or empty folder")
        try:
            self.root.mkdir(parents=True, exist_ok=True)
            for sub in ("parts", "jobs"):  # the folder's own: no link may lead the writes elsewhere
                if (self.root / sub).is_symlink():
                    raise ParameterError(f"{RESULTS_FOLDER}{str(self.root)!r}: {str(self.root / sub)!r} is a "
                                         "symbolic link; refusing to write through it")
                (self.root / sub).mkdir(exist_ok=True)
            # O_NOFOLLOW: a .lock that is a link is refused, never written through
            fd = os.open(self.root / ".lock", os.O_WRONLY | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
        except OSError as e:
            if e.errno == errno.ELOOP:
                raise ParameterError(f"{RESULTS_FOLDER}{str(self.root)!r}: {str(self.root / '.lock')!r} is a "
                                     "symbolic link; refusing to write through it") from None
            raise ParameterError(f"{RESULTS_FOLDER}{str(self.root)!r}: cannot write it: {e.strerror}") from None
        self._lock = os.fdopen(fd, "w")
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._lock.close()
            raise ParameterError(f"another batch is writing {str(self.root)!r} right now") from None
        self.columns = dict(JOB_COLUMNS)
        for key, values in (grid or {}).items():
            if key not in self.columns:
                self.columns[key] = _grid_type(values)

    def close(self) -> None:
        """Release the results folder's lock (also on leaving a ``with`` block)."""
        if not self._lock.closed:
            fcntl.flock(self._lock, fcntl.LOCK_UN)
            self._lock.close()

    def __enter__(self) -> "Store":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def write_manifest(self, spec_data: Dict[str, Any], base_dir: str, jobs: List[Dict[str, Any]]) -> None:
        """Write ``batch.json``: the batch as run (its spec, base folder and every job), atomically."""
        doc = {"ebcage": __version__, "name": spec_data.get("name"), "spec": spec_data, "base_dir": base_dir,
               "jobs": jobs}
        write_text_atomic(self.root / "batch.json", json.dumps(doc, indent=1) + "\n", follow_links=False)

    def append(self, outcomes: List[Dict[str, Any]]) -> None:
        """Commit finished jobs: their cages part, then their jobs part (the commit point)."""
        if not outcomes:
            return
        stem = f"{os.getpid()}-{uuid.uuid4().hex[:10]}"
        cages = [dict(c, attempt_id=o["row"]["attempt_id"]) for o in outcomes for c in o["cages"]]
        if cages:
            write_bytes_atomic(self.root / "parts" / f"cages-{stem}.parquet",
                               _to_bytes(self.pa, self.pq, _table(self.pa, cages, CAGE_COLUMNS)), follow_links=False)
        rows = [o["row"] for o in outcomes]
        write_bytes_atomic(self.root / "parts" / f"jobs-{stem}.parquet",
                           _to_bytes(self.pa, self.pq, _table(self.pa, rows, self.columns)), follow_links=False)

    def compact(self) -> None:
        """Merge the part files into jobs.parquet and cages.parquet (atomically), then drop them."""
        parts = sorted((self.root / "parts").glob("*.parquet"))
        if not parts:
            return
        jobs, cages = _read(self.root, self.pa, self.pq, self.pd)
        write_bytes_atomic(self.root / "jobs.parquet", _to_bytes(self.pa, self.pq, jobs), follow_links=False)
        write_bytes_atomic(self.root / "cages.parquet", _to_bytes(self.pa, self.pq, cages), follow_links=False)
        for p in parts:
            p.unlink(missing_ok=True)

    def finished(self) -> Dict[str, Dict[str, Any]]:
        """``{job_id: {"status", "seed", "attempt_id"}}`` of the rows already in the folder."""
        if not _has_rows(self.root):
            return {}
        jobs = _read(self.root, self.pa, self.pq, self.pd)[0].to_pandas()
        return {r.job_id: {"status": r.status, "seed": int(r.seed), "attempt_id": r.attempt_id}
                for r in jobs.itertuples(index=False)}


def _has_rows(root: Path) -> bool:
    return (root / "jobs.parquet").exists() or any((root / "parts").glob("jobs-*.parquet"))


def _read_table(pa, pq, path: Path, columns: Dict[str, str]):
    """One table of the folder, checked: a file that is not Parquet, or lacks the columns the
    readers use, is a one-line :class:`ParameterError` naming it.
    """
    try:
        table = pq.read_table(path)
    except (pa.ArrowException, OSError, ValueError) as e:
        why = (str(e).splitlines() or [type(e).__name__])[0].split(". ")[0]
        raise ParameterError(f"{str(path)!r} is not a readable Parquet table ({why}); it is corrupt or not from "
                             "'ebcage batch': give another results folder") from None
    missing = [c for c in columns if c not in table.column_names]
    if missing:
        raise ParameterError(f"{str(path)!r} is not an ebcage batch table (no column {missing[0]!r}); "
                             "give a results folder written by 'ebcage batch'")
    for name in columns:
        want = _arrow_type(pa, columns[name])
        got = table.schema.field(name).type
        if got != want and not (pa.types.is_null(got) or (pa.types.is_timestamp(got) and pa.types.is_timestamp(want))):
            raise ParameterError(f"{str(path)!r}: column {name!r} is {got}, not {want}; "
                                 "give a results folder written by 'ebcage batch'")
    return table


def _concat(pa, pq, files: List[Path], columns: Dict[str, str]):
    tables = [_read_table(pa, pq, f, columns) for f in files]
    try:
        return pa.concat_tables(tables, promote_options="permissive") if tables else None
    except (pa.ArrowException, ValueError) as e:
        why = (str(e).splitlines() or [type(e).__name__])[0].split(". ")[0]
        raise ParameterError(f"the tables of {str(files[0].parent)!r} do not agree ({why}); give another results "
                             "folder") from None


def _read(root: Path, pa, pq, pd):
    """The deduplicated jobs and cages tables (pyarrow), in batch order."""
    job_files = ([root / "jobs.parquet"] if (root / "jobs.parquet").exists() else []) + \
        sorted((root / "parts").glob("jobs-*.parquet"))
    cage_files = ([root / "cages.parquet"] if (root / "cages.parquet").exists() else []) + \
        sorted((root / "parts").glob("cages-*.parquet"))
    jobs = _concat(pa, pq, job_files, _KEY_JOB_COLUMNS)
    if jobs is None:
        jobs = _table(pa, [], JOB_COLUMNS)
    order = _batch_order(root)
    keys = pd.DataFrame({"job_id": jobs.column("job_id").to_pandas(),
                         "t": jobs.column("finished_at").cast(pa.int64()).to_pandas()})
    keys = keys.sort_values("t", kind="stable").drop_duplicates("job_id", keep="last")
    keys["rank"] = keys["job_id"].map(lambda j: order.get(j, len(order)))
    keys = keys.sort_values(["rank", "job_id"], kind="stable")
    jobs = jobs.take(pa.array(keys.index.to_numpy()))
    cages = _concat(pa, pq, cage_files, _KEY_CAGE_COLUMNS)
    if cages is None:
        cages = _table(pa, [], CAGE_COLUMNS)
    ck = pd.DataFrame({"job_id": cages.column("job_id").to_pandas(), "a": cages.column("attempt_id").to_pandas(),
                       "r": cages.column("rank").to_pandas()})
    ck = ck[ck["a"].isin(set(jobs.column("attempt_id").to_pylist()))].drop_duplicates(["a", "r"])
    ck["rank"] = ck["job_id"].map(lambda j: order.get(j, len(order)))
    ck = ck.sort_values(["rank", "job_id", "r"], kind="stable")
    return jobs, cages.take(pa.array(ck.index.to_numpy(), type=pa.int64()))


def _batch_order(root: Path) -> Dict[str, int]:
    try:
        doc = read_json(root / "batch.json", "batch manifest")
        return {j["id"]: i for i, j in enumerate(doc["jobs"])}
    except Exception:
        return {}


def folder_files(results_dir: Union[str, Path]) -> List[Path]:
    """The files a reader of the results folder reads (its tables and their parts, the manifest,
    the jobs' results): what a command that only reads the folder (a summary, a report) must
    never write over, by any name.

    Examples
    --------
    >>> import tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> _ = (folder / "batch.json").write_text("{}"); _ = (folder / "summary.png").write_bytes(b"")
    >>> [p.name for p in folder_files(folder)]
    ['batch.json']
    """
    root = Path(results_dir)
    named = [root / n for n in ("batch.json", "jobs.parquet", "cages.parquet")]
    globbed = [f for sub, pattern in (("parts", "*.parquet"), ("jobs", "*.json"))
               for f in sorted((root / sub).glob(pattern))]
    return [f for f in named + globbed if f.is_file()]


def _check_root(results_dir: Union[str, Path]) -> Path:
    root = Path(results_dir)
    if not is_file(root / "batch.json"):
        raise ParameterError(f"{str(root)!r} is not a batch results folder (no batch.json)")
    return root


def load(results_dir: Union[str, Path]):
    """The jobs table of a results folder as a pandas DataFrame (one row per job, batch order).

    Examples
    --------
    >>> import tempfile
    >>> from ebcage.batch import run
    >>> out = tempfile.mkdtemp()
    >>> spec = {"parts": ["tri1"], "grippers": ["parallel-jaw:opening=0.14"], "potentials": ["gravity"],
    ...         "options": {"samples": 10000}}
    >>> from concurrent.futures import ThreadPoolExecutor
    >>> with ThreadPoolExecutor(1) as ex:
    ...     _ = run(spec, ex, out=out, threads=1)
    >>> df = load(out)
    >>> list(df["status"]), int(df["cages"][0]) == len(load_cages(out))
    (['done'], True)
    """
    pa, pq, pd = pyarrow_modules()
    return _read(_check_root(results_dir), pa, pq, pd)[0].to_pandas()


def load_cages(results_dir: Union[str, Path]):
    """The cages table of a results folder (one row per cage of the jobs in :func:`load`)."""
    pa, pq, pd = pyarrow_modules()
    return _read(_check_root(results_dir), pa, pq, pd)[1].to_pandas()
