"""What the studio's page edits, checked field by field: a scene (a built-in, a scene or result
file), the part's, gripper's and potential's specs that replace its own, the part's pose and the
run's options.  Every message is the library's own one-line error (what the CLI prints),
keyed by the field it belongs to so the page shows it beside that field.

The fields of a part or a gripper are written from the spec's own parameter description: a
library spec's :class:`~ebcage.library._params.Param` list (its limits, default, unit and
documentation), a file spec's options as the spec gives them.  A new parameter of the library
or a new file option appears on the page without a change here.

Examples
--------
>>> st = StudioState.from_request({"scene": None, "object": "hex", "gripper": "parallel-jaw:opening=0.11",
...                                "potential": "gravity", "options": {"samples": "5000"}})
>>> scene, errors = st.build()
>>> errors, scene.name, st.run_options.samples
({}, 'hex in parallel-jaw:opening=0.11', 5000)
>>> [p["name"] for p in describe_spec("parallel-jaw:opening=0.11", "gripper")["params"]][:2]
['opening', 'finger_width']
>>> StudioState.from_request({"object": "hex", "gripper": "parallel-jaw:opening=-1"}).build()[1]
{'gripper.opening': "gripper 'parallel-jaw': opening must be > 0, got -1.0"}
"""

from __future__ import annotations

import functools
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Tuple

import numpy as np

from .._checks import check_number_text, split_key_values
from .._files import exists, located_sources, read_json
from ..errors import EbcageError, SceneError
from ..importing._options import split_file_spec
from ..importing.compose import compose_scene, load_gripper, load_part
from ..importing.compose import load_scene as load_scene_file
from ..library import parse_potential_spec, scenes
from ..library._params import GRIPPERS, PARTS, SUMMARIES
from ..library.specs import spec_params
from ..options import ComplexOptions, check_memory, memory_estimate
from ..results import Result
from ..scene import Scene
from ..slices import SliceGraph

__all__ = ["StudioState", "RunOptions", "describe_spec", "describe_potential", "file_options", "load_any_scene",
           "library_specs"]

#: The options a studio run starts with: small and seeded, so an answer comes quickly and repeats.
DEFAULT_OPTIONS = {"samples": 20_000, "seed": 0, "slices": ComplexOptions.slices, "threshold": 0.0,
                   "max_memory": None, "escape_time": 5.0, "noise": [0.005, 0.005, 0.05], "trials": 2_000}


@dataclass(frozen=True)
class RunOptions:
    """The run's options as the page sets them: the complex's (``complex``), the reported
    cages' energy threshold, the escape-path budget (s) and the pose noise of the success
    readout (standard deviations of x, y, theta; ``trials`` noisy poses).
    """

    complex: ComplexOptions
    threshold: float
    escape_time: float
    noise: Tuple[float, float, float]
    trials: int

    @property
    def samples(self) -> int:
        """Samples of the complex."""
        return self.complex.samples

    def key(self) -> str:
        """What identifies a run of these options (the escape and noise settings excluded)."""
        return json.dumps([self.complex.to_dict(), self.threshold], sort_keys=True)


def _number(text: Any, name: str, **limits: Any) -> float:
    return check_number_text(text, name, **limits)


def _integer(text: Any, name: str, minimum: int, maximum: Optional[int] = None) -> int:
    v = _number(text, name)
    if not float(v).is_integer():
        raise EbcageError(f"{name} must be an integer, got {text!r}")
    v = int(v)
    if v < minimum or (maximum is not None and v > maximum):
        raise EbcageError(f"{name} must be {'>= ' + str(minimum) if maximum is None else f'in [{minimum}, {maximum}]'}"
                          f", got {v}")
    return v


def read_options(raw: Mapping[str, Any], errors: Dict[str, str]) -> Optional[RunOptions]:
    """The run options of the page's ``options`` fields (defaults for those missing); the
    message of a bad one goes to ``errors["options.NAME"]``.
    """
    values = dict(DEFAULT_OPTIONS)
    values.update({k: v for k, v in raw.items() if v is not None and v != ""})
    got: Dict[str, Any] = {}
    readers = {
        "samples": lambda v: _integer(v, "samples", 1),
        "seed": lambda v: _integer(v, "seed", 0),
        "slices": lambda v: _integer(v, "slices", 0, 10_000),
        "threshold": lambda v: _number(v, "threshold", nonnegative=True),
        "max_memory": lambda v: None if v is None else _number(v, "max memory (GB)", positive=True),
        "escape_time": lambda v: _number(v, "escape-path time limit (s)", positive=True, maximum=600),
        "trials": lambda v: _integer(v, "noisy poses", 1, 1_000_000),
    }
    for key, read in readers.items():
        try:
            got[key] = read(values[key])
        except EbcageError as e:
            errors[f"options.{key}"] = str(e)
    noise = values["noise"]
    try:
        if isinstance(noise, str):
            noise = [t for t in noise.replace(",", " ").split() if t]
        if not isinstance(noise, (list, tuple)) or len(noise) != 3:
            raise EbcageError(f"pose noise must be three numbers sx, sy, stheta, got {values['noise']!r}")
        got["noise"] = tuple(_number(v, "pose noise", nonnegative=True) for v in noise)
    except EbcageError as e:
        errors["options.noise"] = str(e)
    if any(k.startswith("options.") for k in errors):
        return None
    try:
        opts = ComplexOptions(samples=got["samples"], seed=got["seed"], slices=got["slices"],
                              max_memory=None if got["max_memory"] is None else got["max_memory"] * 1e9)
    except EbcageError as e:
        errors["options"] = str(e)
        return None
    return RunOptions(opts, got["threshold"], got["escape_time"], got["noise"], got["trials"])


def _limits(p: Any) -> Dict[str, Any]:
    return {"name": p.name, "doc": p.doc, "unit": p.unit, "low": p.low, "high": p.high, "low_open": p.low_open,
            "high_open": p.high_open, "integer": p.integer, "also": p.also, "default": p.default,
            "limits": p.limits()}


def library_specs(kind: str) -> List[Dict[str, str]]:
    """The library's gripper or part names with their one-line summaries (the page's menu)."""
    registry = GRIPPERS if kind == "gripper" else PARTS
    return [{"name": n, "summary": SUMMARIES[f"{kind}:{n}"]} for n in registry]


def describe_spec(spec: Optional[str], kind: str) -> Dict[str, Any]:
    """The fields of a part or gripper spec (``kind``): ``{"kind": "library", "name", "params":
    [{name, doc, unit, low, high, ..., value}]}``, ``{"kind": "file", "path", "options": [{name,
    value}]}`` or ``{"kind": "scene"}`` (no spec: the scene's own geometry).  Raises the spec's
    error for an unknown name.
    """
    if not spec:
        return {"kind": "scene", "spec": None}
    ref = split_file_spec(spec)
    if ref is not None:
        return {"kind": "file", "spec": spec, "path": ref[0],
                "options": [{"name": k, "value": v} for k, v in ref[1].items()],
                "known": file_options(ref[0], kind)}
    name, params = spec_params(spec, kind)
    _, sep, rest = spec.strip().partition(":")
    given = dict(split_key_values(rest, f"{kind} {name!r}", spec)) if sep else {}
    rows = []
    for p in params.values():
        row = _limits(p)
        row["value"] = ",".join(given[p.name]) if p.name in given else p.default
        rows.append(row)
    return {"kind": "library", "spec": spec, "name": name, "params": rows,
            "summary": SUMMARIES[f"{kind}:{name}"]}


_PROBE = "studio_probe_"
_ALLOWED = re.compile(r"unknown (?:key|option) '" + _PROBE + r"'.*?; (?:allowed|options): (?P<names>.+)$")


@functools.lru_cache(maxsize=64)
def _file_options(path: str, kind: str, mtime: float) -> Tuple[str, ...]:
    load = load_part if kind == "part" else load_gripper
    try:
        load(f"{path}:{_PROBE}=1")
    except EbcageError as e:
        m = _ALLOWED.search(str(e))
        if m:
            return tuple(n.strip() for n in m.group("names").split(",") if n.strip())
    return ()


def file_options(path: str, kind: str) -> List[str]:
    """The options a part or gripper file takes, as its loader
    lists them when refusing an unknown one: the file type's own description, so options added
    to a loader appear on the page without a change here.  Empty when the file cannot be read
    (its error is shown when it is loaded).
    """
    try:
        mtime = Path(path).stat().st_mtime
    except OSError:
        return []
    return list(_file_options(str(path), kind, mtime))


_PARAMETERS = re.compile(r"unknown parameter '" + _PROBE + r"'.*?; parameters: (?P<names>.+)$")


def describe_potential(spec: Optional[str]) -> Dict[str, Any]:
    """The fields of a potential spec: ``{"kind": "potential", "name", "options": [{name, value}],
    "known": [...]}`` (``known``: the parameters the potential takes, as the spec grammar lists
    them for an unknown one), or ``{"kind": "scene"}`` (no spec: the scene's own potential).

    Examples
    --------
    >>> d = describe_potential("push:direction=1,0,force=2")
    >>> [o["value"] for o in d["options"]], d["known"]
    (['1,0', '2'], ['direction', 'force', 'friction', 'gripper_mass', 'g'])
    """
    if not spec:
        return {"kind": "scene", "spec": None}
    name, sep, rest = spec.strip().partition(":")
    name = name.strip()
    known: List[str] = []
    try:
        parse_potential_spec(f"{name}:{_PROBE}=1", object_mass=1.0)
    except EbcageError as e:
        m = _PARAMETERS.search(str(e))
        if m is None and "unknown potential" in str(e):
            raise
        if m and not m.group("names").startswith("none"):
            known = [n.strip() for n in m.group("names").split(",") if n.strip()]
    items = split_key_values(rest, f"potential {name!r}", spec) if sep else []
    return {"kind": "potential", "spec": spec, "name": name, "known": known,
            "options": [{"name": k, "value": ",".join(v)} for k, v in items]}


_LABELLED = re.compile(r"^(?:gripper|part|object|potential) '[^']*': (?P<key>[A-Za-z_][A-Za-z0-9_]*)\b")
_FILE_OPTION = re.compile(r"^[^:]+: (?:unknown (?:option|key|parameter) '(?P<unknown>[^']+)'"
                          r"|(?P<key>[A-Za-z_][A-Za-z0-9_]*)\b)")


def _field_of(message: str, kind: str, desc: Dict[str, Any]) -> str:
    """The page field a spec's error belongs to: the parameter or option its message names
    (``gripper 'x': opening must be ...``), else the spec's own field.
    """
    names = [p["name"] for p in desc.get("params", [])] + [o["name"] for o in desc.get("options", [])]
    m = _FILE_OPTION.match(message) or _LABELLED.match(message)
    if m:
        key = m.groupdict().get("unknown") or m.group("key")
        if key in names:
            return f"{kind}.{key}"
    return kind


def _check_library_params(spec: str, kind: str, desc: Dict[str, Any], errors: Dict[str, str]) -> None:
    """Each given parameter of a library spec checked on its own (all bad fields at once)."""
    fn = (GRIPPERS if kind == "gripper" else PARTS)[desc["name"]]
    label = fn.label
    for p in fn.params:
        row = next(r for r in desc["params"] if r["name"] == p.name)
        try:
            p.check(check_number_text(row["value"], f"{label}: {p.name}"), label)
        except EbcageError as e:
            errors[f"{kind}.{p.name}"] = str(e)


def load_any_scene(spec: str) -> Scene:
    """A built-in scene's name, a scene file (file references allowed) or a result file (its scene)."""
    if spec in scenes.names() and not exists(spec):
        return scenes.load(spec)
    p = Path(spec)
    if p.suffix.lower() != ".json" and not exists(p):
        raise SceneError(f"no scene file {spec!r} and no built-in scene of that name "
                         f"(built-ins: {', '.join(scenes.names())})")
    data = located_sources(read_json(p, "scene or result file"), p)
    if isinstance(data, Mapping) and "cages" in data and "scene" in data:
        return Result.from_dict(data, where=p.name).scene
    return load_scene_file(p)


def specs_of(scene: Scene) -> Dict[str, Optional[str]]:
    """The library or file specs a scene records in its ``source`` (None where it has none)."""
    out: Dict[str, Optional[str]] = {"object": None, "gripper": None}
    src = scene.source or {}
    for key in out:
        rec = src.get(key)
        if isinstance(rec, Mapping) and isinstance(rec.get("library"), str):
            out[key] = rec["library"]
    return out


@dataclass
class StudioState:
    """One request of the page: the scene and what replaces its parts, the pose, the options."""

    scene: Optional[str] = None
    object: Optional[str] = None
    gripper: Optional[str] = None
    potential: Optional[str] = None
    pose: Optional[List[Any]] = None
    options: Dict[str, Any] = field(default_factory=dict)
    selected: Optional[int] = None

    @classmethod
    def from_request(cls, d: Mapping[str, Any]) -> "StudioState":
        """The state of the page's request ``d`` (blank texts read as absent; checked by :meth:`build`)."""
        def text(key: str) -> Optional[str]:
            v = d.get(key)
            return v.strip() if isinstance(v, str) and v.strip() else None
        pose = d.get("pose")
        sel = d.get("selected")
        return cls(scene=text("scene"), object=text("object"), gripper=text("gripper"), potential=text("potential"),
                   pose=list(pose) if isinstance(pose, (list, tuple)) else None,
                   options=dict(d.get("options") or {}) if isinstance(d.get("options"), Mapping) else {},
                   selected=sel if isinstance(sel, int) and not isinstance(sel, bool) else None)

    def describe(self) -> Dict[str, Dict[str, Any]]:
        """The part's and the gripper's field descriptions (an unknown name: a ``"bad"`` kind)."""
        out = {}
        for key, kind in (("object", "part"), ("gripper", "gripper")):
            try:
                out[key] = describe_spec(getattr(self, key), kind)
            except EbcageError as e:
                out[key] = {"kind": "bad", "spec": getattr(self, key), "error": str(e)}
        try:
            out["potential"] = describe_potential(self.potential)
        except EbcageError as e:
            out["potential"] = {"kind": "bad", "spec": self.potential, "error": str(e)}
        return out

    def build(self) -> Tuple[Optional[Scene], Dict[str, str]]:
        """The scene of this request and the messages of its bad fields (empty when it is fine)."""
        errors: Dict[str, str] = {}
        self.run_options = read_options(self.options, errors)
        base = None
        if self.scene:
            try:
                base = load_any_scene(self.scene)
            except EbcageError as e:
                errors["scene"] = str(e)
        elif not (self.object and self.gripper):
            errors["scene"] = "no scene: give a scene file or built-in name, or a part and a gripper"
        desc = self.describe()
        parts: Dict[str, Any] = {}
        for key, kind, load in (("object", "part", load_part), ("gripper", "gripper", load_gripper)):
            spec, d = getattr(self, key), desc[key]
            if not spec:
                if base is None and "scene" not in errors:
                    errors[key] = f"no {kind}: give a {kind} spec or a scene"
                continue
            if d["kind"] == "bad":
                errors[key] = d["error"]
                continue
            if d["kind"] == "library":
                _check_library_params(spec, kind, d, errors)
                if any(k.startswith(f"{key}.") for k in errors):
                    continue
            try:
                parts[key] = load(spec)
            except EbcageError as e:
                errors[_field_of(str(e), key, d)] = str(e)
        if errors:
            return None, errors
        try:
            if base is not None and not parts:
                scene = base
            else:
                d = base.to_dict() if base is not None else {}
                obj = self.object if "object" in parts else d["object"]
                grip = self.gripper if "gripper" in parts else d["gripper"]
                pot = base.potential if base is not None else "none"
                name = base.name if base is not None else None
                scene = compose_scene(obj, grip, pot, name=name)
            if self.potential:
                try:
                    scene = scene.with_potential(parse_potential_spec(self.potential, scene.mass))
                except EbcageError as e:
                    errors[_field_of(str(e), "potential", desc["potential"])] = str(e)
                    return None, errors
            scene = _with_specs(scene, self.object if "object" in parts else None,
                                self.gripper if "gripper" in parts else None)
        except EbcageError as e:
            errors["scene"] = str(e)
            return None, errors
        try:
            self.pose_value = self.read_pose(scene)
        except EbcageError as e:
            errors["pose"] = str(e)
            return None, errors
        return scene, errors

    def read_pose(self, scene: Scene) -> np.ndarray:
        """The part's pose (default: its placement in the scene, theta 0)."""
        if self.pose is None:
            return np.array([*scene.centroid, 0.0])
        if len(self.pose) != 3:
            raise EbcageError(f"pose must be x, y, theta, got {self.pose!r}")
        q = np.array([_number(v, n) for v, n in zip(self.pose, ("pose x", "pose y", "pose theta"))])
        q[2] = math.remainder(q[2], 2 * math.pi)
        return q

    def memory_refusal(self, scene: Scene) -> Optional[str]:
        """The reason a run of these options on ``scene`` is refused (its memory estimate is
        above the limit), or None: the same check, and message, as the synthesis's.
        """
        if self.run_options is None:  # bad options: their fields' errors say why
            return None
        o = self.run_options.complex
        try:
            slabs = SliceGraph.slab_count(scene, o.slices)
            check_memory(memory_estimate(o.samples, 0, o.copies, scene, o.periodic, o.refine, slabs),
                         o.memory_limit, "sampling")
        except EbcageError as e:
            return str(e)
        return None


def _with_specs(scene: Scene, object_spec: Optional[str], gripper_spec: Optional[str]) -> Scene:
    """The scene with the library specs of its part and gripper recorded in ``source`` (a scene
    saved by the studio loads back with its sliders).
    """
    src = dict(scene.source or {})
    for key, spec in (("object", object_spec), ("gripper", gripper_spec)):
        if spec and split_file_spec(spec) is None:
            src[key] = dict(src.get(key) or {}, library=spec)
    if not src:
        return scene
    return Scene(scene.polygon, scene.gripper, scene.potential, scene.mass, scene.name, holes=scene.holes,
                 gripper_holes=scene.gripper_holes, reference=scene.reference, original=scene.original, source=src)
