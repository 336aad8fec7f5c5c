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


def distances(scene, poses, grip):
    parts = shapely.polygons(np.stack([scene.object_at(q) for q in poses]))
    return shapely.distance(parts, grip)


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
    rho = float(np.max(np.hypot(*scene.local_polygon.T)))
    for qa, qb in zip(path[:-1], path[1:]):
        da, db = distances(scene, [qa, qb], grip)
        if qa[2] == qb[2] and min(da, db) <= 1e-12:  # a translation out of (or into) contact
            assert _swept_is_free(scene, qa, qb, grip), (qa, qb)
            continue
        stack = [(qa, qb, da, db, 0)]
        while stack:  # the sum rule, bisected
            a, b, ca, cb, k = stack.pop()
            if ca + cb > np.hypot(*(b[:2] - a[:2])) + rho * abs(b[2] - a[2]):
                continue
            assert k < depth, f"segment {qa} -> {qb} not certified near {a}"
            m = 0.5 * (a + b)
            cm = float(distances(scene, [m], grip)[0])
            stack += [(a, m, ca, cm, k + 1), (m, b, cm, cb, k + 1)]
        # and dense exact collision checks, far below the part's clearances
        n = int(np.ceil((np.hypot(*(qb[:2] - qa[:2])) + rho * abs(qb[2] - qa[2])) / spacing)) + 2
        t = np.linspace(0.0, 1.0, n)[:, None]
        assert scene.collision_free((1 - t) * qa + t * qb).all()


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
