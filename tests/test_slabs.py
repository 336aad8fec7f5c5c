"""Slabs where they matter (issue 24 item 4): a count of slabs is placed by the part's reach over
its thickness (ebcage.slices.slab_plan).  A compact part keeps the equal slabs (same cost, same
bounds); a long thin one gets fine slabs at the angles where its edges lie parallel to the
gripper's, so that its first pass is already near u*.  Every bound stays below independent
references: a closed form, an explicit path certified by tests/_certify.py, certified routes.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

import ebcage
from ebcage.geometry import rectangle
from ebcage.scene import Potential, Scene
from ebcage.slices import SliceGraph, fine_width, part_thickness, slab_plan

sys.path.insert(0, str(Path(__file__).parent))
import _scenes_quality as Q  # noqa: E402
from _certify import assert_certified  # noqa: E402
from _needle_path import needle_slot_path  # noqa: E402

REST = np.array([0.0, 0.0005, 0.0])      # the needle lying on the floor over the slot


def _equal(k):
    return np.linspace(0.0, 2.0 * math.pi, k + 1)


def _needle_closed_form(scene):
    from test_escape_planner import slot_bar_lower_bound  # a closed-form lower bound on u*
    return slot_bar_lower_bound(scene, REST, length=0.1, width=0.001, slot=0.00102)


@pytest.mark.parametrize("name", ["cup", "comb", "slot-bar", "t-slot", "fingers-palm", "v-nested", "tight-box"])
def test_compact_parts_keep_the_equal_slabs(name):
    scene, _ = Q.BUILDERS[name]()
    assert fine_width(scene) >= 2.0 * math.pi / 90 / 1.5
    assert np.array_equal(slab_plan(scene, 90), _equal(90))


def test_the_demo_cup_costs_what_it_did():
    cup = ebcage.library.scenes.load("cup")
    g = SliceGraph(cup, 90)
    assert g.slabs == 90 and np.array_equal(g.edges, _equal(90))


def test_thickness_and_fine_width_of_a_needle():
    scene, _ = Q.needle_slot()
    assert part_thickness(scene) == pytest.approx(0.001, rel=2e-3)
    assert fine_width(scene) == pytest.approx(0.5 * 0.001 / scene.rho, rel=2e-3)


def test_a_needles_slabs_are_fine_where_its_edges_lie_parallel_to_the_gripper():
    scene, _ = Q.needle_slot()
    e = slab_plan(scene, 90)
    w = np.diff(e)
    assert e[0] == 0.0 and e[-1] == 2.0 * math.pi and np.all(w > 0)
    fine = fine_width(scene)
    for angle in (0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi):   # flat on the floor, upright in the slot
        k = int(np.argmin(np.abs(e - angle)))
        assert abs(e[k] - angle) < 1e-9
        assert w[k % len(w)] <= fine * (1 + 1e-9) and w[k - 1] <= fine * (1 + 1e-9)
    assert w.max() <= 2.0 * math.pi / 90 * (1 + 1e-12)   # never coarser than the equal slabs
    # widening geometrically: a few dozen slabs more, not the 628 of fine equal slabs
    assert len(w) <= 1.3 * 90 < 2.0 * math.pi / fine


def test_the_needles_first_pass_rises_at_a_similar_slab_count():
    scene, _ = Q.needle_slot()
    closed = _needle_closed_form(scene)                     # 0.475 J <= u*
    equal = SliceGraph(scene, _equal(90), _cache={})
    planned = SliceGraph(scene, 90, _cache={})
    u_equal = equal.lower_bound(REST[None])[0]
    u_planned = planned.lower_bound(REST[None])[0]
    assert u_equal < 0.2 * closed                           # 0.070 J: short rhombi for cores
    assert u_planned >= 0.8 * closed and planned.slabs <= 1.3 * equal.slabs
    # two rounds of splitting where the escape is decided, as the synthesis does
    r_equal, r_planned = equal.refined_for(REST[None], 2), planned.refined_for(REST[None], 2)
    assert r_planned.lower_bound(REST[None])[0] >= 0.99 * closed > r_equal.lower_bound(REST[None])[0]
    assert r_planned.slabs <= 1.3 * r_equal.slabs


def test_the_synthesis_reports_the_needle_near_its_closed_form():
    scene, _ = Q.needle_slot()
    res = ebcage.synthesize(scene, samples=5_000, seed=0)
    assert res.stats["slabs"] <= 1.3 * 116                  # first pass and its splits
    best = res.cages[0]
    assert abs(math.sin(best.pose[2])) < 1e-9 and best.pose[1] < 0.0006
    assert best.energy >= 0.99 * _needle_closed_form(scene)


@pytest.mark.slow
def test_the_needles_bounds_stay_below_an_independently_certified_path():
    scene, _ = Q.needle_slot()
    path = needle_slot_path()
    assert_certified(scene, path)                            # shapely distances, dense exact checks
    p = scene.potential_at(path)
    upper = float(p.max() - p[0])                            # 0.4856 J >= u*
    g = SliceGraph(scene, 90, _cache={})
    for graph in (g, g.refined_for(REST[None], 4)):
        assert graph.lower_bound(REST[None])[0] <= upper
    best = ebcage.synthesize(scene, samples=5_000, seed=0).cages[0]
    assert best.energy <= upper + scene.potential_at(path[0]) - scene.potential_at(np.asarray(best.pose))


def _thin_scene(seed):
    """A random thin bar (10 to 60 times longer than wide) in a random box with a floor slot a
    little wider than the bar, under gravity or a push.
    """
    rng = np.random.default_rng(seed)
    width = rng.uniform(0.001, 0.003)
    length = width * rng.uniform(10.0, 60.0)
    slot = width * rng.uniform(1.05, 1.6) / 2
    half, tall, t = length * rng.uniform(0.6, 0.9), length * rng.uniform(0.7, 1.2), 0.01
    grip = (rectangle(-half - t, -t, -slot, 0.0), rectangle(slot, -t, half + t, 0.0),
            rectangle(-half - t, 0.0, -half, tall), rectangle(half, 0.0, half + t, rng.uniform(0.3, 1.0) * tall),
            rectangle(-half - t, tall, half + t, tall + t))
    pot = Potential("gravity") if seed % 2 else Potential("push", direction=(rng.normal(0.0, 0.3), 1.0))
    bar = rectangle(-length / 2, 0.0, length / 2, width)
    return Scene(polygon=bar, gripper=grip, potential=pot,
                 name=f"thin-{seed}")


def _caged_thin_poses(scene, rng, n=3000):
    pts = np.concatenate(scene.gripper)
    lo, hi = pts.min(0), pts.max(0)
    q = np.column_stack([rng.uniform(lo[0], hi[0], n), rng.uniform(0.0, hi[1], n), rng.uniform(0, 2 * np.pi, n)])
    return q[scene.collision_free(q)]


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(4))
def test_thin_parts_bounds_stay_below_certified_routes(seed):
    # the most caged poses of the planned slabs' graph (first pass and refined) against the
    # route along the free slices, certified again independently (shapely)
    from ebcage.escape import escape_path
    scene = _thin_scene(seed)
    assert fine_width(scene) < 2.0 * math.pi / 60          # the plan's fine slabs are in use
    g = SliceGraph(scene, 60)
    assert g.slabs > 60
    q = _caged_thin_poses(scene, np.random.default_rng(50 + seed))
    u = g.lower_bound(q)
    checked = 0
    for i in np.argsort(-u)[:4]:
        if not np.isfinite(u[i]) or u[i] <= 0:
            continue
        esc = escape_path(scene, q[i], time_limit=None, planner="lattice")
        if not esc.found:
            continue
        assert_certified(scene, esc.path)
        u2 = g.refined_for(q[i][None], 2).lower_bound(q[i][None])[0]
        assert u[i] <= esc.upper + 1e-12 and u2 <= esc.upper + 1e-12, (seed, q[i], u[i], u2, esc.upper)
        checked += 1
    assert checked >= 1
