"""Running a batch on any ``concurrent.futures.Executor`` (Dask by default), resumably.

:func:`run` expands the batch into jobs, skips those the results folder already holds
(failed ones too, unless ``retry_failed``), submits the rest to the executor, and commits
every outcome as it arrives (see :mod:`ebcage.batch.store`).  With no executor it starts a
``distributed.LocalCluster`` (one single-threaded worker process per core; each job's core
threads = cores / workers so nothing oversubscribes), or connects to ``scheduler``, or starts
the dask-jobqueue cluster of the batch file's ``cluster`` section.

:func:`summary_tables` and :func:`summary` read a results folder back: the best energy per part
and gripper, the trend over each grid parameter, the failures by reason.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import logging
import math
import os
import re
import signal
import threading
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, Iterator, List, Optional, Tuple, Union

from .._checks import check_int, check_number, need_extra
from .._workers import Terminated
from ..errors import ParameterError
from .jobs import execute, failed_outcome, stamp, write_job_result
from .spec import CLUSTER_KINDS, BatchSpec, Job, load_spec
from .store import GIVE_OUT, JOB_COLUMNS, Store, load, load_cages

__all__ = ["run", "Progress", "BatchRun", "BatchInterrupted", "summary", "summary_tables", "short_labels",
           "grid_columns", "grid_label", "dask_executor",
           "jobqueue_cluster"]


@dataclass(frozen=True)
class Progress:
    """Where a running batch is: jobs done, failed and remaining (of this run), skipped
    (already in the folder), seconds since the start and the estimated seconds left.
    """

    done: int
    failed: int
    remaining: int
    skipped: int
    total: int
    elapsed: float
    eta: Optional[float]


@dataclass(frozen=True)
class BatchRun:
    """What :func:`run` did.  ``table()`` reads the jobs table back."""

    out: Path
    total: int
    skipped: int
    done: int
    failed: int
    seconds: float
    interrupted: bool = False

    def table(self):
        """The jobs table of the results folder (a pandas DataFrame, :func:`load`)."""
        return load(self.out)

    def cages(self):
        """The cages table of the results folder (a pandas DataFrame, :func:`load_cages`)."""
        return load_cages(self.out)


class BatchInterrupted(KeyboardInterrupt):
    """Ctrl-C (or, with ``terminated``, the SIGTERM the command line raises as
    :class:`~ebcage._workers.Terminated`) during :func:`run`: the finished jobs are kept;
    ``run`` says how many.
    """

    def __init__(self, run: BatchRun, terminated: bool = False) -> None:
        super().__init__(f"batch {'terminated' if terminated else 'interrupted'}: {run.done + run.failed} job(s) "
                         f"of this run kept in {run.out}")
        self.run = run
        self.terminated = terminated


@contextlib.contextmanager
def _sigint_ignored() -> Iterator[None]:
    """Ignore Ctrl-C meanwhile (main thread only): worker processes started now inherit it,
    so only the driver reacts to Ctrl-C; cleanup is not interrupted twice.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


#: How a scheduler address is named in messages: the API's parameter (the command line says
#: ``--scheduler`` instead, see :func:`ebcage.cli.in_flags`).
SCHEDULER = "scheduler="
LOCAL_CLUSTER = "leave scheduler=None for a local cluster"
TIMEOUT_NAME = "(connect_timeout)"
_ADDRESS = re.compile(r"^(?:(?:tcp|tls|ws|wss)://)?(?:\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9](?:[A-Za-z0-9.-]*[A-Za-z0-9])?)"
                      r":(?P<port>[0-9]{1,5})$")


def check_scheduler_address(address: Any) -> str:
    """A Dask scheduler address ``[tcp|tls|ws|wss://]HOST:PORT``; anything else is a one-line
    :class:`ParameterError` (before any connection is tried).

    Examples
    --------
    >>> check_scheduler_address("tcp://127.0.0.1:8786")
    'tcp://127.0.0.1:8786'
    >>> check_scheduler_address("http://example.org")
    Traceback (most recent call last):
    ...
    ebcage.errors.ParameterError: scheduler='http://example.org': not a Dask scheduler address; give tcp://HOST:PORT
    """
    m = _ADDRESS.match(address) if isinstance(address, str) else None
    if m is None or not 0 < int(m.group("port")) < 65536:
        raise ParameterError(f"{SCHEDULER}{address!r}: not a Dask scheduler address; give tcp://HOST:PORT")
    return address


#: Seconds a connection to a ``scheduler`` may take before the run gives up (``connect_timeout``).
CONNECT_TIMEOUT = 15.0


def _connect(client_class: Any, scheduler: str, timeout: float) -> Any:
    """A ``distributed.Client`` of the scheduler at ``scheduler``, or a one-line
    :class:`ParameterError` naming the address and what to do: nothing answering within
    ``timeout`` seconds, or something answering that is not a Dask scheduler.
    """
    return _reached(scheduler, timeout, lambda: client_class(scheduler, timeout=f"{timeout}s"))


def _reached(scheduler: str, timeout: float, then: Callable[[], Any] = lambda: None) -> Any:
    """``then()`` once a Dask scheduler answers at ``scheduler`` within ``timeout`` seconds, or
    the one-line :class:`ParameterError` of :func:`_connect`.
    """
    what_to_do = ("check the address (the scheduler's port, 8786 by default, not its dashboard's) and that "
                  f"'dask scheduler' runs there, or {LOCAL_CLUSTER}")
    if _refused(scheduler, timeout):  # told at once: Dask's connect retries a refusal until its timeout
        raise ParameterError(f"{SCHEDULER}{scheduler!r}: cannot connect to a Dask scheduler, nothing listens "
                             f"there; {what_to_do}")
    try:
        _handshake(scheduler, timeout)
        return then()
    except (OSError, TimeoutError) as e:
        cause: Optional[BaseException] = e
        while cause is not None and not isinstance(cause, ConnectionRefusedError):
            cause = cause.__cause__ or cause.__context__
        why = "nothing listens there" if cause is not None else f"no answer within {timeout:g} s {TIMEOUT_NAME}"
        raise ParameterError(f"{SCHEDULER}{scheduler!r}: cannot connect to a Dask scheduler, {why}; "
                             f"{what_to_do}") from None
    except Exception:  # a web server, say: its reply read as a Dask message (an absurd frame size, bad bytes)
        raise ParameterError(f"{SCHEDULER}{scheduler!r}: what answers there is not a Dask scheduler; "
                             f"{what_to_do}") from None


def _refused(address: str, timeout: float) -> bool:
    """Whether a TCP ``address`` refuses connections (nothing listens on its port); any other
    outcome is left to Dask's own connect.
    """
    import socket
    from urllib.parse import urlsplit
    parts = urlsplit(address if "://" in address else f"tcp://{address}")
    try:
        host, port = parts.hostname, parts.port
    except ValueError:
        return False
    if parts.scheme != "tcp" or not host or not port:
        return False
    try:
        socket.create_connection((host, port), timeout).close()
    except ConnectionRefusedError:
        return True
    except OSError:
        pass
    return False


def _handshake(address: str, timeout: float) -> None:
    """Dask's handshake with ``address``, all of it within ``timeout`` seconds (``Client`` bounds
    the connection, but then waits for the far end's reply forever: a host that accepts and never
    answers would hang the run).  In a thread of its own, so it runs under any event loop.
    """
    import asyncio

    from distributed.comm import connect
    from distributed.security import Security

    async def shake() -> None:
        # connect() gives up on its own after timeout (refused, unroutable: its OSError says why);
        # the outer limit, a little later, bounds the reply it then waits for
        comm = await asyncio.wait_for(connect(address, timeout=timeout,
                                              **Security().get_connection_args("client")), 1.5 * timeout + 1)
        await comm.close()
    with cf.ThreadPoolExecutor(1) as thread:
        thread.submit(asyncio.run, shake()).result()


@contextlib.contextmanager
def dask_executor(scheduler: Optional[str] = None, workers: Optional[int] = None,
                  cluster: Optional[Dict[str, Any]] = None,
                  connect_timeout: float = CONNECT_TIMEOUT) -> Iterator[Tuple[cf.Executor, int]]:
    """A Dask executor and the core threads per job: ``scheduler`` (an address, connected to
    within ``connect_timeout`` seconds), the dask-jobqueue ``cluster`` of a batch file, or a
    LocalCluster of ``workers`` (default: cores).
    """
    check_number(connect_timeout, "connect_timeout", positive=True)
    dask = need_extra("dask", "batch", "batches")
    need_extra("distributed", "batch", "batches")
    from distributed import Client, LocalCluster
    cores = os.cpu_count() or 1
    with contextlib.ExitStack() as stack:
        if scheduler is not None:
            check_scheduler_address(scheduler)
            client = stack.enter_context(_connect(Client, scheduler, connect_timeout))
            threads = _threads_on_cluster(client)
        elif cluster is not None:
            jq = stack.enter_context(jobqueue_cluster(cluster))
            jq.scale(jobs=cluster["jobs"])
            client = stack.enter_context(Client(jq))
            threads = 1  # one task per core of each job: cores = processes x threads
        else:
            n = workers or cores
            # no statistical profiler in the workers: its sampling costs CPU the jobs could use
            with dask.config.set({"distributed.scheduler.allowed-failures": 0,
                                  "distributed.worker.profile.enabled": False,
                                  "distributed.admin.system-monitor.gil.enabled": False}), _sigint_ignored():
                lc = stack.enter_context(LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                                      host="127.0.0.1", dashboard_address=None,
                                                      # no dashboard; its HTTP server on a free port
                                                      scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                                                      silence_logs=logging.ERROR))
                client = stack.enter_context(Client(lc))
            threads = max(1, cores // n)
        try:
            yield client.get_executor(pure=False), threads
        finally:
            with _sigint_ignored():  # a second Ctrl-C does not interrupt the shutdown
                stack.close()


def jobqueue_cluster(cluster: Dict[str, Any]) -> Any:
    """The (not yet scaled) dask-jobqueue cluster of a batch file's ``cluster`` section."""
    dask_jobqueue = need_extra("dask_jobqueue", "batch", "a batch cluster", package="dask-jobqueue")
    cls = getattr(dask_jobqueue, CLUSTER_KINDS[cluster["kind"]])
    try:
        return cls(**cluster["options"])
    except (TypeError, ValueError) as e:
        raise ParameterError(f"cluster.options: {str(e).splitlines()[0] if str(e) else type(e).__name__}") from None


def _threads_on_cluster(client: Any) -> int:
    """Core threads per job: a host's cores over the task slots of its workers (at least 1)."""
    try:
        info = client.scheduler_info()["workers"]
        cpus = client.run(os.cpu_count)
    except Exception:  # pragma: no cover - the cluster answers later
        return 1
    slots: Dict[str, int] = {}
    host_cpus: Dict[str, int] = {}
    for addr, w in info.items():
        host = w.get("host", addr)
        slots[host] = slots.get(host, 0) + int(w.get("nthreads", 1))
        host_cpus[host] = int(cpus.get(addr) or 1)
    return min((max(1, host_cpus[h] // slots[h]) for h in slots), default=1)


def run(spec: Union[BatchSpec, str, Path, Dict[str, Any]], executor: Optional[cf.Executor] = None, *,
        out: Union[str, Path, None] = None, workers: Optional[int] = None, scheduler: Optional[str] = None,
        job_timeout: Optional[float] = None, job_memory: Optional[float] = None, retry_failed: bool = False,
        threads: Optional[int] = None, isolate: bool = True,
        progress: Optional[Callable[[Progress], None]] = None,
        connect_timeout: float = CONNECT_TIMEOUT) -> BatchRun:
    """Run a batch into the results folder ``out``, resuming what it already holds.

    Parameters
    ----------
    spec : BatchSpec, path or dict
        The batch (a YAML/JSON file, or its dictionary).
    executor : concurrent.futures.Executor, optional
        Where jobs run: a Dask ``Client.get_executor()``, a ``ProcessPoolExecutor``, ...
        Default: a ``distributed.LocalCluster`` (or ``scheduler``, or the batch's ``cluster``).
    out : path
        The results folder (default: the batch file's ``out``).
    workers : int, optional
        Workers of the default LocalCluster (default: cores).
    scheduler : str, optional
        Address of a running Dask scheduler, ``tcp://HOST:PORT``.
    connect_timeout : float
        Seconds the connection to ``scheduler`` may take (default :data:`CONNECT_TIMEOUT`).
    job_timeout, job_memory : float, optional
        Seconds and bytes (resident) a job may take; past them it is killed and recorded as
        failed (needs ``isolate``).  Default: the batch file's ``job_timeout``, no memory limit.
    retry_failed : bool
        Run again the jobs that failed before (finished ones are always skipped).
    threads : int, optional
        Core threads per job (default: cores per worker of the default cluster, else 1).
    isolate : bool
        Run the jobs in a forked child of the worker (POSIX; one per worker thread, reused by
        its next jobs of this run), so that timeouts, memory limits and crashes fail the job
        and not the worker.
    progress : callable, optional
        Called with a :class:`Progress` after each finished job (and about once a second).

    Returns
    -------
    BatchRun

    Raises
    ------
    BatchInterrupted
        On Ctrl-C, after cancelling the pending jobs and committing the finished ones.
    """
    spec = load_spec(spec)
    out = out if out is not None else spec.data.get("out")
    if out is None:
        raise ParameterError(f"no results folder: {GIVE_OUT} (or 'out' in the batch file)")
    if job_timeout is None:
        job_timeout = spec.data.get("job_timeout")
    for name, value in (("job_timeout", job_timeout), ("job_memory", job_memory)):
        if value is not None:
            check_number(value, name, positive=True)
    if threads is not None:
        check_int(threads, "threads", 1)
    if workers is not None:
        check_int(workers, "workers", 1)
    check_number(connect_timeout, "connect_timeout", positive=True)
    jobs = spec.jobs()
    if scheduler is not None and executor is None and not os.path.lexists(out):
        _reached(check_scheduler_address(scheduler), connect_timeout)   # before the results folder is made
    t0 = time.perf_counter()
    with Store(out, spec.data["grid"]) as store:
        have = store.finished()
        todo = [j for j in jobs if not (j.id in have and have[j.id]["seed"] == j.seed and
                                        (have[j.id]["status"] == "done" or not retry_failed))]
        store.write_manifest(spec.data, str(spec.base_dir), [j.to_dict() for j in jobs])
        skipped = len(jobs) - len(todo)
        counts = {"done": 0, "failed": 0}
        started = [t0]

        def report() -> None:
            if progress is not None:
                n = counts["done"] + counts["failed"]
                elapsed = time.perf_counter() - t0
                left = len(todo) - n
                # the rate since the workers were ready (cluster start-up is not a job)
                eta = (time.perf_counter() - started[0]) / n * left if n else None
                progress(Progress(counts["done"], counts["failed"], left, skipped, len(jobs), elapsed, eta))

        interrupted: Optional[KeyboardInterrupt] = None
        try:
            if todo:
                with contextlib.ExitStack() as stack:
                    if executor is None:
                        ex, auto_threads = stack.enter_context(
                            dask_executor(scheduler, workers, spec.data.get("cluster"), connect_timeout))
                    else:
                        ex, auto_threads = executor, 1
                    started[0] = time.perf_counter()
                    report()
                    _drive(ex, todo, store, counts, report, threads or auto_threads, job_timeout, job_memory,
                           isolate)
        except KeyboardInterrupt as e:
            interrupted = e
        finally:
            with _sigint_ignored():
                store.compact()
        result = BatchRun(Path(out), len(jobs), skipped, counts["done"], counts["failed"],
                          time.perf_counter() - t0, interrupted is not None)
    if interrupted is not None:
        raise BatchInterrupted(result, terminated=isinstance(interrupted, Terminated))
    return result


def _drive(ex: cf.Executor, todo: List[Job], store: Store, counts: Dict[str, int], report: Callable[[], None],
           threads: int, timeout: Optional[float], memory: Optional[float], isolate: bool) -> None:
    pending: Dict[cf.Future, Job] = {}
    session = uuid.uuid4().hex  # a run's jobs share their workers' job processes, no other run's
    try:
        for job in todo:
            pending[ex.submit(execute, job.to_dict(), threads, timeout, memory, isolate, session)] = job
        while pending:
            finished, _ = cf.wait(pending, timeout=1.0, return_when=cf.FIRST_COMPLETED)
            outcomes = []
            for fut in finished:
                job = pending.pop(fut)
                if fut.cancelled():
                    continue
                exc = fut.exception()
                if exc is None:
                    outcome = fut.result()
                else:
                    died = type(exc).__name__ in ("KilledWorker", "BrokenProcessPool")
                    outcome = stamp(failed_outcome(job, "worker-died" if died else "error",
                                                   f"{type(exc).__name__}: {exc}".splitlines()[0]))
                write_job_result(store.root, outcome)
                outcomes.append(outcome)
                counts["done" if outcome["row"]["status"] == "done" else "failed"] += 1
            store.append(outcomes)
            if len(list((store.root / "parts").glob("jobs-*.parquet"))) >= 256:
                store.compact()
            report()
    finally:
        for fut in pending:
            fut.cancel()


# ---------------------------------------------------------------------- summary
def _spec_file(spec: str) -> Tuple[str, str]:
    """A spec split into its file (or library name) and its options: ``"a/L.stl:units=mm"`` ->
    ``("a/L.stl", ":units=mm")``.
    """
    cut = spec.find(":", max(spec.rfind("/"), spec.rfind("\\")) + 1)
    return (spec, "") if cut < 0 else (spec[:cut], spec[cut:])


def short_labels(specs: Any) -> Dict[str, str]:
    """Short, distinct names of part, gripper and scene specs for tables and figures: a file's
    stem with the spec's options (``/data/parts/L.stl:units=mm`` -> ``L:units=mm``); where two
    files share a stem, their names, then their paths relative to their common folder.

    Examples
    --------
    >>> list(short_labels(["/abs/parts/L.stl:units=mm", "hex", "/abs/b/cup.json", "/abs/c/cup.json"]).values())
    ['L:units=mm', 'hex', 'b/cup.json', 'c/cup.json']
    """
    specs = [str(s) for s in dict.fromkeys(specs) if s is not None]
    files = {s: _spec_file(s) for s in specs}
    is_file = {s: ("/" in f or "\\" in f or bool(Path(f).suffix)) for s, (f, _) in files.items()}
    paths = [Path(files[s][0]) for s in specs if is_file[s]]
    common = Path(os.path.commonpath([str(p.parent) for p in paths])) if len(paths) > 1 and \
        len({p.is_absolute() for p in paths}) == 1 else None
    ways = [lambda p: p.stem, lambda p: p.name,
            lambda p: p.relative_to(common).as_posix() if common is not None else p.as_posix(), lambda p: p.as_posix()]
    level = {s: 0 for s in specs}
    while True:  # only the names that collide grow longer
        out = {s: (ways[level[s]](Path(files[s][0])) + files[s][1]) if is_file[s] else s for s in specs}
        taken = list(out.values())
        clash = [s for s in specs if taken.count(out[s]) > 1 and is_file[s] and level[s] < len(ways) - 1]
        if not clash:
            return out
        for s in clash:
            level[s] += 1


def grid_columns(df: Any) -> List[str]:
    """The grid parameters of a jobs table: its columns beyond :data:`JOB_COLUMNS` (one per grid key)."""
    return [c for c in df.columns if c not in JOB_COLUMNS]


def grid_label(key: str, df: Any) -> str:
    """An axis title of a grid parameter, with its unit where the library's parameter has one
    (``gripper.opening`` -> ``gripper.opening (m)``); the unit is left out when the grippers or
    parts of the batch disagree on it.
    """
    if key == "samples":
        return "samples (poses drawn)"
    kind, _, name = key.partition(".")
    units = set()
    if kind in ("gripper", "part") and f"{kind}_spec" in df:
        from ..errors import EbcageError
        from ..library.specs import spec_params
        for spec in df[f"{kind}_spec"].dropna().unique():
            try:
                param = spec_params(str(spec), kind)[1].get(name)
            except EbcageError:
                continue  # a file, not a library spec
            if param is not None:
                units.add(param.unit)
    unit = units.pop() if len(units) == 1 else ""
    return f"{key} ({unit})" if unit else key


def summary_tables(results: Union[str, Path, Any]) -> Dict[str, Any]:
    """DataFrames of a results folder (or of its jobs table): ``best`` (best energy per part x
    gripper, inf = complete cage, NaN = no cage), ``trends`` (per grid key and value: jobs,
    median and max best energy), ``failures`` (per reason: count and one error).
    """
    pd = need_extra("pandas", "batch", "batch summaries")
    df = load(results) if isinstance(results, (str, Path)) else results
    part = df["part_spec"].fillna(df["scene"]).fillna(df["part"]).fillna("?")
    grip = df["gripper_spec"].fillna(df["gripper"]).fillna("(scene)")
    names = short_labels(list(part) + list(grip))
    part, grip = part.map(names), grip.map(names)
    done = df["status"] == "done"
    energy = df["best_energy"].where(done)
    best = pd.DataFrame({"part": part, "gripper": grip, "e": energy}).pivot_table(
        index="part", columns="gripper", values="e", aggfunc="max", sort=False, dropna=False)
    trends = []
    keys = grid_columns(df)
    keys += [c for c in ("samples",) if df[c].nunique() > 1]
    for key in keys:
        for value, g in df.groupby(key, sort=True):
            e = g["best_energy"][g["status"] == "done"]
            fin = e[e.apply(lambda v: v is not None and not math.isinf(v))].dropna()
            trends.append({"parameter": key, "value": value, "jobs": len(g), "done": int(len(e)),
                           "median_energy": float(fin.median()) if len(fin) else math.nan,
                           "max_energy": float(e.max()) if e.notna().any() else math.nan,
                           "complete": int((e == math.inf).sum())})
    failed = df[df["status"] != "done"]
    failures = pd.DataFrame([{"reason": r, "jobs": len(g), "example": str(g["error"].iloc[0])}
                             for r, g in failed.groupby("reason", sort=True)], columns=["reason", "jobs", "example"])
    return {"best": best, "trends": pd.DataFrame(trends, columns=["parameter", "value", "jobs", "done",
                                                                  "median_energy", "max_energy", "complete"]),
            "failures": failures, "jobs": df}


def _fmt_energy(v: float) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return "complete" if math.isinf(v) else f"{v:.4g}"


def summary(results: Union[str, Path, Any]) -> str:
    """A text summary of a results folder: counts, the best-energy table, trends, failures."""
    t = summary_tables(results)
    df = t["jobs"]
    n_done = int((df["status"] == "done").sum())
    lines = [f"{len(df)} job(s): {n_done} done, {len(df) - n_done} failed"]
    best = t["best"]
    if len(best):
        lines.append("")
        lines.append("best certified energy per part (rows) and gripper (columns); - = no cage:")
        width = max([len(str(c)) for c in best.columns] + [8])
        pw = max([len(str(i)) for i in best.index] + [4])
        lines.append(" " * (pw + 2) + "  ".join(f"{str(c):>{width}s}" for c in best.columns))
        for part, r in best.iterrows():
            lines.append(f"{str(part):<{pw}s}  " + "  ".join(f"{_fmt_energy(v):>{width}s}" for v in r.values))
    if len(t["trends"]):
        lines.append("")
        lines.append("parameter trends (median / max best energy over the jobs with that value):")
        for r in t["trends"].itertuples(index=False):
            lines.append(f"  {r.parameter} = {r.value}: {r.done}/{r.jobs} done, median "
                         f"{_fmt_energy(r.median_energy)}, max {_fmt_energy(r.max_energy)}"
                         + (f", {r.complete} complete" if r.complete else ""))
    if len(t["failures"]):
        lines.append("")
        lines.append("failures by reason:")
        for r in t["failures"].itertuples(index=False):
            lines.append(f"  {r.reason}: {r.jobs} (e.g. {r.example})")
    return "\n".join(lines)
