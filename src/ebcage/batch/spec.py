"""The batch file: what to run, as the product of lists, and the jobs it expands to.

A batch file (YAML or JSON; schema ``ebcage/data/schemas/batch.schema.json``) lists parts,
grippers, potentials, a parameter grid and the analyses of each job.  The product of the
lists is the set of jobs.  Each job has a stable id, the hash of its canonical content (the
resolved part, gripper and potential specs, the digests of the files they name, the options
and the analyses), and a seed derived from that id and the batch seed, so a job's result
depends neither on the order of the jobs nor on the number of workers.

Examples
--------
>>> spec = BatchSpec.from_dict({"parts": ["hex", "L"], "grippers": ["parallel-jaw"],
...                             "potentials": ["gravity"],
...                             "grid": {"gripper.opening": [0.12, 0.14]},
...                             "options": {"samples": 10000}})
>>> jobs = spec.jobs()
>>> len(jobs), jobs[0].gripper
(4, 'parallel-jaw:opening=0.12')
>>> jobs[0].id == BatchSpec.from_dict(spec.data).jobs()[0].id   # stable
True
>>> BatchSpec.from_dict({"parts": ["hex"], "gripers": ["parallel-jaw"]})
Traceback (most recent call last):
...
ebcage.errors.ParameterError: batch: unknown key 'gripers' (did you mean 'grippers'?); allowed: ...
"""

from __future__ import annotations

import copy
import dataclasses
import glob
import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple, Union

from .._checks import check_choice, check_int, check_keys, check_number, need_extra
from .._files import check_input_file, exists, note_input, read_json
from ..errors import EbcageError, ParameterError, SceneError
from ..options import ComplexOptions

__all__ = ["BatchSpec", "Job", "ANALYSES", "OPTION_KEYS", "COMPLEX_KEYS", "CLUSTER_KINDS", "job_seed", "is_file_ref",
           "load_spec"]

#: What a job can run: ``synth`` (synthesis) or ``push`` (a push sweep instead), then
#: ``upper`` (escape-path upper bounds of the best cages) and ``simulate`` (physics trials).
ANALYSES = ("synth", "push", "upper", "simulate")
#: The options of the complex a batch file may set -> their ComplexOptions field (``lambda`` is
#: ``lam``; the seed is the job's, the threads the worker's, ``max_memory`` is in GB).
COMPLEX_KEYS = {("lambda" if f.name == "lam" else f.name): f.name for f in dataclasses.fields(ComplexOptions)
                if f.name not in ("seed", "threads", "max_memory")}
OPTION_KEYS = (*COMPLEX_KEYS, "threshold", "top", "max_memory")
ANALYSIS_SETTINGS: Dict[str, Dict[str, Any]] = {
    "push": {"directions": 5, "angle_limit": math.pi / 4},
    "upper": {"time_limit": 30.0, "cages": 1},
    "simulate": {"mode": "perturb", "trials": 20, "ratios": [0.5, 2.0], "distance": 0.15},
}
#: dask-jobqueue cluster classes by ``cluster.kind``.
CLUSTER_KINDS = {"slurm": "SLURMCluster", "pbs": "PBSCluster", "sge": "SGECluster", "lsf": "LSFCluster",
                 "htcondor": "HTCondorCluster", "oar": "OARCluster", "moab": "MoabCluster"}
TOP_KEYS = ("name", "seed", "replicates", "parts", "grippers", "potentials", "scenes", "grid", "options",
            "analyses", "push", "upper", "simulate", "cluster", "out", "job_timeout", "max_jobs")
#: Jobs a batch may expand to unless its ``max_jobs`` allows more (counted before any is built).
DEFAULT_MAX_JOBS = 100_000
#: A batch file larger than this is refused before it is read.
MAX_BATCH_BYTES = 8 << 20
#: Nodes a YAML batch file may expand to, its aliases followed (an alias bomb is refused unbuilt).
MAX_YAML_NODES = 1_000_000


def _default_options() -> Dict[str, Any]:
    """The defaults of a job's options: ComplexOptions' own (those of ``ebcage synth``)."""
    d = ComplexOptions()
    return {**{k: getattr(d, f) for k, f in COMPLEX_KEYS.items()}, "threshold": 0.0, "top": None, "max_memory": None}

_GLOB_CHARS = "*?["


def job_seed(job_id: str, batch_seed: int) -> int:
    """The seed of a job: a hash of its id and the batch seed, below 2**31."""
    h = hashlib.sha256(f"{job_id}:{batch_seed}".encode()).digest()
    return int.from_bytes(h[:8], "big") % (2 ** 31)


def is_file_ref(spec: str) -> bool:
    """True if a part/gripper entry names a file (a path or a glob), not a library spec.

    >>> is_file_ref("L:size=0.08"), is_file_ref("parts/cup.json"), is_file_ref("*.dxf")
    (False, True, True)
    """
    name = spec.split(":", 1)[0]
    return any(c in name for c in "/\\." + _GLOB_CHARS)


def _digest(path: Path, what: str) -> Optional[str]:
    """The content hash of an entry's file (a FIFO, device or huge file is refused, not read);
    the file is recorded as an input of the run.
    """
    try:
        check_input_file(path, what)
    except SceneError as e:
        raise ParameterError(str(e)) from None
    note_input(path)
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    except OSError:
        return None


def _safe_yaml(yaml: Any, text: str, name: str) -> Any:
    """``yaml.safe_load(text)``, refused when its aliases would expand it beyond
    :data:`MAX_YAML_NODES` nodes (counted on the node graph, each shared node once per use,
    before any Python object is built).
    """
    loader = yaml.SafeLoader(text)
    try:
        root = loader.get_single_node()
        if root is None:
            return None
        sizes: Dict[int, int] = {}

        def size(node: Any) -> int:
            known = sizes.get(id(node))
            if known is not None:
                return known
            sizes[id(node)] = 1  # a recursive alias counts once (safe_load builds it as a cycle)
            total = 1
            if isinstance(node, yaml.SequenceNode):
                total += sum(size(v) for v in node.value)
            elif isinstance(node, yaml.MappingNode):
                total += sum(size(k) + size(v) for k, v in node.value)
            sizes[id(node)] = min(total, MAX_YAML_NODES + 1)
            return sizes[id(node)]
        if size(root) > MAX_YAML_NODES:
            raise ParameterError(f"{name}: the YAML expands to more than {MAX_YAML_NODES:,} values through its "
                                 "anchors and aliases; refusing it")
        return loader.construct_document(root)
    finally:
        loader.dispose()


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


@dataclass(frozen=True)
class Job:
    """One run of a batch: a scene (part x gripper x potential, or a scene file), options,
    analyses, with its stable ``id`` and derived ``seed``.  ``params`` holds the grid values.
    """

    id: str
    seed: int
    content: Dict[str, Any] = field(repr=False)
    params: Dict[str, Any] = field(default_factory=dict)
    base_dir: str = "."
    entry: Dict[str, Optional[str]] = field(default_factory=dict)  # part/gripper as listed, before the grid

    @property
    def part(self) -> Optional[str]:
        """The job's part spec as resolved (``None`` for a whole-scene job)."""
        return self.content["part"]

    @property
    def gripper(self) -> Optional[str]:
        """The job's gripper spec as resolved (``None`` for a whole-scene job)."""
        return self.content["gripper"]

    @property
    def potential(self) -> Optional[str]:
        """The job's potential spec (``None`` for a whole-scene job)."""
        return self.content["potential"]

    @property
    def scene(self) -> Optional[str]:
        """The job's scene file or built-in name, for a whole-scene job (else ``None``)."""
        return self.content["scene"]

    def to_dict(self) -> Dict[str, Any]:
        """The job as plain JSON types (its entry in ``batch.json``)."""
        return {"id": self.id, "seed": self.seed, "content": self.content, "params": self.params,
                "base_dir": self.base_dir, "entry": self.entry}

    @classmethod
    def from_dict(cls, d: Dict[str, Any]) -> "Job":
        """The job of a :meth:`to_dict` dictionary."""
        return cls(id=d["id"], seed=d["seed"], content=d["content"], params=d.get("params", {}),
                   base_dir=d.get("base_dir", "."), entry=d.get("entry", {}))


def _list_of_str(v: Any, name: str) -> List[str]:
    if isinstance(v, str):
        v = [v]
    if not isinstance(v, list) or not v:
        raise ParameterError(f"{name} must be a non-empty list of strings, got {v!r}")
    for i, x in enumerate(v):
        if not isinstance(x, str) or not x.strip():
            raise ParameterError(f"{name}[{i}] must be a non-empty string, got {x!r}")
    return [x.strip() for x in v]


def _scalar(v: Any, name: str) -> Any:
    if isinstance(v, bool) or v is None or isinstance(v, str):
        return v
    if isinstance(v, int):
        return v
    return check_number(v, name)


def _check_option(key: str, v: Any, name: str) -> Any:
    if key in COMPLEX_KEYS:  # checked by ComplexOptions itself, so the two never disagree
        try:
            return getattr(ComplexOptions(**{COMPLEX_KEYS[key]: v}), COMPLEX_KEYS[key])
        except (EbcageError, TypeError) as e:
            raise ParameterError(f"{name}: {e}") from None
    if key == "top":
        return None if v is None else check_int(v, name, 1)
    if key == "max_memory":
        return None if v is None else check_number(v, name, positive=True)
    if key == "threshold":
        return check_number(v, name)
    raise ParameterError(f"{name}: unknown option")  # pragma: no cover - keys are checked first


def _check_setting(analysis: str, key: str, v: Any, name: str) -> Any:
    if key == "directions":
        return check_int(v, name, 1, 10_000)
    if key == "angle_limit":
        return check_number(v, name, minimum=0.0, maximum=math.pi)
    if key in ("time_limit", "distance"):
        return check_number(v, name, positive=True)
    if key in ("cages", "trials"):
        return check_int(v, name, 1)
    if key == "mode":
        return check_choice(v, name, ("perturb", "push"))
    if key == "ratios":
        if not isinstance(v, list) or not v:
            raise ParameterError(f"{name} must be a non-empty list of numbers, got {v!r}")
        return [check_number(x, f"{name}[{i}]", positive=True) for i, x in enumerate(v)]
    raise ParameterError(f"{name}: unknown setting")  # pragma: no cover


def _with_param(spec: str, key: str, value: Any, name: str) -> str:
    """``spec`` with library parameter ``key`` set to ``value`` (replacing a given one)."""
    if is_file_ref(spec):
        raise ParameterError(f"{name}: a grid parameter applies to library specs, not to the file {spec!r}")
    head, sep, rest = spec.partition(":")
    items = [t.strip() for t in rest.split(",") if t.strip()] if sep else []
    text = repr(float(value)) if isinstance(value, float) else str(value)
    items = [t for t in items if t.split("=", 1)[0].strip().replace("-", "_") != key] + [f"{key}={text}"]
    return f"{head}:{','.join(items)}"


class BatchSpec:
    """A checked batch file.  Build with :meth:`from_dict` or :meth:`from_file`.

    Attributes
    ----------
    data : dict
        The batch as written (after the checks), JSON-serialisable.
    base_dir : Path
        Relative file names in the batch are relative to this folder (the batch file's).
    """

    def __init__(self, data: Dict[str, Any], base_dir: Union[str, Path] = ".") -> None:
        self.data = data
        self.base_dir = Path(base_dir).resolve()

    # ------------------------------------------------------------------ reading
    @classmethod
    def from_file(cls, path: Union[str, Path]) -> "BatchSpec":
        """Read a YAML (``.yaml``/``.yml``) or JSON batch file; errors are one line."""
        p = check_input_file(path, "batch file")
        if p.stat().st_size > MAX_BATCH_BYTES:
            raise ParameterError(f"batch file {str(p)!r} is {p.stat().st_size / 1e6:.0f} MB, above the "
                                 f"{MAX_BATCH_BYTES >> 20} MB a batch file may have")
        if p.suffix.lower() in (".yaml", ".yml"):
            yaml = need_extra("yaml", "batch", "YAML batch files", package="PyYAML")
            try:
                text = p.read_text(encoding="utf-8")
            except OSError as e:
                raise SceneError(f"cannot read batch file {str(p)!r}: {e.strerror}") from None
            except UnicodeDecodeError as e:
                raise SceneError(f"{p.name}: not a UTF-8 text file (byte {e.start})") from None
            try:
                data = _safe_yaml(yaml, text, p.name)
            except RecursionError:
                raise SceneError(f"{p.name}: YAML nested too deeply") from None
            except yaml.YAMLError as e:
                mark = getattr(e, "problem_mark", None)
                where = f" at line {mark.line + 1} column {mark.column + 1}" if mark else ""
                raise SceneError(f"{p.name}: invalid YAML{where}: {getattr(e, 'problem', None) or e}") from None
        else:
            data = read_json(p, "batch file")
        try:
            return cls.from_dict(data, base_dir=p.resolve().parent, default_name=p.stem)
        except ParameterError as e:
            raise ParameterError(f"{p.name}: {e}") from None

    @classmethod
    def from_dict(cls, d: Any, base_dir: Union[str, Path] = ".", default_name: str = "batch") -> "BatchSpec":
        """Check a batch given as a dictionary (the shape of the batch file)."""
        if not isinstance(d, dict):
            raise ParameterError("batch: the batch file must be a mapping (YAML) or object (JSON)")
        check_keys(d, "batch", TOP_KEYS)
        out: Dict[str, Any] = {"name": d.get("name", default_name)}
        if not isinstance(out["name"], str):
            raise ParameterError(f"name must be a string, got {out['name']!r}")
        out["seed"] = check_int(d.get("seed", 0), "seed", 0)
        out["replicates"] = check_int(d.get("replicates", 1), "replicates", 1)
        out.update(_scene_lists(d))
        out["options"] = _options(d.get("options", {}))
        out["analyses"] = _analyses(d.get("analyses", ["synth"]))
        for a, defaults in ANALYSIS_SETTINGS.items():
            if a in d:
                out[a] = _settings(a, d[a], defaults)
        out["grid"] = _grid(d.get("grid", {}))
        if "cluster" in d:
            out["cluster"] = _cluster(d["cluster"])
        out.update(_outputs(d))
        spec = cls(out, base_dir)
        spec.jobs()  # file references and grid parameters are checked here, once
        return spec

    # ------------------------------------------------------------------ expansion
    def _files(self, entries: List[str], key: str) -> List[str]:
        """Expand globs (sorted) relative to the base folder; library specs pass through."""
        out: List[str] = []
        for i, e in enumerate(entries):
            if not is_file_ref(e):
                out.append(e)
                continue
            path_part, sep, params = e.partition(":") if not exists(e) else (e, "", "")
            if any(c in path_part for c in _GLOB_CHARS):
                pattern = path_part if Path(path_part).is_absolute() else str(self.base_dir / path_part)
                matches = sorted(glob.glob(pattern, recursive=True))
                if not matches:
                    raise ParameterError(f"{key}[{i}]: no file matches {path_part!r}")
                out += [self._relative(m) + (sep + params) for m in matches]
            else:
                if not exists(self.base_dir / path_part):
                    raise ParameterError(f"{key}[{i}]: no file {path_part!r} (relative to {str(self.base_dir)!r})")
                out.append(e)
        return out

    def _relative(self, path: str) -> str:
        p = Path(path).resolve()
        try:
            return p.relative_to(self.base_dir).as_posix()
        except ValueError:
            return str(p)

    def _file_digests(self, *entries: Optional[str]) -> Dict[str, Optional[str]]:
        out: Dict[str, Optional[str]] = {}
        for e in entries:
            if e is not None and is_file_ref(e):
                path = e if exists(self.base_dir / e) else e.split(":", 1)[0]
                if path not in self._digests:  # each file read once per expansion
                    self._digests[path] = _digest(self.base_dir / path, "batch entry")
                out[path] = self._digests[path]
        return out

    @property
    def analysis_settings(self) -> Dict[str, Dict[str, Any]]:
        """The settings of each analysis the batch runs (``upper``, ``simulate``, ``push``), defaults filled in."""
        return {a: dict(ANALYSIS_SETTINGS[a], **self.data.get(a, {})) for a in self.data["analyses"]
                if a in ANALYSIS_SETTINGS}

    def jobs(self) -> List[Job]:
        """The jobs of the batch, in a stable order (duplicates removed)."""
        d = self.data
        self._digests: Dict[str, Optional[str]] = {}
        grid = d["grid"]
        keys = list(grid)
        parts = self._files(d["parts"], "parts") if "parts" in d else []
        grippers = self._files(d["grippers"], "grippers") if "parts" in d else []
        scene_files = self._files(d["scenes"], "scenes") if "scenes" in d else []
        # counted before anything is built: replicates x grid x (parts x grippers x potentials + scenes)
        n_combos = math.prod(len(v) for v in grid.values())
        n_scenes = len(parts) * len(grippers) * len(d["potentials"]) + len(scene_files)
        n_jobs = d["replicates"] * n_combos * n_scenes
        limit = d.get("max_jobs", DEFAULT_MAX_JOBS)
        if n_jobs > limit:
            raise ParameterError(f"batch: {n_jobs:,} jobs ({d['replicates']} replicate(s) x {n_combos:,} grid "
                                 f"combination(s) x {n_scenes} scene(s)) exceed max_jobs={limit:,}; set max_jobs in "
                                 "the batch file to allow them")
        combos = list(itertools.product(*(grid[k] for k in keys))) if keys else [()]
        scenes: List[Tuple[Optional[str], Optional[str], Optional[str], Optional[str]]] = []
        scenes += [(p, g, pot, None) for p in parts for g in grippers for pot in d["potentials"]]
        scenes += [(None, None, None, s) for s in scene_files]
        base_options = dict(_default_options(), **d["options"])
        jobs: Dict[str, Job] = {}
        for (part, gripper, potential, scene), combo, rep in itertools.product(
                scenes, combos, range(d["replicates"])):
            entry = {"part": part, "gripper": gripper}
            options = dict(base_options)
            settings = copy.deepcopy(self.analysis_settings)
            params = dict(zip(keys, combo))
            for key, value in params.items():
                prefix, dot, rest = key.partition(".")
                where = f"grid.{key}"
                if prefix == "part" and dot:
                    if part is None:
                        raise ParameterError(f"{where}: scene entries have no part parameters")
                    part = _with_param(part, rest, value, where)
                elif prefix == "gripper" and dot:
                    if gripper is None:
                        raise ParameterError(f"{where}: scene entries have no gripper parameters")
                    gripper = _with_param(gripper, rest, value, where)
                elif dot:
                    if prefix not in settings:
                        raise ParameterError(f"{where}: the analysis {prefix!r} is not in 'analyses'")
                    settings[prefix][rest] = value
                else:
                    options[key] = value
            if "push" in settings and scene is None and not potential.startswith("push"):
                raise ParameterError(f"analyses: a push sweep needs push potentials, got {potential!r}")
            content = {"part": part, "gripper": gripper, "potential": potential, "scene": scene,
                       "files": self._file_digests(part, gripper, scene), "options": options,
                       "analyses": settings, "order": d["analyses"], "replicate": rep}
            job_id = hashlib.sha256(_canonical(content).encode()).hexdigest()[:16]
            if job_id not in jobs:
                jobs[job_id] = Job(job_id, job_seed(job_id, d["seed"]), content, params, str(self.base_dir), entry)
        return list(jobs.values())

    @property
    def grid_keys(self) -> List[str]:
        """The grid's keys, in the batch file's order (one column each in the jobs table)."""
        return list(self.data["grid"])


def load_spec(spec: Union["BatchSpec", str, Path, Dict[str, Any]]) -> BatchSpec:
    """A :class:`BatchSpec` from itself, a batch file path or a dictionary."""
    if isinstance(spec, BatchSpec):
        return spec
    if isinstance(spec, dict):
        return BatchSpec.from_dict(spec)
    if isinstance(spec, (str, Path)):
        return BatchSpec.from_file(spec)
    raise ParameterError(f"spec must be a BatchSpec, a batch file or a dict, got {type(spec).__name__}")


# --- the sections of a batch file, each checked by its own function (in the file's order) -------

def _scene_lists(d: Dict[str, Any]) -> Dict[str, List[str]]:
    """``parts`` with ``grippers`` (and ``potentials``), or ``scenes``."""
    if "scenes" not in d and not ("parts" in d and "grippers" in d):
        raise ParameterError("batch: give 'parts' and 'grippers' (and 'potentials'), or 'scenes'")
    if ("parts" in d) != ("grippers" in d):
        raise ParameterError(f"batch: 'parts' needs 'grippers' and back (missing "
                             f"{'grippers' if 'parts' in d else 'parts'!r})")
    out: Dict[str, List[str]] = {key: _list_of_str(d[key], key) for key in ("parts", "grippers", "scenes") if key in d}
    out["potentials"] = _list_of_str(d.get("potentials", ["none"]), "potentials")
    return out


def _options(opts: Any) -> Dict[str, Any]:
    if not isinstance(opts, dict):
        raise ParameterError(f"options must be a mapping, got {opts!r}")
    check_keys(opts, "options", OPTION_KEYS)
    return {k: _check_option(k, v, f"options.{k}") for k, v in opts.items()}


def _analyses(value: Any) -> List[str]:
    """The analyses in their order of :data:`ANALYSES`; ``synth`` unless a push sweep replaces it."""
    analyses = _list_of_str(value, "analyses")
    for i, a in enumerate(analyses):
        check_choice(a, f"analyses[{i}]", ANALYSES)
    if "synth" in analyses and "push" in analyses:
        raise ParameterError("analyses: give 'synth' or 'push' (a push sweep replaces synthesis), not both")
    if "synth" not in analyses and "push" not in analyses:
        analyses = ["synth"] + analyses
    return [a for a in ANALYSES if a in analyses]


def _settings(analysis: str, s: Any, defaults: Any) -> Dict[str, Any]:
    if not isinstance(s, dict):
        raise ParameterError(f"{analysis} must be a mapping, got {s!r}")
    check_keys(s, analysis, defaults)
    return {k: _check_setting(analysis, k, v, f"{analysis}.{k}") for k, v in s.items()}


def _grid(grid: Any) -> Dict[str, List[Any]]:
    if not isinstance(grid, dict):
        raise ParameterError(f"grid must be a mapping of parameter -> list of values, got {grid!r}")
    return {key: _grid_values(key, values) for key, values in grid.items()}


def _grid_values(key: Any, values: Any) -> List[Any]:
    """The checked values of one grid entry: an option, a part's or gripper's parameter, or an
    analysis setting.
    """
    name = f"grid.{key}"
    if not isinstance(key, str):
        raise ParameterError(f"grid: keys must be strings, got {key!r}")
    if not isinstance(values, list) or not values:
        raise ParameterError(f"{name} must be a non-empty list of values, got {values!r}")
    prefix, dot, rest = key.partition(".")
    if dot and prefix in ("part", "gripper"):
        if not rest.isidentifier():
            raise ParameterError(f"{name}: {rest!r} is not a parameter name")
        return [check_number(v, f"{name}[{i}]") for i, v in enumerate(values)]
    if dot and prefix in ANALYSIS_SETTINGS:
        check_keys({rest: None}, f"grid.{prefix}", ANALYSIS_SETTINGS[prefix])
        return [_check_setting(prefix, rest, v, f"{name}[{i}]") for i, v in enumerate(values)]
    if not dot:
        check_keys({key: None}, "grid", [*OPTION_KEYS, "part.NAME", "gripper.NAME", "push.NAME",
                                         "upper.NAME", "simulate.NAME"])
        return [_check_option(key, v, f"{name}[{i}]") for i, v in enumerate(values)]
    raise ParameterError(f"grid: unknown key {key!r}; keys are option names, part.NAME, "
                         "gripper.NAME or push./upper./simulate. settings")


def _cluster(c: Any) -> Dict[str, Any]:
    if not isinstance(c, dict):
        raise ParameterError(f"cluster must be a mapping, got {c!r}")
    check_keys(c, "cluster", ("kind", "jobs", "options"), required=("kind",))
    check_choice(c["kind"], "cluster.kind", list(CLUSTER_KINDS))
    cl = {"kind": c["kind"], "jobs": check_int(c.get("jobs", 1), "cluster.jobs", 1)}
    if not isinstance(c.get("options", {}), dict):
        raise ParameterError("cluster.options must be a mapping (arguments of the dask-jobqueue cluster)")
    cl["options"] = dict(c.get("options", {}))
    return cl


def _outputs(d: Dict[str, Any]) -> Dict[str, Any]:
    """``out``, ``job_timeout`` and ``max_jobs``, those given."""
    out: Dict[str, Any] = {}
    if "out" in d:
        if not isinstance(d["out"], str) or not d["out"]:
            raise ParameterError(f"out must be a folder name, got {d['out']!r}")
        out["out"] = d["out"]
    if d.get("job_timeout") is not None:
        out["job_timeout"] = check_number(d["job_timeout"], "job_timeout", positive=True)
    if "max_jobs" in d:
        out["max_jobs"] = check_int(d["max_jobs"], "max_jobs", 1)
    return out
