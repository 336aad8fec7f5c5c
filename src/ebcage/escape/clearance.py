"""Clearance and swept-region tests: what certifies a motion of the part collision-free.

:func:`clearance` ``c(q)`` is a lower bound on the distance between the part placed at
``q`` and the gripper.  Along a motion from ``q1`` to ``q2`` (translation ``dt``, rotation
``dth`` about the centroid) no point of the part moves by more than
``L = |dt| + rho |dth|`` (``rho`` the largest centroid-to-vertex distance; a chord is no
longer than its arc), so the motion is free if ``c(q1) + c(q2) > L``.  A pure translation,
which may start in contact (clearance 0), is free when the region each convex piece sweeps
(the convex hull of its two placements) has an interior disjoint from the gripper:
:func:`translation_is_free`, the exact separating-axis predicate of
:meth:`ebcage.Scene.collision_free`.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _core
from ..geometry import convex_hull, pack_pieces
from ..scene import Scene

__all__ = ["clearance", "translation_is_free"]


def clearance(scene: Scene, poses: np.ndarray, threads: int = 0) -> np.ndarray:
    """Lower bound on the distance between the placed part and the gripper, per pose.

    The minimum over pairs of convex pieces of part and gripper of their Euclidean
    distance, 0 when any pair overlaps or touches; never larger than the true distance
    (a relative margin of 1e-12 is subtracted).

    Examples
    --------
    >>> import ebcage
    >>> s = ebcage.library.scenes.load("cup")
    >>> round(float(clearance(s, [[0.0, 0.06, 0.0]])[0]), 6)  # 0.06 - 0.05 cos(pi/32) above the floor
    0.010241
    """
    q = np.ascontiguousarray(np.asarray(poses, float).reshape(-1, 3))
    ox, oo, gx, go = scene._packed
    return _core.clearance(ox, oo, gx, go, q, threads)


def translation_is_free(scene: Scene, pose: np.ndarray, d: np.ndarray, threads: int = 0) -> bool:
    """Exact test that translating the part at ``pose`` by ``d`` never enters the gripper.

    Each convex piece A sweeps conv(A, A + d); the part is free along the whole
    translation iff no swept hull's interior meets a gripper piece's interior.
    """
    c, s = math.cos(pose[2]), math.sin(pose[2])
    dl = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])  # d in the part's frame
    hulls = [convex_hull(np.vstack([p, p + dl])) for p in scene.object_pieces]
    if any(len(hh) < 3 for hh in hulls):
        return False
    hx, ho = pack_pieces(hulls)
    _, _, gx, go = scene._packed
    q = np.ascontiguousarray(np.asarray(pose, float).reshape(1, 3))
    return bool(_core.penetration_depth(hx, ho, gx, go, q, threads)[0] <= 0.0)
