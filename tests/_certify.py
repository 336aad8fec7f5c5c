"""Independent certification of escape paths, shared by the escape-path tests.

Every segment is re-certified without ebcage's kernels: shapely's exact distances between the
placed part and the gripper feed the clearance sum rule (a motion of largest point displacement
L between poses at distances d1, d2 is free if d1 + d2 > L), bisected where needed; a pure
translation out of contact is checked by shapely on the region the part sweeps (per triangle of
a constrained Delaunay triangulation of the part, the hull of its two placements); and dense
exact collision checks (``Scene.collision_free``) run along every segment.
"""
from __future__ import annotations

import numpy as np
import pytest
import shapely


def placed(scene, poses):
    """The part's shell at each pose (n, 3) as shapely polygons, placed here by numpy alone."""
    q = np.asarray(poses, float).reshape(-1, 3)
    P = np.asarray(scene.local_polygon, float)
    c, s = np.cos(q[:, 2])[:, None], np.sin(q[:, 2])[:, None]
    x = c * P[:, 0] - s * P[:, 1] + q[:, :1]
    y = s * P[:, 0] + c * P[:, 1] + q[:, 1:2]
    return shapely.polygons(np.stack([x, y], axis=-1))


def distances(scene, poses, grip):
    """shapely's exact distance from the part at each pose to the gripper (one vectorised call)."""
    return shapely.distance(placed(scene, poses), grip)


def _swept_is_free(scene, qa, qb, grip) -> bool:
    local = shapely.Polygon(scene.local_polygon, list(scene.local_holes))
    c, s = np.cos(qa[2]), np.sin(qa[2])
    for t in shapely.get_parts(shapely.constrained_delaunay_triangles(local)):
        rot = np.asarray(t.exterior.coords)[:-1] @ np.array([[c, s], [-s, c]])
        swept = shapely.MultiPoint(np.vstack([rot + qa[:2], rot + qb[:2]])).convex_hull
        if swept.intersection(grip).area >= 1e-14:
            return False
    return True


def assert_certified(scene, path, depth=14, spacing=2e-5):
    """Independent certification of every segment of ``path`` (see the module docstring)."""
    grip = shapely.union_all([shapely.Polygon(g) for g in scene.gripper])
    shapely.prepare(grip)
    rho = float(np.max(np.hypot(*scene.local_polygon.T)))
    path = np.asarray(path, float)
    d = distances(scene, path, grip)
    # the sum rule, bisected level by level over every segment at once (the same intervals, and
    # the same depth limit, as one bisection per segment: each interval's test is its own)
    qa, qb, ca, cb, seg = path[:-1], path[1:], d[:-1], d[1:], np.arange(len(path) - 1)
    contact = (qa[:, 2] == qb[:, 2]) & (np.minimum(ca, cb) <= 1e-12)
    for i in np.flatnonzero(contact):  # a translation out of (or into) contact
        assert _swept_is_free(scene, qa[i], qb[i], grip), (qa[i], qb[i])
    a, b, da, db, which = qa[~contact], qb[~contact], ca[~contact], cb[~contact], seg[~contact]
    for k in range(depth + 1):
        open_ = ~(da + db > np.hypot(*(b[:, :2] - a[:, :2]).T) + rho * np.abs(b[:, 2] - a[:, 2]))
        if not open_.any():
            break
        i = int(np.flatnonzero(open_)[0])
        assert k < depth, f"segment {path[which[i]]} -> {path[which[i] + 1]} not certified near {a[i]}"
        a, b, da, db, which = a[open_], b[open_], da[open_], db[open_], which[open_]
        m = 0.5 * (a + b)
        dm = distances(scene, m, grip)
        a, b = np.concatenate([a, m]), np.concatenate([m, b])
        da, db, which = np.concatenate([da, dm]), np.concatenate([dm, db]), np.concatenate([which, which])
    # and dense exact collision checks along every segment, far below the part's clearances
    for pa, pb in zip(path[:-1], path[1:]):
        n = int(np.ceil((np.hypot(*(pb[:2] - pa[:2])) + rho * abs(pb[2] - pa[2])) / spacing)) + 2
        t = np.linspace(0.0, 1.0, n)[:, None]
        assert scene.collision_free((1 - t) * pa + t * pb).all()


def beyond(scene, q) -> bool:
    """The part's bounding circle at q misses the gripper's bounding box."""
    pts = np.concatenate(scene.gripper)
    lo, hi = pts.min(0), pts.max(0)
    d = np.maximum(np.maximum(lo - q[:2], q[:2] - hi), 0.0)
    return bool(np.hypot(*d) > float(np.max(np.hypot(*scene.local_polygon.T))))


def check_escape(scene, pose, res):
    """A found escape path: it starts at the pose, ends beyond the reach, its ``upper`` is its
    highest potential above the start, and every segment is certified independently.
    """
    assert res.found, res
    assert np.array_equal(res.path[0], np.asarray(pose, float))
    assert beyond(scene, res.path[-1])
    P = scene.potential_at(res.path)
    assert res.upper == pytest.approx(max(0.0, P.max() - P[0]), abs=1e-12)
    assert_certified(scene, res.path)
