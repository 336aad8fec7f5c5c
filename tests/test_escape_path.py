"""Explicit escape paths (upper bounds) and the clearance kernel, checked independently
with shapely."""

import math

import numpy as np
import pytest
import shapely
from shapely.geometry.polygon import orient

import ebcage
from ebcage import _core
from ebcage.errors import ParameterError
from ebcage.escape import EscapePath, escape_path
from ebcage.escape.clearance import clearance
from ebcage.geometry import pack_pieces, transform_polygon

CUP_POSE = (0.0, 0.05 * math.cos(math.pi / 32), 0.0)
CUP_TRUE = 9.81 * 0.06


def _convex(rng, n=7, scale=1.0, center=(0.0, 0.0)):
    pts = rng.normal(size=(n, 2)) * scale + np.asarray(center)
    hull = orient(shapely.MultiPoint(pts).convex_hull, 1.0)
    return np.ascontiguousarray(np.asarray(hull.exterior.coords)[:-1])


def _overlap_area(scene, q):
    part = shapely.Polygon(scene.object_at(q))
    return max(part.intersection(shapely.Polygon(g)).area for g in scene.gripper)


def _assert_path_free(scene, path, per_segment=60):
    """Independent exact check: interpolate every segment finely, intersect with shapely."""
    tol = 1e-12 * shapely.Polygon(scene.polygon).area
    for q1, q2 in zip(path[:-1], path[1:]):
        for t in np.linspace(0.0, 1.0, per_segment):
            q = q1 + t * (q2 - q1)
            assert _overlap_area(scene, q) <= tol, (q1, q2, t)


def _beyond_reach(scene, q, margin=0.0):
    pts = np.concatenate(scene.gripper)
    lo, hi = pts.min(0) - margin, pts.max(0) + margin
    d = np.maximum(np.maximum(lo - q[:2], q[:2] - hi), 0.0)
    return float(np.hypot(*d)) > scene.rho


# ------------------------------------------------------------------ clearance kernel
@pytest.fixture
def rng():
    return np.random.default_rng(20240611)


def test_clearance_matches_shapely_on_random_convex_pairs(rng):
    n_over = n_sep = 0
    for _ in range(300):
        a = _convex(rng, n=int(rng.integers(3, 9)), scale=rng.uniform(0.2, 1.0))
        b = _convex(rng, n=int(rng.integers(3, 9)), scale=rng.uniform(0.2, 1.0),
                    center=rng.uniform(-2, 2, size=2))
        ax, ao = pack_pieces([a])
        bx, bo = pack_pieces([b])
        poses = np.column_stack([rng.uniform(-2, 2, 8), rng.uniform(-2, 2, 8), rng.uniform(-4, 4, 8)])
        c = _core.clearance(ax, ao, bx, bo, poses, 1)
        B = shapely.Polygon(b)
        for q, ci in zip(poses, c):
            A = shapely.Polygon(transform_polygon(a, q))
            d = A.distance(B)
            if A.intersection(B).area > 1e-12:
                assert ci == 0.0
                n_over += 1
            else:
                assert abs(ci - d) <= 1e-9
                assert ci <= d + 1e-15  # conservative
                n_sep += d > 0
    assert n_over > 50 and n_sep > 50


def test_clearance_multi_piece_is_min_over_pairs(rng):
    obj = [_convex(rng, 5, 0.3, (-0.4, 0.0)), _convex(rng, 6, 0.3, (0.4, 0.1))]
    grip = [_convex(rng, 4, 0.5, c) for c in [(3, 0), (-3, 1), (0, 3)]]
    ox, oo = pack_pieces(obj)
    gx, go = pack_pieces(grip)
    poses = np.column_stack([rng.uniform(-3, 3, 400), rng.uniform(-2, 3, 400), rng.uniform(-4, 4, 400)])
    c1 = _core.clearance(ox, oo, gx, go, poses, 1)
    c2 = _core.clearance(ox, oo, gx, go, poses, 2)
    np.testing.assert_array_equal(c1, c2)  # independent of the thread count
    G = shapely.MultiPolygon([shapely.Polygon(g) for g in grip])
    for q, ci in zip(poses, c1):
        O = shapely.MultiPolygon([shapely.Polygon(transform_polygon(p, q)) for p in obj])
        if O.intersection(G).area > 1e-12:
            assert ci == 0.0
        else:
            assert abs(ci - O.distance(G)) <= 1e-9


def test_clearance_scene_helper_and_touching():
    s = ebcage.library.scenes.load("cup")
    c = clearance(s, [CUP_POSE, (0.0, 0.06, 0.0), (0.0, 0.03, 0.0)])
    assert c[0] == 0.0  # resting on the floor: touching
    assert c[1] == pytest.approx(0.06 - CUP_POSE[1], abs=1e-12)  # floor below is nearest
    assert c[2] == 0.0  # sunk into the floor


# ------------------------------------------------------------------ escape path: the cup
@pytest.fixture(scope="module")
def cup_result():
    s = ebcage.library.scenes.load("cup")
    return s, escape_path(s, CUP_POSE, planner="lattice")


def test_cup_upper_bound_brackets_exact_energy(cup_result):
    s, res = cup_result
    assert isinstance(res, EscapePath)
    assert res.found and res.upper is not None
    assert res.upper >= CUP_TRUE * (1 - 1e-9)  # an upper bound is never below the truth
    assert res.upper <= 1.10 * CUP_TRUE
    # upper is the path's potential rise
    pot = s.potential_at(res.path)
    assert res.upper == pytest.approx(pot.max() - s.potential_at(np.array(CUP_POSE)), rel=1e-12)
    assert res.expanded > 0 and res.seconds > 0 and res.evaluated >= res.expanded


def test_cup_path_starts_at_pose_and_ends_beyond_reach(cup_result):
    s, res = cup_result
    assert res.path.shape[1] == 3 and len(res.path) >= 2
    assert res.path[0].tolist() == list(CUP_POSE)
    assert _beyond_reach(s, res.path[-1])
    # lattice segments: one coordinate changes per segment, theta is never wrapped
    h, dth = res.resolution
    steps = np.diff(res.path, axis=0)
    assert np.all((np.abs(steps) > 1e-15).sum(1) == 1)
    for col, unit in ((0, h), (1, h), (2, dth)):
        k = steps[:, col] / unit
        assert np.allclose(k, np.round(k), atol=1e-6)


def test_cup_path_collision_free_along_its_length(cup_result):
    s, res = cup_result
    _assert_path_free(s, res.path, per_segment=80)


def test_cup_exit_ray_is_free_and_does_not_raise_potential(cup_result):
    s, res = cup_result
    d = res.exit_direction
    assert d is not None and abs(np.hypot(*d) - 1) < 1e-12
    grad = np.array(s.gradient())
    assert grad @ d <= 1e-12
    end = res.path[-1]
    far = end + np.array([d[0], d[1], 0.0]) * 10 * s.half_width
    _assert_path_free(s, np.array([end, far]), per_segment=400)


def test_coarse_lattice_uses_bisection_and_stays_free():
    # a coarse lattice makes many edges pass near the walls, where the direct test fails
    s = ebcage.library.scenes.load("cup")
    res = escape_path(s, CUP_POSE, resolution=(0.011, 0.2), planner="lattice")
    assert res.found
    assert res.upper >= CUP_TRUE * (1 - 1e-9)
    assert res.evaluated > res.expanded
    _assert_path_free(s, res.path, per_segment=120)


@pytest.mark.parametrize("name", ["v-gravity", "v-push"])
def test_other_scenes_paths_are_free(name):
    s = ebcage.library.scenes.load(name)
    pose = np.array([*s.centroid, 0.0])
    res = escape_path(s, pose, time_limit=None, iterations=256)
    assert res.found and res.upper >= 0
    assert res.path[0].tolist() == pose.tolist()
    assert _beyond_reach(s, res.path[-1])
    _assert_path_free(s, res.path, per_segment=40)


def test_push_in_oblique_direction():
    s = ebcage.library.scenes.load("v-push")
    d = np.array([0.3, 1.0]) / np.hypot(0.3, 1.0)
    s2 = s.with_potential(ebcage.Potential("push", direction=tuple(d)))
    pose = np.array([*s.centroid, 0.0])
    res = escape_path(s2, pose)
    assert res.found
    assert np.array(s2.gradient()) @ res.exit_direction <= 1e-12
    _assert_path_free(s2, res.path, per_segment=40)


def test_pose_beyond_reach_is_its_own_path():
    s = ebcage.library.scenes.load("cup")
    q = (1.0, 1.0, 0.3)
    res = escape_path(s, q)
    assert res.found and res.upper == 0.0 and res.path.tolist() == [list(q)]


# ------------------------------------------------------------------ honest failure
def test_ring_has_no_escape_and_the_search_ends():
    s = ebcage.library.scenes.load("ring")
    res = escape_path(s, (0.0, 0.0, 0.0), max_nodes=20_000, time_limit=None, planner="deterministic")
    assert not res.found and res.upper is None
    assert res.path.shape == (1, 3)
    assert res.expanded <= 20_000      # the count budget ends it


def test_ring_spin_has_no_escape():
    s = ebcage.library.scenes.load("ring-spin")
    # every search of "auto" on count budgets (no clock: the same search on any machine): the
    # slices' rounds, 200k lattice nodes, then OMPL's 2048 milestones per level
    res = escape_path(s, (0.0, 0.0, 0.0), max_nodes=200_000, time_limit=None, iterations=2048)
    assert not res.found and res.upper is None
    assert res.passes > 0 and res.expanded > 100_000   # the lattices searched, not skipped


def test_budget_exhaustion_is_reported():
    s = ebcage.library.scenes.load("cup")
    res = escape_path(s, CUP_POSE, max_nodes=50, planner="lattice")  # the lattice's budget (OMPL would find one)
    assert not res.found and res.upper is None and not res.exhausted
    assert res.expanded <= 50


def test_pose_in_collision_raises():
    s = ebcage.library.scenes.load("cup")
    with pytest.raises(ParameterError, match="collision"):
        escape_path(s, (0.0, 0.02, 0.0))


@pytest.mark.parametrize("kwargs", [dict(resolution=-1.0), dict(resolution=(0.01,)), dict(max_nodes=0),
                                    dict(time_limit=0.0)])
def test_bad_parameters_raise(kwargs):
    s = ebcage.library.scenes.load("cup")
    with pytest.raises(ParameterError):
        escape_path(s, CUP_POSE, **kwargs)


def test_bad_pose_raises():
    s = ebcage.library.scenes.load("cup")
    with pytest.raises(ParameterError):
        escape_path(s, (0.0, float("nan"), 0.0))
    with pytest.raises(ParameterError):
        escape_path(s, (0.0, 0.05))
