"""OMPL-planned escape paths (issue 12 item 5): certified upper bounds through narrow exits.

Every path returned is re-certified here independently of ebcage's kernels (tests/_certify.py).
"""
from __future__ import annotations

import math
import sys

import numpy as np
import pytest

import ebcage
from ebcage.errors import EbcageError
from ebcage.escape import escape_path
from ebcage.escape.planner import narrow_gaps, plan_escape

sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
import _scenes_quality as Q  # noqa: E402
from _certify import check_escape  # noqa: E402

CUP_POSE = (0.0, 0.05 * np.cos(np.pi / 32), 0.0)


def test_cup_planned_bound_brackets_the_exact_escape_energy():
    scene = ebcage.library.scenes.load("cup")
    u_star = 9.81 * scene.mass * 0.06  # the disk must rise over the walls (exact)
    # a count budget (roadmap milestones per level), no clock: the same result on any machine
    res = plan_escape(scene, CUP_POSE, time_limit=None, seed=1, iterations=256)
    assert res.method == "ompl(PRM, level bisection)"
    assert u_star <= res.upper <= 1.1 * u_star
    assert res.levels[0][1] and all(E >= u_star or not found for E, found, _ in res.levels)
    check_escape(scene, CUP_POSE, res)


def test_cup_has_no_narrow_gaps_and_the_slot_bar_has_its_slot():
    assert narrow_gaps(ebcage.library.scenes.load("cup")) == []
    scene, _ = Q.slot_bar()
    gaps = [g for g in narrow_gaps(scene) if g.width < 0.011]
    assert len(gaps) == 1 and gaps[0].width == pytest.approx(0.0106)
    assert np.allclose(gaps[0].mid, [0.0, -0.005], atol=0.0051) and abs(gaps[0].normal[0]) == pytest.approx(1.0)
    # the bar fits only standing (its 0.01 side across the 0.0106 slot)
    assert np.all(np.abs(np.abs(np.sin(gaps[0].angles)) - 1.0) < 1e-3)


def test_missing_ompl_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "ompl", None)
    scene = ebcage.library.scenes.load("cup")
    with pytest.raises(EbcageError, match=r"pip install 'ebcage\[planning\]'"):
        plan_escape(scene, CUP_POSE, time_limit=1.0)
    with pytest.raises(EbcageError, match=r"ebcage\[planning\]"):
        escape_path(scene, CUP_POSE, time_limit=1.0, planner="ompl")
    res = escape_path(scene, CUP_POSE)  # "auto" goes on with the slices and lattices alone
    assert res.found and res.method.startswith("slices")
    res = escape_path(scene, CUP_POSE, planner="lattice")
    assert res.found and res.method.startswith("lattice")


def test_bad_arguments_are_parameter_errors():
    scene = ebcage.library.scenes.load("cup")
    with pytest.raises(EbcageError, match="planner"):
        escape_path(scene, CUP_POSE, planner="rrt")
    with pytest.raises(EbcageError, match="collision"):
        plan_escape(scene, (0.0, 0.0, 0.0))


def slot_bar_lower_bound(scene, rest, length=0.08, width=0.01, slot=0.0106):
    """A closed-form lower bound on the slot-bar's escape energy from its resting pose.

    The box is closed but for the floor's slot (width s, top face y = 0), so the bar's centroid
    must at some time first reach y = 0; it is then in the slot's mouth, and the line y = 0
    cuts the bar (length L, width w) in a chord of length at most s.  A chord through both
    long sides has length w / cos(phi), phi the bar's angle from the vertical, so then
    phi <= phi* = acos(w / s).  The bar starts flat (phi = 90 deg), so before that time phi
    passes every value in (phi*, 90 deg].  While phi > phi* the line y = 0 can cut the bar only
    across a corner (an end face and a long side): a corner at depth d below y = 0 makes a
    chord d tan(phi) + d / tan(phi) <= s, so d <= (s / 2) sin(2 phi), and the centroid is
    (L/2) cos(phi) + (w/2) sin(phi) above that corner.  So the centroid rises to at least
    f(phi) = (L/2) cos(phi) + (w/2) sin(phi) - (s/2) sin(2 phi) for every phi in (phi*, 90 deg],
    hence to at least f(phi*) (f is continuous).
    """
    phi = math.acos(width / slot)
    y_min = 0.5 * length * math.cos(phi) + 0.5 * width * math.sin(phi) - 0.5 * slot * math.sin(2.0 * phi)
    return scene.gradient()[1] * (y_min - rest[1])


@pytest.mark.slow
def test_slot_bar_escapes_through_the_slot():
    scene, _ = Q.slot_bar()
    rest = (0.0, 0.005, 0.0)  # lying on the floor over the slot
    res = escape_path(scene, rest, time_limit=None, planner="ompl", iterations=4096)
    assert res.method.startswith("ompl(PRM+gaps"), res.method
    check_escape(scene, rest, res)
    lower = slot_bar_lower_bound(scene, rest)
    assert 0.3 < lower <= res.upper
    assert res.path[-1][1] < -0.01  # out through the floor: the slot is the only exit


@pytest.mark.slow
def test_planner_alone_follows_a_45_degree_channel():
    from test_escape_narrow import _channel_scene  # a bar in a channel 0.6 mm wider, at 45 degrees
    scene, pose, u_star = _channel_scene()
    res = escape_path(scene, pose, time_limit=None, planner="ompl", iterations=1024)
    assert res.method == "ompl(PRM+gaps, level bisection)"
    check_escape(scene, pose, res)
    # the centroid rises by at least the channel's length minus half the bar (sin 45)
    assert 9.81 * (0.12 - 0.03) * math.sin(math.pi / 4) <= res.upper <= 1.15 * u_star


@pytest.mark.slow
def test_v_nested_escapes_up_and_out_of_the_v():
    scene, _ = Q.v_nested()
    result = ebcage.synthesize(scene, samples=20_000, seed=0)
    cage = result.cages[0]
    res = escape_path(scene, cage.pose, time_limit=None, iterations=256)
    assert res.found, res
    check_escape(scene, cage.pose, res)
    assert res.upper >= cage.energy  # the certified lower bound
    assert res.path[:, 1].max() > 0.15 * math.cos(math.radians(35.0))  # over an arm's top
