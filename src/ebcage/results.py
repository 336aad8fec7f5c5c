"""What a run returns: cages with their certified energies, and the result of a run.

:class:`Cage` (one pose and its bound), :class:`PushCage` (the same for one push direction)
and :class:`Result` (the cages of a run, its parameters, statistics and timings, and the H2
pairs they were read from), with their JSON form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Dict, List, Optional, Tuple, Union

import numpy as np

from ._checks import check_choice, check_int, check_pose, check_vector
from ._files import json_text, located_sources, read_json
from ._version import __version__
from .errors import EbcageError, SceneError
from .persistence import VoidPairs
from .scene import Scene
from .tolerances import SYMMETRY_RTOL

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["Cage", "PushCage", "Result", "HISTORY_KEYS", "refinement_history", "symmetry_order", "merge_symmetric",
           "symmetric_duplicates_dropped"]


@dataclass
class Cage:
    """An energy-bounded cage: a collision-free pose and a certified lower bound ``energy``
    on its minimum escape energy (``inf`` for a complete cage).
    """

    pose: np.ndarray
    energy: float
    birth: float
    death: float
    node: int = -1
    upper: Optional[float] = None       # from an explicit escape path, if searched
    path_length: Optional[int] = None   # poses on that path
    certified_by: str = "complex"       # which certificate gave ``energy``: "complex" or "slices"
    found_by: str = "complex"           # where the pose comes from: a void of the complex or of the slices

    @property
    def complete(self) -> bool:
        """Whether the cage is complete: no escape at any energy (``energy`` is infinite)."""
        return math.isinf(self.energy)

    @property
    def persistence(self) -> float:
        """Birth minus death of the cage's void in the diagram."""
        return self.birth - self.death

    def to_dict(self) -> Dict[str, Any]:
        """The cage as plain JSON types (one entry of a result file's ``cages``)."""
        def fin(v: float) -> Optional[float]:
            return None if math.isinf(v) else float(v)
        d = {"pose": [float(v) for v in self.pose], "energy": fin(self.energy),
             "complete": self.complete, "birth": fin(self.birth), "death": float(self.death),
             "persistence": fin(self.persistence), "certified_by": self.certified_by, "found_by": self.found_by}
        if self.path_length is not None:
            d["upper"] = None if self.upper is None else float(self.upper)
            d["path_length"] = self.path_length
        return d


@dataclass
class Result:
    """Outcome of a synthesis run: the cages (highest energy first) and how they were found."""

    scene: Scene
    cages: List[Cage]
    parameters: Dict[str, Any]
    stats: Dict[str, Any]
    timings: Dict[str, Any]   # seconds by stage (a push sweep's per_direction: a list of them)
    pairs: Optional[VoidPairs] = field(repr=False)  # None for a result read from a file
    reported_pairs: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0, int))
    sweep: List[Tuple[float, "Result"]] = field(repr=False, default_factory=list)  # push: (angle, result)
    # how the best bound grew: one row per round of a refined or anytime run (see HISTORY_KEYS)
    history: List[Dict[str, Any]] = field(repr=False, default_factory=list)
    # an anytime run (ebcage.anytime): its target, limits and which stop ended it
    anytime: Optional[Dict[str, Any]] = field(repr=False, default=None)

    @property
    def best(self) -> Optional[Cage]:
        """The cage of highest certified energy (``None`` without cages)."""
        return self.cages[0] if self.cages else None

    def to_dict(self) -> Dict[str, Any]:
        """The result as plain JSON types: the result file (see "File formats" in the docs)."""
        p = self.parameters
        d: Dict[str, Any] = {
            "ebcage": __version__,
            "scene": self.scene.to_dict(),
            "samples": p["samples"], "colliding": self.stats["colliding"], "copies": p["copies"],
            "seed": p["seed"], "rho": self.scene.rho,
            "lambda": p["lam"], "eps": p["eps"], "nu": p["nu"], "filtration": p["filtration"],
            "periodic": p["periodic"], "threshold": p["threshold"],
            "potential": self.scene.potential.to_dict(),
            "stats": self.stats,
            "cages": [c.to_dict() for c in self.cages],
            "timings": {k: [round(x, 6) for x in v] if isinstance(v, list) else round(v, 6)
                        for k, v in self.timings.items()},
        }
        for k in ("slices", "slice_rounds"):
            if p.get(k) is not None:
                d[k] = int(p[k])
        if self.history:
            d["history"] = [_history_row(r) for r in self.history]
        if self.anytime is not None:
            d["anytime"] = dict(self.anytime)
        return d

    def to_json(self, path: Union[str, Path, None] = None, indent: int = 1) -> str:
        """The result as JSON text; with ``path``, also written there (atomically)."""
        return json_text(self.to_dict(), path, check_int(indent, "indent", 0))

    @classmethod
    def from_dict(cls, d: Any, where: str = "result") -> "Result":
        """A result read back from its JSON form (:meth:`to_dict`), at full precision.

        The H2 diagram is not stored in the file, so ``pairs`` is None.  ``where`` names the
        source in messages.

        Raises
        ------
        SceneError
            If ``d`` is not an ebcage result (a scene file given instead is named as such).
        """
        if not isinstance(d, dict):
            raise SceneError(f"{where}: not an ebcage result (expected a JSON object)")
        if "cages" not in d or "scene" not in d:
            if "object" in d and "gripper" in d:
                raise SceneError(f"{where}: this is a scene file, not a result; run 'ebcage synth' on it "
                                 "(a result is what 'ebcage synth SCENE --out RESULT.json' writes)")
            raise SceneError(f"{where}: not an ebcage result (needs 'scene' and 'cages'; "
                             "write one with 'ebcage synth SCENE --out RESULT.json')")
        try:
            scene = Scene.from_dict(d["scene"])
        except SceneError as e:
            raise SceneError(f"{where}: scene: {e}") from None
        if not isinstance(d["cages"], list):
            raise SceneError(f"{where}: 'cages' must be a list")
        cages = [_cage_from_dict(c, f"{where}: cages[{i}]", scene) for i, c in enumerate(d["cages"])]
        params = {"samples": d.get("samples"), "seed": d.get("seed"), "copies": d.get("copies"),
                  "lam": d.get("lambda"), "eps": d.get("eps"), "nu": d.get("nu"),
                  "filtration": d.get("filtration"), "periodic": d.get("periodic"),
                  "threshold": d.get("threshold", 0.0), "version": d.get("ebcage")}
        for k in ("directions", "angle_limit", "slices", "slice_rounds"):
            if k in d:
                params[k] = d[k]
        stats: Dict[str, Any] = d["stats"] if isinstance(d.get("stats"), dict) else {}
        stats.setdefault("colliding", d.get("colliding"))
        timings: Dict[str, Any] = d["timings"] if isinstance(d.get("timings"), dict) else {}
        history = d.get("history", [])  # files of before the history have none
        if not isinstance(history, list):
            raise SceneError(f"{where}: 'history' must be a list of rounds")
        history = [_history_from_dict(r, f"{where}: history[{i}]") for i, r in enumerate(history)]
        anytime = d.get("anytime")
        if anytime is not None and not isinstance(anytime, dict):
            raise SceneError(f"{where}: 'anytime' must be an object")
        return cls(scene=scene, cages=cages, parameters=params, stats=stats, timings=timings, pairs=None,
                   history=history, anytime=anytime)

    @classmethod
    def from_json(cls, path: Union[str, Path]) -> "Result":
        """A result file written by ``ebcage synth --out`` or :meth:`to_json`."""
        data = located_sources(read_json(path, "result file"), path)
        return cls.from_dict(data, Path(path).name)

    def plot(self, path: Union[str, Path, None] = None, top: int = 6, **options: Any) -> "Figure":
        """Figure: the gripper with the part at the best cages, and the H2 persistence diagram
        (options of :func:`ebcage.plotting.plot_result`: ``panels``, ``size``, ``dpi``, ``unit``).
        """
        from .plotting import plot_result
        return plot_result(self, path=path, top=top, **options)

    def __repr__(self) -> str:
        best = self.best
        b = "no cage" if best is None else \
            ("best: complete cage" if best.complete else f"best energy >= {best.energy:.6g}")
        return (f"<Result {self.scene.name!r}: {len(self.cages)} cage(s), {b}; "
                f"{self.parameters.get('samples', '?')} samples, seed {self.parameters.get('seed', '?')}>")

    def report(self, path: Union[str, Path], **options: Any) -> Path:
        """Write the interactive HTML report of this run (:func:`ebcage.report.run_report`):
        one self-contained file, no network needed to open it.
        """
        from .report import run_report
        return run_report(self, path, **options)

    def _repr_html_(self) -> Optional[str]:
        """Jupyter shows a result as its interactive report; None (the plain repr) without
        the report extra.
        """
        try:
            from .report import notebook_html
            return notebook_html(self)
        except ImportError:  # pragma: no cover - without ebcage[report]
            return None

    def summary(self, top: int = 5) -> str:
        """The summary ``ebcage synth`` prints: the run in one line, then the ``top`` best cages."""
        top = check_int(top, "top", 0)
        lines = [f"{self.scene.name}: {len(self.cages)} cage(s) from {self.parameters['samples']} samples "
                 f"({self.stats['colliding']} in collision) in {self.timings['total']:.2f} s"]
        if self.stats.get("uncertified", 0) > 0.25 * max(1, self.stats.get("nodes", 1)):
            lines.append(f"  note: {self.stats['uncertified']} of {self.stats['nodes']} tetrahedra could not be "
                         "certified against the missing theta copies and were joined to the outside "
                         "(sound, but bounds are lost): raise --copies")
        if self.anytime is not None:
            a = self.anytime
            gap = "unknown" if a.get("gap") is None else f"{100 * a['gap']:.3g} %"
            lines.append(f"  anytime: stopped by {str(a.get('stopped_by')).replace('_', ' ')} after {a.get('rounds')} "
                         f"round(s); gap {gap} (target {100 * a['target_gap']:.3g} %)")
        for i, c in enumerate(self.cages[:top]):
            e = "complete cage" if c.complete else f"energy >= {c.energy:.6g}"
            if c.path_length is not None:
                e += ", no escape path found" if c.upper is None else f", <= {c.upper:.6g} (escape path)"
            x, y, th = c.pose
            lines.append(f"  #{i + 1}: pose ({x:.4g}, {y:.4g}, {th:.4f} rad)  {e}")
        return "\n".join(lines)


@dataclass
class PushCage(Cage):
    """A cage for one push direction; ``energy`` is F times ``normalized_energy``."""

    direction: np.ndarray = None  # type: ignore[assignment]
    angle: float = 0.0
    force: float = 1.0
    reachable: bool = True

    @property
    def normalized_energy(self) -> float:
        """Energy over the pushing force: the distance the part must travel against the push."""
        return self.energy / self.force

    def to_dict(self) -> Dict[str, Any]:
        """The cage as plain JSON types, with its push direction, angle and normalised energy."""
        d = super().to_dict()
        d.update(direction=[float(v) for v in self.direction], angle=float(self.angle),
                 normalized_energy=None if self.complete else float(self.normalized_energy),
                 reachable=bool(self.reachable))
        return d


#: The fields of one history row: the round (0: the first pass), the samples drawn so far (the
#: workspace-equivalent count of ``--samples``), the colliding samples kept, the best cage's
#: certified lower bound (``inf``: a complete cage; None: no cage), its escape-path upper bound
#: (None: not searched or not found), the relative gap (upper - lower) / upper, and the seconds
#: since the run started.
HISTORY_KEYS = ("round", "samples", "colliding", "lower", "upper", "gap", "seconds")


def refinement_history(rounds: List[Dict[str, Any]], before: List[Tuple[Optional[float], float]], samples: int,
                       colliding: int, lower: Optional[float], seconds: float) -> List[Dict[str, Any]]:
    """History rows of a refined complex: the state before each refinement round, then the final one.

    ``rounds`` are the complex's refinement records (``drawn``, ``colliding`` of each round),
    ``before`` the best cage's certified bound before each round and the round's seconds;
    ``samples``, ``colliding``, ``lower`` and ``seconds`` describe the final state.  Each
    round's bound is certified for the complex of that round (a later round only adds samples).

    Examples
    --------
    >>> rows = refinement_history([{"drawn": 500, "colliding": 400}], [(0.2, 1.5)], 1500, 600, 0.25, 2.0)
    >>> [(r["samples"], r["colliding"], r["lower"], r["seconds"]) for r in rows]
    [(1000, 200, 0.2, 0.5), (1500, 600, 0.25, 2.0)]
    """
    first = seconds - sum(s for _, s in before)  # the first pass (its rounds' seconds taken off)
    rows, elapsed = [], first
    for k, (rec, (low, secs)) in enumerate(zip(rounds, before)):
        later = rounds[k:]
        rows.append({"round": k, "samples": samples - sum(r["drawn"] for r in later),
                     "colliding": colliding - sum(r["colliding"] for r in later), "lower": low,
                     "upper": None, "gap": None, "seconds": elapsed})
        elapsed += secs
    rows.append({"round": len(rows), "samples": samples, "colliding": colliding, "lower": lower,
                 "upper": None, "gap": None, "seconds": seconds})
    return rows


def _history_row(r: Dict[str, Any]) -> Dict[str, Any]:
    """A history row in its JSON form: an infinite lower bound is null with ``complete`` true."""
    lower = r.get("lower")
    out = {k: r.get(k) for k in HISTORY_KEYS}
    out["lower"] = None if lower is None or math.isinf(lower) else float(lower)
    out["complete"] = lower is not None and math.isinf(lower)
    out["seconds"] = None if r.get("seconds") is None else round(float(r["seconds"]), 6)
    if r.get("pose") is not None:
        out["pose"] = [float(v) for v in r["pose"]]
    return out


def _history_from_dict(r: Any, where: str) -> Dict[str, Any]:
    if not isinstance(r, dict):
        raise SceneError(f"{where} must be an object")
    out: Dict[str, Any] = {}
    for k in ("round", "samples", "colliding"):
        v = r.get(k)
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 0):
            raise SceneError(f"{where}.{k} must be a non-negative integer, got {v!r}")
        out[k] = v
    for k in ("upper", "gap", "seconds"):
        out[k] = _number_or_none(r.get(k), f"{where}.{k}")
    lower = _number_or_none(r.get("lower"), f"{where}.lower")
    out["lower"] = math.inf if lower is None and r.get("complete") else lower
    if r.get("pose") is not None:
        out["pose"] = check_pose(r["pose"], f"{where}.pose", error=SceneError)
    return out


def _number_or_none(v: Any, where: str) -> Optional[float]:
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise SceneError(f"{where} must be a finite number or null, got {v!r}")
    return float(v)


def _cage_from_dict(c: Any, where: str, scene: Scene) -> Cage:
    if not isinstance(c, dict) or "pose" not in c:
        raise SceneError(f"{where} has no 'pose'")
    try:
        pose = check_pose(c["pose"], f"{where}.pose", error=SceneError)
    except EbcageError as e:
        raise SceneError(str(e)) from None
    energy = _number_or_none(c.get("energy"), f"{where}.energy")
    if energy is not None and energy < 0:
        raise SceneError(f"{where}.energy must be non-negative, got {energy}")
    birth = _number_or_none(c.get("birth"), f"{where}.birth")
    death = _number_or_none(c.get("death"), f"{where}.death")
    fields: Dict[str, Any] = dict(pose=pose, energy=math.inf if energy is None else energy,
                  birth=math.inf if birth is None else birth, death=math.nan if death is None else death,
                  upper=_number_or_none(c.get("upper"), f"{where}.upper"), path_length=c.get("path_length"),
                  certified_by=check_choice(c.get("certified_by", "complex"), f"{where}.certified_by",
                                            ("complex", "slices"), error=SceneError),
                  found_by=check_choice(c.get("found_by", "complex"), f"{where}.found_by",
                                        ("complex", "slices"), error=SceneError))
    if "direction" in c:
        direction = check_vector(c["direction"], f"{where}.direction", 2, error=SceneError)
        return PushCage(**fields, direction=direction, angle=float(c.get("angle", 0.0)),
                        force=scene.potential.force if scene.potential.kind == "push" else 1.0,
                        reachable=bool(c.get("reachable", True)))
    return Cage(**fields)


def symmetry_order(scene: Scene, rel_tol: float = SYMMETRY_RTOL) -> int:
    """The order k of the part's rotational symmetry about its reference point: the largest k
    such that turning the part by 2 pi / k maps it onto itself (1 for an asymmetric part).

    Vertices (and holes' vertices) must map onto vertices within ``rel_tol`` of ``rho``.

    Examples
    --------
    >>> from ebcage.library import compose_scene
    >>> symmetry_order(compose_scene("star:points=6", "parallel-jaw", "none"))
    6
    >>> symmetry_order(compose_scene("L", "parallel-jaw", "none"))
    1
    """
    import shapely

    rings = [np.asarray(scene.local_polygon, float)] + [np.asarray(h, float) for h in scene.local_holes]
    n = len(rings[0])
    tol = rel_tol * scene.rho
    # nearest vertices from a spatial index: linear memory (a dense distance table of a
    # 10,000-gon takes gigabytes)
    trees = [(r, shapely.STRtree(shapely.points(r))) for r in rings]

    def lands_on_vertices(turned: np.ndarray, tree: "shapely.STRtree") -> bool:
        found, dist = tree.query_nearest(shapely.points(turned), max_distance=2 * tol, return_distance=True,
                                         all_matches=False)
        return len(found[0]) == len(turned) and float(dist.max(initial=0.0)) <= tol

    for k in range(n, 1, -1):
        if n % k:
            continue
        c, s = math.cos(2 * math.pi / k), math.sin(2 * math.pi / k)
        rot = np.array([[c, s], [-s, c]])
        if all(lands_on_vertices(r @ rot, tree) for r, tree in trees):  # every turned vertex on a vertex
            return k
    return 1


def symmetric_duplicates_dropped(cages: List[Cage], scene: Scene, xy_tol: Optional[float] = None,
                                 angle_tol: float = 0.15) -> List[int]:
    """Indices of the cages to keep when those a rotational symmetry of the part maps onto a
    cage kept before them are dropped (see :func:`merge_symmetric`).
    """
    k = symmetry_order(scene)
    if k == 1 or len(cages) < 2:
        return list(range(len(cages)))
    tol = 0.25 * scene.rho if xy_tol is None else xy_tol
    period = 2 * math.pi / k
    kept: List[int] = []
    for i, c in enumerate(cages):
        same = False
        for j in kept:
            d = cages[j]
            if getattr(c, "angle", None) != getattr(d, "angle", None):
                continue
            turn = (float(c.pose[2]) - float(d.pose[2])) % (2 * math.pi)
            dth = turn % period
            if np.hypot(*(c.pose[:2] - d.pose[:2])) <= tol and min(dth, period - dth) <= angle_tol \
                    and min(turn, 2 * math.pi - turn) > angle_tol:
                same = True
                break
        if not same:
            kept.append(i)
    return kept


def merge_symmetric(cages: List[Cage], scene: Scene, xy_tol: Optional[float] = None,
                    angle_tol: float = 0.15) -> List[Cage]:
    """Drop cages that a rotational symmetry of the part maps onto a cage kept before them.

    A part with k-fold symmetry placed at theta and at theta + 2 pi j / k is the same physical
    grasp; both bounds are certified lower bounds of the same u*, so the higher one (the
    earlier cage, as ``cages`` is sorted by energy) is kept.  Poses match when their centroids
    are within ``xy_tol`` (default a quarter of rho) and their angles within ``angle_tol`` of a
    symmetry turn (but not of no turn at all: those are distinct cages).  Push cages match only
    within one push direction.
    """
    return [cages[i] for i in symmetric_duplicates_dropped(cages, scene, xy_tol, angle_tol)]
