"""Stage 1: pose samples where collisions are possible, and their penetration depth.

Only colliding samples contribute balls to the complex, so poses are drawn uniformly in
the *reach region*: the (x, y) within the part's reach rho of the gripper (its polygons
grown by rho, clipped to the workspace W = [-l, l]^2), times [0, 2 pi).  A part whose
centroid lies farther than rho from every gripper polygon cannot touch it at any angle,
so nothing is lost there; any set of colliding samples is sound.  ``region="workspace"``
draws in the whole of W (the papers).  Refinement draws (:func:`sample_near`) add poses
around given lifted points.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Optional, Tuple

import numpy as np

from .._checks import check_choice, check_int
from ..options import MAX_SAMPLES, REGIONS
from ..scene import Scene
from ..tolerances import TINY_POSITIVE

__all__ = ["CollisionSamples", "REGIONS", "sample_poses", "sample_collisions", "reach_region", "region_draws",
           "sample_near"]



@dataclass
class CollisionSamples:
    """Sampled poses in collision and their penetration-depth lower bounds."""

    poses: np.ndarray   # (k, 3) x, y, theta in [0, 2 pi)
    depth: np.ndarray   # (k,) > 0
    drawn: int          # number of poses drawn
    region_fraction: float = 1.0   # area of the drawing region over the workspace's

    @property
    def draws_saved(self) -> int:
        """Extra draws that uniform sampling of the whole workspace would need for the same
        density of poses in the region.
        """
        return int(round(self.drawn / self.region_fraction - self.drawn)) if self.region_fraction > 0 else 0


def _workspace(scene: Scene) -> Tuple[float, float, float, float]:
    l = scene.half_width
    cx, cy = scene.gripper_center
    return cx - l, cy - l, cx + l, cy + l


# Above this many vertices a gripper polygon is simplified before it is grown (see _grown).
_SIMPLIFY_ABOVE = 500


def _grown(polygon: np.ndarray, rho: float):
    """The polygon grown by rho (shapely, 32 segments a quarter circle).

    GEOS nodes every pair of offset arcs that overlap, which for a long wiggly outline is
    quadratic (a 2,000-tooth comb took 1.4 GB): a larger polygon is first simplified within
    tol = rho / 4 (every point of it then lies within tol of the simplified one, Douglas-Peucker
    keeping each dropped chain within tol of its segment) and grown by rho + 2 tol, which holds
    its whole reach (the chords lose far less than tol).  A larger drawing region costs draws,
    never soundness.
    """
    import shapely
    shape = shapely.Polygon(polygon)
    if len(polygon) <= _SIMPLIFY_ABOVE:
        return shape.buffer(rho, quad_segs=32)
    tol = 0.25 * rho
    return shape.simplify(tol, preserve_topology=True).buffer(rho + 2 * tol, quad_segs=32)


@lru_cache(maxsize=8)  # scenes hash by identity
def _reach(scene: Scene):
    import shapely
    box = shapely.box(*_workspace(scene))
    # buffer vertices lie on the offset arcs, so the polygon lies inside the true region:
    # it can only lose grazing poses, never add any
    grown = shapely.union_all([_grown(p, scene.rho) for p in scene.gripper])
    region = grown.intersection(box)
    shapely.prepare(region)
    return region, float(region.area / box.area), region.bounds


def reach_region(scene: Scene) -> Tuple[object, float]:
    """The shapely region where the part's centroid can be when it touches the gripper,
    and its area over the workspace's.

    Examples
    --------
    >>> from ebcage.library import scenes
    >>> region, fraction = reach_region(scenes.load("cup"))
    >>> 0.0 < fraction < 1.0
    True
    """
    region, fraction, _ = _reach(scene)
    return region, fraction


def region_draws(scene: Scene, samples: int, region: str = "reach") -> int:
    """How many poses to draw in ``region`` for a run of ``samples``: ``samples`` counts draws
    over the whole workspace, and the reach region gets the same density (so the run keeps the
    colliding samples of a workspace draw, with fewer draws).
    """
    n = check_int(samples, "samples", 1, MAX_SAMPLES)
    if check_choice(region, "region", REGIONS) == "workspace":
        return n
    return max(1, int(round(n * reach_region(scene)[1])))


def sample_poses(scene: Scene, samples: int, seed: int = 0, region: str = "reach") -> np.ndarray:
    """``samples`` uniform poses in the drawing region times [0, 2 pi).

    ``region="workspace"``: W = [-l, l]^2 centred on the gripper, ``l = diam(G) + diam(O)``;
    ``"reach"`` (default): the part of W within rho of the gripper, by rejection from its
    bounding box in a few vectorised batches.  Deterministic for a seed, whatever the thread
    count.

    Examples
    --------
    >>> from ebcage.library import scenes
    >>> sample_poses(scenes.load("cup"), 4, seed=1).shape
    (4, 3)
    """
    return _draw(scene, samples, seed, region)[0]


def _draw(scene: Scene, samples: int, seed: int, region: str) -> Tuple[np.ndarray, float]:
    """Poses and the drawing region's area over the workspace's."""
    n = check_int(samples, "samples", 1, MAX_SAMPLES)
    region = check_choice(region, "region", REGIONS)
    rng = np.random.default_rng(seed)
    if region == "workspace":
        box, shape, rate, fraction = _workspace(scene), None, 1.0, 1.0
    else:
        shape, fraction, box = _reach(scene)
        x0, y0, x1, y1 = _workspace(scene)
        rate = fraction * (x1 - x0) * (y1 - y0) / max((box[2] - box[0]) * (box[3] - box[1]), TINY_POSITIVE)
    out, have = [], 0
    while have < n:
        m = int(np.ceil((n - have) / max(rate, 1e-3) * 1.05)) + 64
        q = rng.random((m, 3))
        q[:, 0] = box[0] + (box[2] - box[0]) * q[:, 0]
        q[:, 1] = box[1] + (box[3] - box[1]) * q[:, 1]
        q[:, 2] *= 2.0 * np.pi
        if shape is not None:
            import shapely
            q = q[shapely.intersects_xy(shape, q[:, 0], q[:, 1])]
        out.append(q[: n - have])
        have += len(out[-1])
    return (np.concatenate(out) if len(out) > 1 else out[0]), fraction


def sample_collisions(scene: Scene, samples: int, seed: int = 0, threads: int = 0,
                      region: str = "reach") -> CollisionSamples:
    """Draw poses and keep those in collision with their penetration depth."""
    q, fraction = _draw(scene, samples, seed, region)
    depth = scene.penetration_depth(q, threads)
    hit = depth > 0
    return CollisionSamples(poses=q[hit], depth=depth[hit], drawn=len(q), region_fraction=fraction)


def sample_near(scene: Scene, triangles: np.ndarray, samples: int, seed, lam: float,
                jitter: float = 0.25, threads: int = 0, weights: Optional[np.ndarray] = None
                ) -> CollisionSamples:
    """``samples`` poses drawn around lifted triangles (m, 3, 3), kept where they collide.

    Around each triangle a share of ``samples`` proportional to ``weights`` (default equal;
    largest remainders round it): a uniform point of the triangle plus Gaussian noise of
    standard deviation ``jitter`` times its longest edge, mapped back to a pose (theta
    modulo 2 pi).  Deterministic for a seed (an int or a sequence of ints).

    Examples
    --------
    >>> from ebcage.library import scenes
    >>> s = scenes.load("cup")
    >>> tri = np.array([[[0.0, -0.01, 0.0], [0.01, -0.01, 0.0], [0.0, -0.01, 0.01]]])
    >>> hits = sample_near(s, tri, 100, seed=1, lam=1.0)
    >>> hits.drawn, len(hits.poses) > 50
    (100, True)
    """
    n = check_int(samples, "samples", 0, MAX_SAMPLES)
    tri = np.asarray(triangles, float).reshape(-1, 3, 3)
    if n == 0 or len(tri) == 0:
        return CollisionSamples(np.zeros((0, 3)), np.zeros(0), 0)
    rng = np.random.default_rng(seed)
    w = np.ones(len(tri)) if weights is None else np.maximum(np.asarray(weights, float).reshape(-1), 0.0)
    w = w / w.sum() if w.sum() > 0 else np.full(len(tri), 1.0 / len(tri))
    share = w * n
    count = np.floor(share).astype(np.int64)
    extra = np.argsort(-(share - count), kind="stable")[: n - int(count.sum())]
    count[extra] += 1
    pick = np.repeat(np.arange(len(tri)), count)
    t = tri[pick]
    w = rng.dirichlet(np.ones(3), size=n)
    edge = np.linalg.norm(t - np.roll(t, 1, axis=1), axis=2).max(axis=1)
    p = np.einsum("nk,nkc->nc", w, t) + rng.normal(size=(n, 3)) * (jitter * edge)[:, None]
    q = np.column_stack([p[:, 0], p[:, 1], np.mod(p[:, 2] / (lam * scene.rho), 2.0 * np.pi)])
    depth = scene.penetration_depth(q, threads)
    hit = depth > 0
    return CollisionSamples(poses=q[hit], depth=depth[hit], drawn=n)
