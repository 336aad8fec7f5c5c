"""The certificate of a path's segments: straight motions of the part proved collision-free.

Certification of a segment from ``q1`` to ``q2`` (translation ``dt``, rotation ``dth``
about the centroid): along it no point of the part moves by more than
``L = |dt| + rho |dth|``; with :func:`~ebcage.escape.clearance.clearance` ``c(q)`` a lower bound on
the distance between the placed part and the gripper, the segment is free if
``c(q1) + c(q2) > L``, else it is bisected (see :mod:`ebcage.escape`).  A pure translation that
starts or ends in contact is decided by the exact swept-region test
(:func:`~ebcage.escape.clearance.translation_is_free`).  Every search of :mod:`ebcage.escape`
(the lattices, the OMPL planner, the route along the free slices) certifies its paths here.
"""

from __future__ import annotations

import math
from typing import Optional, Tuple

import numpy as np

from .. import _core
from ..scene import Scene
from ..tolerances import AXIS_SNAP, CEIL_SLACK, CLEARANCE_BISECTIONS, RHO_INFLATION, WALL_DEPTH_FRACTION
from .clearance import translation_is_free

__all__ = ["SegmentCertifier", "certify_path"]


# deepest bisection of a path's segment by certify_path
_MAX_CERTIFY_DEPTH = 20


class SegmentCertifier:
    """Certifies straight motions of the part collision-free (see the module docstring).

    Parameters
    ----------
    scene : Scene
    threads : int
        Threads of the clearance kernel.
    min_fraction : float
        Bisection stops at sub-segments of this fraction of a segment's length.
    """

    def __init__(self, scene: Scene, threads: int = 0, min_fraction: float = 1.0 / 64.0):
        self.scene, self.threads = scene, threads
        self.packed = scene._packed
        self.rho = scene.rho * (1.0 + RHO_INFLATION)
        self.max_depth = max(0, int(math.ceil(math.log2(1.0 / min_fraction) - CEIL_SLACK)))
        self.evaluated = 0

    def clearance(self, poses: np.ndarray) -> np.ndarray:
        """Lower bound on the part-gripper distance at each pose (0 when touching or overlapping)."""
        self.evaluated += len(poses)
        ox, oo, gx, go = self.packed
        return _core.clearance(ox, oo, gx, go, np.ascontiguousarray(poses), self.threads)

    def depth(self, poses: np.ndarray) -> np.ndarray:
        """Exact penetration depth at each pose (> 0: in collision)."""
        ox, oo, gx, go = self.packed
        return _core.penetration_depth(ox, oo, gx, go, np.ascontiguousarray(poses), self.threads)

    def length(self, qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
        """Largest distance any point of the part moves along each segment."""
        d = qb - qa
        return np.hypot(d[:, 0], d[:, 1]) + self.rho * np.abs(d[:, 2])

    def certify(self, qa: np.ndarray, qb: np.ndarray, ca: np.ndarray, cb: np.ndarray,
                depth: Optional[int] = None) -> np.ndarray:
        """Which segments ``qa -> qb`` (end clearances ``ca``, ``cb``) are certified free: the
        sum rule, bisected at most ``depth`` times, all pieces of one depth in one batch.  A
        segment fails at once when a midpoint is in collision.
        """
        depth = self.max_depth if depth is None else depth
        ok = np.ones(len(qa), bool)
        owner = np.arange(len(qa))
        for level in range(depth + 1):
            bad = ~(ca + cb > self.length(qa, qb))
            if level == depth or not bad.any():
                ok[owner[bad]] = False
                break
            qa, qb, ca, cb, owner = qa[bad], qb[bad], ca[bad], cb[bad], owner[bad]
            qm = 0.5 * (qa + qb)
            cm = self.clearance(qm)
            touch = np.flatnonzero(cm <= 0.0)
            if len(touch):
                ok[owner[touch[self.depth(qm[touch]) > 0.0]]] = False
            keep = ok[owner]                     # pieces of segments not yet refuted
            qa, qb, qm, ca, cb, cm, owner = qa[keep], qb[keep], qm[keep], ca[keep], cb[keep], cm[keep], owner[keep]
            qa, qb = np.concatenate([qa, qm]), np.concatenate([qm, qb])
            ca, cb = np.concatenate([ca, cm]), np.concatenate([cm, cb])
            owner = np.concatenate([owner, owner])
        return ok

    def translation(self, qa: np.ndarray, qb: np.ndarray) -> bool:
        """Exact test of a pure translation, which may start or end in contact."""
        return translation_is_free(self.scene, qa, qb[:2] - qa[:2], self.threads)

    def lift_off(self, q0: np.ndarray, grad: Tuple[float, float], margin: float,
                 farthest: Optional[float] = None) -> Optional[np.ndarray]:
        """A pose of clearance >= margin reached from q0 by a pure translation that the exact
        swept-region test certifies, of least potential (then shortest); None if none is found.
        Along each of 72 directions the first of doubling distances (up to ``farthest``, default
        rho) that clears is bisected towards the last that does not.
        """
        ang = np.arange(72) * (2.0 * math.pi / 72)
        u = np.stack([np.cos(ang), np.sin(ang)], 1)
        u[np.abs(u) < AXIS_SNAP] = 0.0       # along the axes exactly: a part as wide as a slot may slide in it
        far = self.rho if farthest is None else max(float(farthest), self.rho)
        dist = 2.0 * margin * 2.0 ** np.arange(max(1, int(math.log2(far / (2.0 * margin))) + 2))

        def placed(d: np.ndarray, rows: np.ndarray) -> np.ndarray:
            return np.column_stack([q0[0] + d * u[rows, 0], q0[1] + d * u[rows, 1], np.full(len(d), q0[2])])
        rows = np.repeat(np.arange(72), len(dist))
        grid = placed(np.tile(dist, 72), rows)
        clear = (self.clearance(grid) >= margin).reshape(72, len(dist))
        inside = (self.depth(grid) > WALL_DEPTH_FRACTION * self.rho).reshape(72, len(dist))   # (rounding is not a wall)
        first = np.argmax(clear, axis=1)
        # directions that clear before passing through the gripper (the exact test decides)
        hit = np.flatnonzero(clear.any(axis=1) & ~np.any(inside & (np.arange(len(dist)) < first[:, None]), axis=1))
        if not len(hit):
            return None
        k = first[hit]
        hi_d = dist[k]
        lo_d = np.where(k > 0, dist[np.maximum(k - 1, 0)], 0.0)
        for _ in range(CLEARANCE_BISECTIONS):   # the least clearing distance along each direction, within 1/4096
            mid = 0.5 * (lo_d + hi_d)
            ok = self.clearance(placed(mid, hit)) >= margin
            hi_d, lo_d = np.where(ok, mid, hi_d), np.where(ok, lo_d, mid)
        q = placed(hi_d, hit)
        order = np.lexsort((hi_d, grad[0] * q[:, 0] + grad[1] * q[:, 1]))
        for j in order[:64]:
            if self.translation(q0, q[j]):
                return q[j]
        return None


def certify_path(cert: SegmentCertifier, path: np.ndarray, min_length: float) -> np.ndarray:
    """Which segments of ``path`` are certified collision-free: the clearance sum rule,
    bisected down to pieces of about ``min_length``, or, for a pure translation with an end
    in contact, the exact swept-region test.
    """
    qa, qb = path[:-1], path[1:]
    ca, cb = cert.clearance(qa), cert.clearance(qb)
    L = float(cert.length(qa, qb).max(initial=0.0))
    depth = int(min(_MAX_CERTIFY_DEPTH, max(0, math.ceil(math.log2(max(L, min_length) / min_length)) + 2)))
    ok = cert.certify(qa, qb, ca, cb, depth)
    for e in np.flatnonzero(~ok & (qa[:, 2] == qb[:, 2]) & (np.minimum(ca, cb) <= 0)):
        ok[e] = cert.translation(qa[e], qb[e])
    return ok
