"""Grasp success under pose uncertainty, from one complex.

The part's initial pose relative to the gripper is uncertain: a nominal pose plus Gaussian
noise in x, y and theta (or poses the user supplies).  A noisy initial pose q counts as a
*success* when

1. q is collision-free,
2. q lies in a dual-graph node whose tetrahedron is certified to belong to the periodic
   triangulation (:meth:`~ebcage.synthesis.CageComplex.nodes_at`), or the exact slices
   (:mod:`ebcage.slices`) certify a positive bound there,
3. the certified escape-energy lower bound at q, the higher of ``escape_level[node] - P(q)``
   and the slices' bound (their first pass, for all poses at once), is at least the threshold
   u_t and positive (a pose that is not caged at all has bound 0), and
4. with a push potential, the part can arrive at q from far along the push direction
   (the straight approach of :func:`ebcage.pushing.approach_is_free`, here tested for all
   poses at once).

Every step is vectorised over the poses: one collision query, one point location, one
filtration and union-find, and one swept-region test.  Since each bound is certified, the
estimated probability is that of a *certified* success; the true success rate can only be
higher.  The 95 % interval is Wilson's.

Example (a complete cage: every pose near the centre of the closed ring succeeds)::

    from ebcage.library import scenes
    g = success_probability(scenes.load("ring-spin"), (0.0, 0.0, 0.0), sigma=(0.002, 0.002, 0.5),
                            count=10_000, samples=8_000, seed=1)
    g.probability, g.interval    # 1.0, (0.99962, 1.0)
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Dict, Optional, Sequence, Tuple

import numpy as np
from numpy.typing import ArrayLike

from .._checks import check_int, check_number, check_pose, check_vector
from .._files import json_text
from ..errors import ParameterError
from ..options import ComplexOptions
from ..scene import Scene
from ..synthesis.pipeline import CageComplex

__all__ = ["GraspSuccess", "success_probability", "sample_poses", "lower_bounds", "approach_free_many",
           "back_off", "region_grid", "simulate_pushes", "wilson_interval"]

#: Default pose noise: the original paper's robot test (5 mm, 0.04 rad).
DEFAULT_SIGMA = (0.005, 0.005, 0.04)
_CHUNK = 2048   # poses per block of the swept-region test (bounds its memory)


def wilson_interval(successes: int, trials: int) -> Tuple[float, float]:
    """95 % Wilson score interval (the physics package's, so both report the same kind)."""
    from ..sim import wilson_interval as wilson
    return wilson(int(successes), int(trials))


def sample_poses(nominal: ArrayLike, sigma: ArrayLike, count: int, seed: int = 0) -> np.ndarray:
    """``count`` poses nominal + N(0, diag(sigma)^2), reproducible per ``seed``.

    Examples
    --------
    >>> q = sample_poses((0.0, 0.0, 0.0), (0.01, 0.01, 0.1), 4, seed=3)
    >>> q.shape, bool(np.array_equal(q, sample_poses((0, 0, 0), (0.01, 0.01, 0.1), 4, seed=3)))
    ((4, 3), True)
    """
    q0 = check_pose(nominal, "nominal pose")
    s = check_vector(sigma, "sigma", 3)
    if np.any(s < 0):
        raise ParameterError(f"sigma must be non-negative (x, y, theta), got {s.tolist()}")
    count = check_int(count, "count", 1, 10_000_000)
    seed = check_int(seed, "seed", 0)
    # a stream of its own: the complex's sampler uses the plain seed
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x5EC]))
    return q0 + rng.standard_normal((count, 3)) * s


def lower_bounds(cc: CageComplex, poses: np.ndarray, scene: Optional[Scene] = None,
                 rule: Optional[str] = None) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Certified escape-energy lower bounds of many poses from one complex.

    Returns ``(lower, free, certified)``: ``lower`` is NaN where the pose is in collision, 0
    where it is free and certified by neither the complex nor the slices, else the higher of
    ``max(0, escape_level - P(q))`` and the slices' bound from their first pass (``inf`` in a
    complete cage); :meth:`CageComplex.escape_lower_bound` also splits the slabs for its one
    pose, so it may be higher.
    ``scene`` gives the potential (default the complex's).
    """
    scene = cc.scene if scene is None else scene
    q = np.ascontiguousarray(np.asarray(poses, float).reshape(-1, 3))
    free = np.asarray(scene.collision_free(q, cc.threads), dtype=bool)
    nodes, cert = cc.nodes_at(q)
    cert = cert & (nodes >= 0)
    _, pairs, _ = cc.persistence(scene.gradient(), rule)
    level = pairs.escape_level[np.maximum(nodes, 0)]
    with np.errstate(invalid="ignore"):
        lower = np.where(cert, np.maximum(0.0, level - scene.potential_at(q)), 0.0)
    sliced = cc.slice_graph(scene)
    if sliced is not None and np.any(free):
        # the exact slices certify poses the samples did not (see ebcage.slices)
        own = sliced.lower_bound(q[free])
        lower[free] = np.maximum(lower[free], own)
        cert[free] |= own > 0
    lower[~free] = np.nan
    return lower, free, cert


def _normals(poly: np.ndarray) -> np.ndarray:
    """Unit outward normals of a counter-clockwise convex polygon's edges."""
    e = np.roll(poly, -1, axis=0) - poly
    n = np.column_stack([e[:, 1], -e[:, 0]])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def _ccw(poly: np.ndarray) -> np.ndarray:
    p = np.asarray(poly, float)
    area2 = np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
    return p if area2 > 0 else p[::-1]


def approach_free_many(scene: Scene, poses: np.ndarray, direction: Sequence[float]) -> np.ndarray:
    """For every pose, whether the part can arrive there from far along ``+direction``.

    The same question as :func:`ebcage.pushing.approach_is_free` (the ray from the pose
    along the unit direction, theta fixed, until the part's bounding circle is past every
    gripper vertex), answered for all poses at once: each convex piece A of the part sweeps
    the Minkowski sum of A with the segment [0, D], and that convex set meets a convex
    gripper piece G in its interior iff no axis among the normals of A, of G and of D
    separates them (separating-axis theorem; touching is free).

    Examples
    --------
    >>> from ebcage.library import scenes
    >>> s = scenes.load("v-push")
    >>> approach_free_many(s, np.array([[0.0, 0.2, 0.0], [0.0, -0.2, 0.0]]), (0.0, 1.0)).tolist()
    [True, False]
    """
    q = np.asarray(poses, float).reshape(-1, 3)
    v = check_vector(direction, "direction", 2)
    if not np.linalg.norm(v) > 0:
        raise ParameterError("direction must be non-zero")
    v = v / np.linalg.norm(v)
    pts = np.concatenate(scene.gripper)
    out = np.ones(len(q), dtype=bool)
    obj = [_ccw(p) for p in scene.object_pieces]
    grip = [_ccw(p) for p in scene.gripper_pieces]
    vperp = np.array([[-v[1], v[0]]])
    for lo in range(0, len(q), _CHUNK):
        blk = q[lo:lo + _CHUNK]
        reach = np.max((pts[None, :, :] - blk[:, None, :2]) @ v, axis=1) + 2.0 * scene.rho
        D = np.maximum(reach, scene.rho)[:, None] * v[None, :]              # (m, 2)
        c, s = np.cos(blk[:, 2]), np.sin(blk[:, 2])
        R = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], 1)   # (m, 2, 2)
        hit = np.zeros(len(blk), dtype=bool)
        for a in obj:
            wa = np.einsum("mij,kj->mki", R, a) + blk[:, None, :2]           # (m, ka, 2) placed piece
            na = np.einsum("mij,kj->mki", R, _normals(a))                   # (m, ea, 2) its normals
            for g in grip:
                # axes fixed for all poses: G's normals and the normal of the sweep
                fixed = np.vstack([_normals(g), vperp])                      # (f, 2)
                pa = wa @ fixed.T                                            # (m, ka, f)
                dn = D @ fixed.T                                             # (m, f)
                smin = pa.min(1) + np.minimum(dn, 0.0)
                smax = pa.max(1) + np.maximum(dn, 0.0)
                pg = g @ fixed.T                                             # (kg, f)
                gap = np.minimum(smax - pg.min(0), pg.max(0) - smin)         # overlap per axis
                depth = gap.min(1)
                # axes that turn with the pose: A's normals
                pa2 = np.einsum("mki,mei->mke", wa, na)                      # (m, ka, ea)
                dn2 = np.einsum("mi,mei->me", D, na)
                smin2 = pa2.min(1) + np.minimum(dn2, 0.0)
                smax2 = pa2.max(1) + np.maximum(dn2, 0.0)
                pg2 = np.einsum("ki,mei->mke", g, na)
                gap2 = np.minimum(smax2 - pg2.min(1), pg2.max(1) - smin2)
                depth = np.minimum(depth, gap2.min(1))
                hit |= depth > 0.0
        out[lo:lo + _CHUNK] = ~hit
    return out


@dataclass
class GraspSuccess:
    """Outcome of :func:`success_probability`: per-pose verdicts and their rate.

    ``lower`` holds the certified bound of each pose (NaN in collision), ``reachable`` the
    approach test (all True without a push potential) and ``success`` the verdict.  The
    figure is :func:`ebcage.plotting.robustness.plot_success`.
    """

    scene: Scene
    nominal: np.ndarray
    sigma: Optional[np.ndarray]
    threshold: float
    seed: int
    poses: np.ndarray = field(repr=False)
    lower: np.ndarray = field(repr=False)
    free: np.ndarray = field(repr=False)
    certified: np.ndarray = field(repr=False)
    reachable: np.ndarray = field(repr=False)
    success: np.ndarray = field(repr=False)
    timings: Dict[str, float] = field(default_factory=dict)
    complex_parameters: Dict[str, Any] = field(default_factory=dict)
    cage_complex: Optional[CageComplex] = field(default=None, repr=False, compare=False)

    @property
    def trials(self) -> int:
        """Poses drawn."""
        return int(len(self.success))

    @property
    def successes(self) -> int:
        """Poses certified to succeed."""
        return int(np.count_nonzero(self.success))

    @property
    def probability(self) -> float:
        """The share of certified successes (0 without trials)."""
        return self.successes / self.trials if self.trials else 0.0

    @property
    def interval(self) -> Tuple[float, float]:
        """The 95 % Wilson interval of the probability."""
        return wilson_interval(self.successes, self.trials)

    @property
    def counts(self) -> Dict[str, int]:
        """Why poses failed, first reason only: collision, uncertified, below threshold, unreachable."""
        free, cert = self.free, self.free & self.certified
        with np.errstate(invalid="ignore"):
            above = cert & (self.lower >= self.threshold) & (self.lower > 0)
        return {"poses": self.trials, "in_collision": int(np.count_nonzero(~free)),
                "uncertified": int(np.count_nonzero(free & ~self.certified)),
                "below_threshold": int(np.count_nonzero(cert & ~above)),
                "unreachable": int(np.count_nonzero(above & ~self.reachable)),
                "success": self.successes}

    def to_dict(self) -> Dict[str, Any]:
        """The estimate as plain JSON types (what ``ebcage robustness --out`` writes)."""
        lo, hi = self.interval
        return {"scene": self.scene.to_dict(), "nominal": [float(v) for v in self.nominal],
                "sigma": None if self.sigma is None else [float(v) for v in self.sigma],
                "threshold": float(self.threshold), "seed": self.seed,
                "probability": self.probability, "ci_low": lo, "ci_high": hi, "counts": self.counts,
                "push": self.scene.potential.kind == "push", "complex": self.complex_parameters,
                "timings": {k: round(v, 6) for k, v in self.timings.items()}}

    def to_json(self, path=None) -> str:
        """The estimate as JSON text, also written to ``path`` (atomically) when one is given."""
        return json_text(self.to_dict(), path)

    def summary(self) -> str:
        """A few lines: the success probability with its 95 % interval and the failures by reason."""
        lo, hi = self.interval
        c = self.counts
        x, y, th = self.nominal
        sig = "user poses" if self.sigma is None else \
            "sigma (" + ", ".join(f"{v:g}" for v in self.sigma) + ")"
        return (f"{self.scene.name}: P(success) = {self.probability:.4f}  [95 % CI {lo:.4f}, {hi:.4f}]  "
                f"from {c['poses']} poses about ({x:.4g}, {y:.4g}, {th:.4f} rad), {sig}, u_t = {self.threshold:g}\n"
                f"  failures: {c['in_collision']} in collision, {c['uncertified']} uncertified, "
                f"{c['below_threshold']} below the threshold, {c['unreachable']} not push-reachable "
                f"({self.timings.get('total', 0.0):.2f} s)")


def success_probability(scene: Scene, nominal: Optional[ArrayLike] = None,
                        sigma: ArrayLike = DEFAULT_SIGMA, threshold: float = 0.0, count: int = 10_000,
                        seed: int = 0, *, initial_poses: Optional[np.ndarray] = None,
                        options: Optional[ComplexOptions] = None, cage_complex: Optional[CageComplex] = None,
                        reach: bool = True, backoff: bool = False, rule: Optional[str] = None,
                        **overrides: Any) -> GraspSuccess:
    """Probability that a noisy initial pose lies in a cage of certified energy >= ``threshold``.

    Parameters
    ----------
    scene : Scene
    nominal : (x, y, theta), optional
        Nominal part pose in the gripper frame; default the scene's own placement
        (centroid, theta 0).
    sigma : (sx, sy, stheta)
        Standard deviations of the Gaussian pose noise (m, m, rad).
    threshold : float
        u_t, in the scene's energy units.
    count : int
        Number of noisy poses drawn (ignored with ``initial_poses``).
    seed : int
        Seed of both the complex (unless ``cage_complex`` or ``options`` say otherwise) and
        the pose draw.
    initial_poses : array (n, 3), optional
        Use these poses instead of drawing them.
    options, **overrides
        Options of the complex, as for :func:`ebcage.synthesize` (e.g. ``samples=20_000``).
    cage_complex : CageComplex, optional
        Reuse a complex of the same scene.
    reach : bool
        With a push potential, also require the straight approach along the push direction
        to be free (default).
    backoff : bool
        With a push potential, a pose in collision is first moved forward along the push
        direction (the gripper starts further back, as in the pymunk pushing trials) in steps
        of 5 % of the part's diameter until it is free; ``poses`` then holds the moved poses.
    rule : str, optional
        Filtration rule (default the complex's).

    Returns
    -------
    GraspSuccess
    """
    t0 = time.perf_counter()
    threshold = check_number(threshold, "threshold", nonnegative=True)
    seed = check_int(seed, "seed", 0)
    q0 = np.array([*scene.centroid, 0.0]) if nominal is None else check_pose(nominal, "nominal pose")
    if initial_poses is None:
        poses = sample_poses(q0, sigma, count, seed)
        sig: Optional[np.ndarray] = check_vector(sigma, "sigma", 3)
    else:
        poses = np.asarray(initial_poses, float)
        if poses.ndim != 2 or poses.shape[1] != 3 or len(poses) == 0 or not np.all(np.isfinite(poses)):
            raise ParameterError("initial_poses must be a non-empty (n, 3) array of finite x, y, theta")
        sig = None
    if backoff and scene.potential.kind == "push":
        poses = back_off(scene, poses, scene.potential.direction)
    timings: Dict[str, float] = {}
    if cage_complex is None:
        if options is None:
            overrides.setdefault("seed", seed)
        cage_complex = CageComplex(scene, options, **overrides)
        timings["complex"] = time.perf_counter() - t0
    cc = cage_complex
    t1 = time.perf_counter()
    lower, free, cert = lower_bounds(cc, poses, scene, rule)
    with np.errstate(invalid="ignore"):
        ok = free & cert & (lower >= threshold) & (lower > 0)
    timings["locate"] = time.perf_counter() - t1
    reachable = np.ones(len(poses), dtype=bool)
    if reach and scene.potential.kind == "push" and np.any(ok):
        t2 = time.perf_counter()
        reachable[ok] = approach_free_many(scene, poses[ok], scene.potential.direction)
        timings["reach"] = time.perf_counter() - t2
    timings["total"] = time.perf_counter() - t0
    params = {"samples": cc.samples, "seed": cc.seed, "copies": cc.copies, "filtration": rule or cc.options.filtration}
    return GraspSuccess(scene=scene, nominal=q0, sigma=sig, threshold=threshold, seed=seed, poses=poses,
                        lower=lower, free=free, certified=cert, reachable=reachable, success=ok & reachable,
                        timings=timings, complex_parameters=params, cage_complex=cc)


def back_off(scene: Scene, poses: np.ndarray, direction: Sequence[float], step: Optional[float] = None,
             limit: int = 2000) -> np.ndarray:
    """Poses in collision moved along ``+direction`` in steps (default 5 % of the part's diameter)
    until free; the loop runs over steps, each a vectorised collision query of the poses left.
    """
    q = np.array(poses, float).reshape(-1, 3)
    v = check_vector(direction, "direction", 2)
    v = v / np.linalg.norm(v)
    step = 0.05 * scene.object_diameter if step is None else check_number(step, "step", positive=True)
    left = np.flatnonzero(~scene.collision_free(q))
    for _ in range(limit):
        if not len(left):
            break
        q[left, :2] += step * v
        left = left[~scene.collision_free(q[left])]
    return q


def region_grid(cc: CageComplex, theta: float, extent: Tuple[float, float, float, float], resolution: int = 120,
                scene: Optional[Scene] = None) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Certified lower bounds on a ``resolution`` x ``resolution`` grid of (x, y) at ``theta``.

    Returns ``(xs, ys, lower)`` with ``lower[j, i]`` the bound at ``(xs[i], ys[j])`` (NaN in
    collision), for the figure of the caged region.
    """
    resolution = check_int(resolution, "resolution", 4, 2000)
    x0, x1, y0, y1 = (float(v) for v in extent)
    xs, ys = np.linspace(x0, x1, resolution), np.linspace(y0, y1, resolution)
    X, Y = np.meshgrid(xs, ys)
    q = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, float(theta))])
    lower, _, _ = lower_bounds(cc, q, scene)
    return xs, ys, lower.reshape(X.shape)


def _push_one_pose(args: Tuple[Dict[str, Any], Tuple[float, ...], Tuple[float, ...], float, int]) -> bool:
    """One pymunk push from exactly this pose (no extra noise): kept by the gripper?"""
    scene_dict, pose, direction, distance, seed = args
    from ..sim import push_trials
    row = push_trials(Scene.from_dict(scene_dict), pose, direction, trials=1, distance=distance,
                      noise_xy=0.0, noise_theta=0.0, seed=seed)
    return bool(row["successes"] == 1)


def simulate_pushes(grasp: GraspSuccess, trials: int = 200, distance: float = 0.15, jobs: int = 1,
                    seed: int = 0) -> Dict[str, Any]:
    """Compare the prediction with pymunk pushing trials from the same noisy poses.

    The first ``trials`` collision-free poses of ``grasp`` are each pushed once (the
    simulation's own pose noise off: the noise is the pose itself) along the scene's push
    direction for ``distance``.  A pose in collision cannot start a push and counts as a
    failure on both sides.  Returns the predicted and simulated rates over the same poses,
    with Wilson intervals, and the 2 x 2 agreement table.
    """
    if grasp.scene.potential.kind != "push":
        raise ParameterError("the push-trial comparison needs a scene with a push potential")
    trials = check_int(trials, "trials", 1)
    jobs = check_int(jobs, "jobs", 1)
    distance = check_number(distance, "distance", positive=True)
    n = min(trials, grasp.trials)
    idx = np.arange(n)
    free_idx = idx[grasp.free[:n]]
    direction = tuple(float(v) for v in grasp.scene.potential.direction)
    d = grasp.scene.to_dict()
    tasks = [(d, tuple(float(v) for v in grasp.poses[i]), direction, distance, seed * 1_000_003 + int(i))
             for i in free_idx]
    t0 = time.perf_counter()
    if jobs == 1:
        kept = [_push_one_pose(t) for t in tasks]
    else:
        from .._workers import process_pool
        with process_pool(jobs) as ex:
            kept = list(ex.map(_push_one_pose, tasks, chunksize=max(1, len(tasks) // (4 * jobs))))
    sim = np.zeros(n, dtype=bool)
    sim[free_idx] = kept
    pred = grasp.success[:n]
    p_lo, p_hi = wilson_interval(int(pred.sum()), n)
    s_lo, s_hi = wilson_interval(int(sim.sum()), n)
    return {"poses": int(n), "in_collision": int(n - len(free_idx)), "distance": distance,
            "predicted": float(pred.mean()), "predicted_ci": [p_lo, p_hi],
            "simulated": float(sim.mean()), "simulated_ci": [s_lo, s_hi],
            "both": int(np.count_nonzero(pred & sim)), "predicted_only": int(np.count_nonzero(pred & ~sim)),
            "simulated_only": int(np.count_nonzero(~pred & sim)), "neither": int(np.count_nonzero(~pred & ~sim)),
            "seconds": time.perf_counter() - t0}
