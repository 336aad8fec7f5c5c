"""Escape paths along the free slices (issue 12 item 5): routes through the exact free space,
certified upper bounds within a few per cent of the certified lower bounds.

Every route is re-certified independently of ebcage's kernels (tests/_certify.py); the free
slices' own claim (every translation of F_k keeps the clearance at every angle of slab k) is
checked with shapely distances at random points and angles.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely

import ebcage
from ebcage.escape import escape_path
from ebcage.escape.slice_route import slab_edges, slice_escape
from ebcage.geometry import rectangle, regular_polygon
from ebcage.scene import Potential, Scene
from ebcage.slices import FreeSliceGraph, SliceGraph, alignment_angles

sys.path.insert(0, str(Path(__file__).parent))
import _scenes_quality as Q  # noqa: E402
from _certify import assert_certified, check_escape  # noqa: E402
from test_escape_planner import slot_bar_lower_bound  # noqa: E402

CUP_POSE = (0.0, 0.05 * np.cos(np.pi / 32), 0.0)


def test_cup_route_brackets_the_exact_escape_energy():
    scene = ebcage.library.scenes.load("cup")
    u_star = 9.81 * scene.mass * 0.06          # the disk must rise over the walls (exact)
    res = slice_escape(scene, CUP_POSE, time_limit=None)
    assert res.method.startswith("slices(")
    assert u_star * (1 - 1e-9) <= res.upper <= 1.005 * u_star
    assert res.levels and all(u >= u_star * (1 - 1e-9) for u, ok, _ in res.levels if ok)
    check_escape(scene, CUP_POSE, res)
    # escape_path takes it first, and keeps it when it is good enough
    auto = escape_path(scene, CUP_POSE, good_enough=1.01 * u_star)
    assert auto.method.startswith("slices(") and auto.upper == pytest.approx(res.upper)
    assert escape_path(scene, CUP_POSE, planner="slices").method.startswith("slices(")


def _random_points(graph, k, n, rng):
    """Uniform points of slab k's free slice (its triangles, by area) and angles of the slab."""
    sl = graph._slabs[k]
    tri = sl.triangles
    d1, d2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    area = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    pick = rng.choice(len(tri), n, p=area / area.sum())
    a, b = rng.random(n), rng.random(n)
    flip = a + b > 1
    a[flip], b[flip] = 1 - a[flip], 1 - b[flip]
    xy = tri[pick, 0] + a[:, None] * d1[pick] + b[:, None] * d2[pick]
    return np.column_stack([xy, rng.uniform(sl.lo, sl.hi, n)])


@pytest.mark.parametrize("name", ["cup", "t-slot", "comb", "l-part"])
def test_free_slices_keep_their_clearance_at_every_angle_of_their_slab(name):
    if name == "l-part":   # a non-convex part: several convex pieces, each swept
        part = np.array([[0, 0], [0.03, 0], [0.03, 0.008], [0.008, 0.008], [0.008, 0.025], [0, 0.025]], float)
        scene = Scene(polygon=part, gripper=(rectangle(-0.05, -0.01, 0.05, 0.0), rectangle(-0.05, 0.0, -0.04, 0.04),
                                             regular_polygon(7, 0.01, (0.02, 0.03))), potential=Potential("gravity"))
    else:
        scene = ebcage.library.scenes.load("cup") if name == "cup" else Q.BUILDERS[name]()[0]
    delta = scene.object_diameter / 4000.0
    g = FreeSliceGraph(scene, slab_edges(36, [0.3, 1.0]), delta)
    rng = np.random.default_rng(5)
    grip = shapely.union_all([shapely.Polygon(p) for p in scene.gripper])
    checked = 0
    for k in range(g.slabs):
        if not len(g._slabs[k].triangles):
            continue
        q = _random_points(g, k, 40, rng)
        parts = shapely.polygons(np.stack([scene.object_at(p) for p in q]))
        d = shapely.distance(parts, grip)
        assert np.all(d >= delta * (1 - 1e-6)), (k, q[np.argmin(d)], d.min(), delta)
        checked += len(q)
    assert checked >= 40 * 30
    assert np.sum(np.diff(g.edges) == 0) == 2          # the two slabs of zero width


def test_slot_bar_stands_up_and_drops_through_the_slot():
    scene, _ = Q.slot_bar()
    rest = (0.0, 0.005, 0.0)                       # lying on the floor over the slot
    res = slice_escape(scene, rest, time_limit=None)
    lower = slot_bar_lower_bound(scene, rest)      # a closed-form lower bound of u* (0.305 J)
    assert lower <= res.upper <= 1.04 * lower
    assert res.path[-1][1] < -0.01                 # out through the floor: the only exit
    check_escape(scene, rest, res)


def test_t_in_a_rotated_slot_route_meets_the_certified_lower_bound():
    scene, level = Q.BUILDERS["t-slot"]()
    pose = np.array([*scene.centroid, 0.0])        # the stem in the 45-degree slot
    lower = SliceGraph(scene, 90).refined_for(pose[None], 2).lower_bound(pose[None])[0]
    res = slice_escape(scene, pose, time_limit=None)
    closed = level(pose) - scene.potential_at(pose)    # drawing the stem straight out
    assert 0.1 < lower <= res.upper <= 1.06 * lower
    assert res.upper < 0.8 * closed                # it pivots out before the stem is clear
    check_escape(scene, pose, res)


def test_a_start_touching_the_floor_and_both_walls_leaves_first():
    from ebcage.library.scenes import u_cup
    w, H = 0.02, 0.05     # a square exactly as wide as the cup
    scene = Scene(polygon=rectangle(-w, -w, w, w), gripper=tuple(u_cup(w, H, 0.01)),
                  potential=Potential("gravity"), mass=1.0)
    pose = (0.0, w, 0.0)
    res = slice_escape(scene, pose, time_limit=None)
    u_star = 9.81 * H     # lift by the wall height, then slide off the wall top
    assert u_star - 1e-9 <= res.upper <= 1.01 * u_star
    assert res.path[1][2] == pose[2] and res.path[1][1] > pose[1]    # a pure translation up first
    check_escape(scene, pose, res)


def test_bar_in_a_45_degree_channel_follows_it():
    from test_escape_narrow import _channel_scene
    scene, pose, u_star = _channel_scene()
    assert any(abs(a - math.pi / 4) < 1e-9 for a in alignment_angles(scene))
    res = slice_escape(scene, pose, time_limit=None)
    assert 9.81 * (0.12 - 0.03) * math.sin(math.pi / 4) <= res.upper <= u_star
    check_escape(scene, pose, res)


def test_a_complete_cage_has_no_route():
    discs = tuple(regular_polygon(48, 0.057, c) for c in [(0.09, 0), (-0.09, 0), (0, 0.09), (0, -0.09)])
    scene = Scene(polygon=rectangle(-0.03, -0.01, 0.03, 0.01), gripper=discs, potential=Potential("none"))
    res = slice_escape(scene, (0.0, 0.0, 0.4), time_limit=None)
    assert not res.found and res.upper is None and res.path.shape == (1, 3)
    assert res.levels and all(not ok for _, ok, _ in res.levels)
    assert len(res.levels) <= 4       # halving the slabs twice, then it stops (a count, not the clock)


def _random_scene(seed):
    from test_slices import _random_scene as scene_of
    return scene_of(seed)


@pytest.mark.parametrize("seeds", [range(3)] + [pytest.param(range(a, a + 3), marks=pytest.mark.slow)
                                                 for a in range(3, 24, 3)],
                         ids=lambda seeds: f"scenes {seeds.start}-{seeds.stop - 1}")
def test_lower_bounds_stay_below_routes_on_random_scenes(seeds):
    # the routes are certified free (here, independently), so each is at least u*: any sound
    # lower bound stays below, and a tight route makes this a sharp test of the lower bound.
    # Per scene, the first of its two most caged poses that has a route (the two are nearly
    # always in one well: the second is tried only when the first has none); a scene may have
    # none (a complete cage, or no route at these counts), two of three have one.
    from test_slices import _free_poses
    checked = 0
    for seed in seeds:
        s = _random_scene(seed)
        g = SliceGraph(s, 45)
        q = _free_poses(s, 3000, np.random.default_rng(100 + seed))
        u = g.lower_bound(q)
        for i in np.argsort(-u)[:2]:
            if not np.isfinite(u[i]) or u[i] <= 0:
                continue
            u2 = g.refined_for(q[i][None], 2).lower_bound(q[i][None])[0]
            res = slice_escape(s, q[i], time_limit=None)
            if res.found:
                checked += 1
                assert max(u[i], u2) <= res.upper + 1e-12, (seed, q[i], u[i], u2, res.upper)
                assert_certified(s, res.path)
                break
    assert checked >= len(seeds) - 1


def test_alignment_angles_find_a_tilted_slot():
    tilt = math.radians(30)
    c, s_ = math.cos(tilt), math.sin(tilt)
    wall = rectangle(0.0, 0.0, 0.1, 0.01) @ np.array([[c, s_], [-s_, c]])
    scene = Scene(polygon=rectangle(-0.02, -0.005, 0.02, 0.005), gripper=(wall,), potential=Potential("none"))
    a = alignment_angles(scene)
    for want in (tilt, tilt + math.pi / 2, tilt + math.pi, tilt + 1.5 * math.pi):
        assert np.min(np.abs((a - want + math.pi) % (2 * math.pi) - math.pi)) < 1e-8
    assert np.all((0 <= a) & (a < 2 * math.pi)) and len(a) == len(np.unique(a))


def test_bad_arguments_are_parameter_errors():
    scene = ebcage.library.scenes.load("cup")
    for kwargs, word in ((dict(slabs=4), "slabs"), (dict(rounds=-1), "rounds"), (dict(clearance=0.0), "clearance"),
                         (dict(time_limit=0), "time_limit")):
        with pytest.raises(ebcage.ParameterError, match=word):
            slice_escape(scene, CUP_POSE, **kwargs)
    with pytest.raises(ebcage.ParameterError, match="collision"):
        slice_escape(scene, (0.0, 0.0, 0.0))
    with pytest.raises(ebcage.ParameterError, match="pi / 2"):
        FreeSliceGraph(scene, [0.0, 2.0, 2 * math.pi], 1e-4)
    with pytest.raises(ebcage.ParameterError, match="slabs"):
        FreeSliceGraph(scene, [0.0, 1.0, 0.5, 2 * math.pi], 1e-4)
    with pytest.raises(ebcage.ParameterError, match="planner"):
        escape_path(scene, CUP_POSE, planner="slice")
