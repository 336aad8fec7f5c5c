"""Stage 6: EBCS-2D end to end, from a scene to energy-bounded cages ranked by energy.

Functional entry point :func:`synthesize`; :class:`CageComplex` keeps the sampled,
lifted and triangulated stack so that several potentials (push directions) or pose
queries reuse it.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

import numpy as np

from . import __version__
from .complex import DualGraph, WeightedComplex, build_complex, dual_graph
from .errors import ParameterError
from .lifting import LiftedSamples, lift, lifted_to_pose
from .persistence import RULES, Filtration, VoidPairs, filtration_values, void_pairs
from .sampling import check_samples, sample_collisions
from .scene import Scene

__all__ = ["Cage", "Result", "CageComplex", "synthesize"]

Progress = Callable[[str, float], None]


@dataclass
class Cage:
    """An energy-bounded cage: a collision-free pose and a certified lower bound ``energy``
    on its minimum escape energy (``inf`` for a complete cage)."""

    pose: np.ndarray
    energy: float
    birth: float
    death: float
    node: int = -1
    upper: Optional[float] = None       # from an explicit escape path, if searched
    path_length: Optional[int] = None   # poses on that path

    @property
    def complete(self) -> bool:
        return math.isinf(self.energy)

    @property
    def persistence(self) -> float:
        return self.birth - self.death

    def to_dict(self) -> Dict[str, Any]:
        fin = lambda v: None if math.isinf(v) else float(v)  # noqa: E731
        d = {"pose": [float(v) for v in self.pose], "energy": fin(self.energy),
             "complete": self.complete, "birth": fin(self.birth), "death": float(self.death),
             "persistence": fin(self.persistence)}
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
    timings: Dict[str, float]
    pairs: VoidPairs = field(repr=False)
    reported_pairs: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0, int))
    sweep: List[Tuple[float, "Result"]] = field(repr=False, default_factory=list)  # push: (angle, result)

    @property
    def best(self) -> Optional[Cage]:
        return self.cages[0] if self.cages else None

    def to_dict(self) -> Dict[str, Any]:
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
        return d

    def to_json(self, path: Union[str, Path, None] = None, indent: int = 1) -> str:
        """The result as JSON text; with ``path``, also written there (atomically)."""
        text = json.dumps(self.to_dict(), indent=indent)
        if path is not None:
            from .io import write_text_atomic
            write_text_atomic(path, text + "\n")
        return text

    def plot(self, path: Union[str, Path, None] = None, top: int = 6):
        """Figure: the gripper with the part at the best cages, and the H2 persistence diagram."""
        from .plotting import plot_result
        return plot_result(self, path=path, top=top)

    def add_upper_bounds(self, time_limit: float = 60.0, progress: bool = False) -> None:
        """Search an explicit escape path from every cage: sets ``cage.upper`` (None when no
        path was found within ``time_limit`` seconds per cage)."""
        import sys
        from .analysis import escape_path
        t0 = time.perf_counter()
        for i, c in enumerate(self.cages):
            if progress:
                print(f"\r  escape paths  {i + 1}/{len(self.cages)}", end="", file=sys.stderr, flush=True)
            esc = escape_path(self.scene, c.pose, time_limit=time_limit)
            c.upper, c.path_length = (esc.upper if esc.found else None), len(esc.path)
            if esc.found and not c.complete and esc.upper < c.energy - 1e-9 * max(1.0, abs(c.energy)):
                raise AssertionError(f"soundness violation: lower bound {c.energy} above upper {esc.upper}")
        if progress and self.cages:
            print(file=sys.stderr)
        self.timings["upper_bound"] = time.perf_counter() - t0

    def summary(self, top: int = 5) -> str:
        lines = [f"{self.scene.name}: {len(self.cages)} cage(s) from {self.parameters['samples']} samples "
                 f"({self.stats['colliding']} in collision) in {self.timings['total']:.2f} s"]
        if self.stats.get("uncertified", 0) > 0.25 * max(1, self.stats.get("nodes", 1)):
            lines.append(f"  note: {self.stats['uncertified']} of {self.stats['nodes']} tetrahedra could not be "
                         "certified against the missing theta copies and were joined to the outside "
                         "(sound, but bounds are lost): raise --copies")
        for i, c in enumerate(self.cages[:top]):
            e = "complete cage" if c.complete else f"energy >= {c.energy:.6g}"
            if c.path_length is not None:
                e += ", no escape path found" if c.upper is None else f", <= {c.upper:.6g} (escape path)"
            x, y, th = c.pose
            lines.append(f"  #{i + 1}: pose ({x:.4g}, {y:.4g}, {th:.4f} rad)  {e}")
        return "\n".join(lines)


class CageComplex:
    """The sampled, lifted and triangulated configuration space of a scene.

    Built once; :meth:`cages` then runs filtration, persistence and extraction for any
    linear potential, which is what a push-direction sweep needs.

    Parameters
    ----------
    scene : Scene
    samples : int
        Poses drawn uniformly in the workspace (only those in collision are kept).
    seed : int
    copies : int
        R: the lifted stack has 2R + 1 copies of the samples along z.
    lam : float
        lambda, the scale of theta in the lift: z = lambda rho theta.
    eps, nu : float
        Radius safety: r = nu (depth - eps) / sqrt(1 + 1/lambda^2); ``eps=None`` picks
        1e-9 of the workspace size.
    periodic : bool
        Identify the copies periodically (default).  Without it a part that can spin
        in its cavity leaves through the top of the stack and its cage is missed.
    threads : int
        0 uses every core.  The result does not depend on it.
    """

    def __init__(self, scene: Scene, samples: int = 200_000, seed: int = 0, copies: int = 2,
                 lam: float = 1.0, eps: Optional[float] = None, nu: float = 0.99,
                 periodic: bool = True, threads: int = 0, progress: Optional[Progress] = None,
                 max_memory: Optional[float] = None):
        if not isinstance(scene, Scene):
            raise ParameterError("scene must be an ebcage.Scene")
        self.scene = scene
        self.samples = check_samples(samples)
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ParameterError(f"seed must be a non-negative integer, got {seed!r}")
        self.seed = int(seed)
        self.copies, self.lam, self.nu, self.periodic = copies, float(lam), float(nu), bool(periodic)
        # rounding of depths grows with the coordinates' magnitude, not only the scene's size
        far = float(np.abs(np.concatenate([scene.polygon, *scene.gripper])).max())
        self.eps = 1e-9 * scene.half_width + 1e-12 * far if eps is None else float(eps)
        self.threads = int(threads)
        self.timings: Dict[str, float] = {}
        say = progress or (lambda stage, seconds: None)
        limit = default_memory_limit() if max_memory is None else float(max_memory)
        check_memory(estimate_memory(self.samples, 0, copies), limit, "sampling")
        t0 = time.perf_counter()

        hits = sample_collisions(scene, self.samples, self.seed, self.threads)
        self.colliding = len(hits.poses)
        self.lifted: LiftedSamples = lift(hits.poses, hits.depth, scene.rho, self.lam, copies, self.eps, self.nu)
        check_memory(estimate_memory(self.samples, self.lifted.samples, copies), limit, "triangulation")
        self.timings["sampling"] = time.perf_counter() - t0
        say("sampling", self.timings["sampling"])

        t1 = time.perf_counter()
        self.complex: WeightedComplex = build_complex(self.lifted, self.threads)
        self.timings["triangulation"] = self.complex.seconds_triangulation
        self.timings["alpha"] = time.perf_counter() - t1 - self.complex.seconds_triangulation
        say("triangulation", self.timings["triangulation"])
        say("alpha", self.timings["alpha"])

        t1 = time.perf_counter()
        self.graph: DualGraph = dual_graph(self.complex, self.lifted, self.periodic)
        self.timings["dual_graph"] = time.perf_counter() - t1

        # node centroids and their collision status do not depend on the potential
        t2 = time.perf_counter()
        node_tets = self.complex.tets[self.graph.node_tet]
        # candidate poses: every node of the quotient; in the plain stack only the middle copy's
        # (the others repeat them)
        if self.periodic:
            pick = np.arange(len(node_tets))
        else:
            z = self.lifted.points[node_tets, 2].mean(axis=1)
            pick = np.flatnonzero((z >= 0) & (z < self.lifted.height))
        self.centroids = np.zeros((len(node_tets), 3))
        self.centroids[pick] = self.lifted.points[node_tets[pick]].mean(axis=1)
        self.node_poses = lifted_to_pose(self.centroids, self.lam, scene.rho)
        self.node_free = np.zeros(len(node_tets), dtype=bool)
        self.node_free[pick] = scene.collision_free(self.node_poses[pick], self.threads)
        self.timings["centroids"] = time.perf_counter() - t2
        self._node_keys: Optional[Dict[tuple, int]] = None
        self.timings["build"] = time.perf_counter() - t0

    @property
    def stats(self) -> Dict[str, Any]:
        return {"colliding": self.colliding, "lifted_points": int(len(self.lifted.points)),
                "hidden_points": self.complex.hidden_points,
                "tetrahedra": int(len(self.complex.tets)), "nodes": int(len(self.graph.node_tet)),
                "edges": int(len(self.graph.edge_node)),
                "missing_translates": self.graph.missing_translates,
                "uncertified": self.graph.uncertified}

    def persistence(self, gradient: Tuple[float, float], rule: str = "sharp") -> Tuple[Filtration, VoidPairs, Dict[str, float]]:
        """Filtration values and H2 pairs for the potential a x + b y."""
        if rule not in RULES:
            raise ParameterError(f"filtration must be one of {', '.join(RULES)}, got {rule!r}")
        t0 = time.perf_counter()
        filt = filtration_values(self.graph, self.complex, self.lifted, gradient, rule, self.threads)
        t1 = time.perf_counter()
        a, b = gradient
        # a centroid is a candidate only in a tetrahedron certified to belong to the periodic
        # triangulation: elsewhere its node need not be the pose's true cell
        ok = self.node_free & self.graph.node_certified
        cand = np.where(ok, a * self.centroids[:, 0] + b * self.centroids[:, 1], np.inf)
        pairs = void_pairs(self.graph, filt, cand)
        t2 = time.perf_counter()
        return filt, pairs, {"filtration": t1 - t0, "persistence": t2 - t1}

    def node_at(self, pose) -> Tuple[int, bool]:
        """Dual-graph node whose tetrahedron contains the lifted ``pose``, and whether that
        tetrahedron is certified to belong to the triangulation of the infinite periodic stack.

        Returns (-1, False) when the pose lies outside every node tetrahedron.
        """
        x, y, th = (float(v) for v in pose)
        z = self.lam * self.scene.rho * float(np.mod(th, 2.0 * np.pi))
        cell = self.complex.core.locate(x, y, z)
        if cell < 0:
            return -1, False
        if not self.periodic:
            hit = np.flatnonzero(self.graph.node_tet == cell)
            return (int(hit[0]), True) if len(hit) else (-1, False)
        keys = self._class_keys(self.complex.tets[[cell]])[0]
        if self._node_keys is None:
            self._node_keys = {k: i for i, k in enumerate(map(tuple, self._class_keys(
                self.complex.tets[self.graph.node_tet]).tolist()))}
        node = self._node_keys.get(tuple(keys.tolist()), -1)
        return node, bool(node >= 0 and self.graph.node_certified[node])

    def _class_keys(self, tets: np.ndarray) -> np.ndarray:
        """Translation-class keys of tetrahedra: sorted (sample, copy - anchor copy) codes,
        the same canonical key as the core's periodic dual graph."""
        k, R = self.lifted.samples, self.copies
        sample, copy = tets % k, tets // k - R
        # anchor: the copy of the vertex with the smallest (sample, copy)
        lexi = sample.astype(np.int64) * (2 * R + 1) + (copy + R)
        anchor = copy[np.arange(len(tets)), np.argmin(lexi, axis=1)]
        key = sample.astype(np.int64) * (4 * R + 3) + (copy - anchor[:, None] + 2 * R + 1)
        return np.sort(key, axis=1)

    def escape_lower_bound(self, pose, scene: Optional[Scene] = None, rule: str = "sharp") -> float:
        """Certified lower bound on the minimum escape energy of a collision-free ``pose``:
        the level at which its tetrahedron first joins the outside, minus P(pose) (notes
        section 4); ``inf`` for a complete cage, 0 when nothing can be certified."""
        scene = self.scene if scene is None else scene
        if not scene.collision_free(np.array([pose], float))[0]:
            raise ParameterError(f"pose {list(map(float, pose))} is in collision")
        node, certified = self.node_at(pose)
        if node < 0 or not certified:
            return 0.0
        gradient = scene.gradient()
        _, pairs, _ = self.persistence(gradient, rule)
        level = float(pairs.escape_level[node])
        p0 = float(scene.potential_at(np.array(pose, float)))
        return max(0.0, level - p0)

    def cages(self, scene: Optional[Scene] = None, threshold: float = 0.0, rule: str = "sharp",
              top: Optional[int] = None) -> Result:
        """Energy-bounded cages for ``scene``'s potential (default: the built scene's)."""
        scene = self.scene if scene is None else scene
        if not (isinstance(threshold, (int, float)) and math.isfinite(threshold) and threshold >= 0):
            raise ParameterError(f"threshold must be a non-negative number, got {threshold!r}")
        if top is not None and (not isinstance(top, (int, np.integer)) or top < 1):
            raise ParameterError(f"top must be a positive integer, got {top!r}")
        gradient = scene.gradient()
        filt, pairs, times = self.persistence(gradient, rule)
        t0 = time.perf_counter()
        idx, energy = extract(pairs, self.centroids, gradient, threshold)
        cages = [Cage(pose=self.node_poses[pairs.best[i]], energy=float(energy[k]),
                      birth=float(pairs.birth[i]), death=float(pairs.death[i]), node=int(pairs.best[i]))
                 for k, i in enumerate(idx)]
        if top is not None:
            cages, idx = cages[:top], idx[:top]
        extraction = time.perf_counter() - t0
        timings = {"sampling": self.timings["sampling"], "triangulation": self.timings["triangulation"],
                   "alpha": self.timings["alpha"], "filtration": times["filtration"],
                   "persistence": self.timings["dual_graph"] + times["persistence"],
                   "extraction": self.timings["centroids"] + extraction}
        timings["total"] = self.timings["build"] + times["filtration"] + times["persistence"] + extraction
        stats = dict(self.stats, voids=int(np.count_nonzero(pairs.persistence > 0)),
                     complete_voids=int(np.count_nonzero(pairs.complete)))
        params = {"samples": self.samples, "seed": self.seed, "copies": self.copies, "lam": self.lam,
                  "eps": self.eps, "nu": self.nu, "filtration": rule, "periodic": self.periodic,
                  "threshold": float(threshold)}
        return Result(scene=scene, cages=cages, parameters=params, stats=stats, timings=timings,
                      pairs=pairs, reported_pairs=np.asarray(idx, dtype=int))


# Measured on the cup (2026-12): about 1.5 kB per lifted point for the triangulation, its
# export and the dual graph, plus the drawn samples and the interpreter.
_BYTES_PER_LIFTED = 1600
_BYTES_PER_SAMPLE = 80
_BASE_BYTES = 150e6


def estimate_memory(samples: int, colliding: int, copies: int) -> float:
    """Estimated peak memory in bytes of a run (``colliding`` may be 0 before sampling)."""
    return _BASE_BYTES + _BYTES_PER_SAMPLE * samples + _BYTES_PER_LIFTED * colliding * (2 * copies + 1)


def default_memory_limit() -> float:
    """75 % of the machine's memory (bytes)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemTotal:"):
                    return 0.75 * float(line.split()[1]) * 1024
    except OSError:
        pass
    import os
    try:
        return 0.75 * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return float("inf")


def check_memory(estimate: float, limit: float, stage: str) -> None:
    if estimate > limit:
        raise ParameterError(
            f"estimated memory {estimate / 1e9:.1f} GB for the {stage} exceeds the limit "
            f"{limit / 1e9:.1f} GB; take fewer samples or raise --max-memory (GB)")


def extract(pairs: VoidPairs, centroids: np.ndarray, gradient: Tuple[float, float],
            threshold: float) -> Tuple[np.ndarray, np.ndarray]:
    """Pairs to report and their energies, highest first, one per cage pose.

    Every void is examined: the core already found, for each, the lowest-potential
    collision-free tetrahedron centroid among its members; u = birth - P(centroid).
    """
    a, b = gradient
    has = pairs.best >= 0
    p_best = np.where(has, a * centroids[np.maximum(pairs.best, 0), 0] + b * centroids[np.maximum(pairs.best, 0), 1], 0.0)
    with np.errstate(invalid="ignore"):
        energy = np.where(pairs.complete, np.inf, pairs.birth - p_best)
    ok = has & (pairs.persistence > 0) & (energy > threshold)
    idx = np.flatnonzero(ok)
    # highest energy first; ties broken by node for determinism
    order = np.lexsort((pairs.best[idx], -energy[idx]))
    idx = idx[order]
    # one report per pose: a nested void reaches the same best node as its host
    _, first = np.unique(pairs.best[idx], return_index=True)
    idx = idx[np.sort(first)]
    return idx, energy[idx]


def synthesize(scene: Scene, samples: int = 200_000, seed: int = 0, copies: int = 2, lam: float = 1.0,
               eps: Optional[float] = None, nu: float = 0.99, threshold: float = 0.0,
               filtration: str = "sharp", periodic: bool = True, top: Optional[int] = None,
               threads: int = 0, progress: Optional[Progress] = None,
               max_memory: Optional[float] = None) -> Result:
    """Synthesise energy-bounded cages of ``scene`` with EBCS-2D.

    Every reported ``energy`` is a certified lower bound on the minimum escape energy of
    its pose (``inf`` for a complete cage), in the scene's units (m g y for gravity, F x
    distance for pushing).

    Parameters
    ----------
    scene : Scene
    samples : int
        Poses drawn in the workspace; more samples give tighter bounds.
    seed : int
        Random seed; results are reproducible for a seed whatever the thread count.
    copies, lam, eps, nu, periodic, threads
        See :class:`CageComplex`.
    threshold : float
        Report only cages with energy above this value (u_t).
    filtration : {"cone", "sharp", "vertex"}
        Triangle values.  ``"sharp"`` (default): the minimum of P over the triangle minus
        its vertex balls (notes 5b); ``"cone"``: that value raised by the larger, still
        certified double-cone collision regions of the tetrahedron's vertices (a little
        tighter, about 3x the filtration time); ``"vertex"``: the papers' vertex minimum.
        All are sound.
    top : int, optional
        Keep only the best ``top`` cages.
    progress : callable, optional
        Called as ``progress(stage, seconds)`` after each stage.
    max_memory : float, optional
        Refuse (``ParameterError``) a run whose estimated memory exceeds this many bytes;
        default 75 % of the machine's memory.

    Returns
    -------
    Result

    Examples
    --------
    >>> from ebcage import scenes, synthesize
    >>> res = synthesize(scenes.load("cup"), samples=20_000, seed=1)
    >>> res.best.energy <= 9.81 * 0.06  # the cup's walls are 6 cm high
    True
    """
    cc = CageComplex(scene, samples=samples, seed=seed, copies=copies, lam=lam, eps=eps, nu=nu,
                     periodic=periodic, threads=threads, progress=progress, max_memory=max_memory)
    res = cc.cages(threshold=threshold, rule=filtration, top=top)
    if progress:
        for k in ("filtration", "persistence", "extraction"):
            progress(k, res.timings[k])
    return res
