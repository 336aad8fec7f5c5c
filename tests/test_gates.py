"""Gates the part barely fits (issue 24 item 4): ``analyze`` brackets u* within 15 % where the
part passes a gate 1 % wider than it.  The lower bound's decisive slabs point the slices' route
at the gate's critical angle (an alignment angle), where fine zones of slabs and a clearance
scaled to the part's thickness let it through; every upper bound is a path certified again
here, independently (tests/_certify.py), and every lower bound stays below it and below the
closed forms.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import ebcage
from ebcage.escape.slice_route import GATE_FINE, gate_centres, gate_edges
from ebcage.geometry import rectangle
from ebcage.scene import Potential, Scene
from ebcage.slices import part_thickness

sys.path.insert(0, str(Path(__file__).parent))
import _scenes_quality as Q  # noqa: E402
from _certify import assert_certified, beyond  # noqa: E402

SAMPLES = 5_000


def _turn(a):
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


def sliver_tunnel(angle_deg=30.0, length=0.06, width=0.002, ratio=0.01, depth=0.05):
    """A 60 x 2 mm bar at the bottom of a straight tunnel 1 % wider than it (10 um a side),
    inclined ``angle_deg`` from the vertical, gravity: its rest pose and an explicit escape path
    (slide out along the axis until its lower end clears the mouth, then away down the mouth's
    face).
    """
    g = 0.5 * width * (1 + ratio)
    R = _turn(np.radians(angle_deg))
    blocks = [rectangle(-0.03, -depth - 0.01, -g, 0.0), rectangle(g, -depth - 0.01, 0.03, 0.0),
              rectangle(-g, -depth - 0.01, g, -depth)]
    scene = Scene(polygon=rectangle(-width / 2, -length / 2, width / 2, length / 2) @ R.T,
                  gripper=tuple(b @ R.T for b in blocks), potential=Potential("gravity"), name="sliver-tunnel")
    along = np.linspace(-depth + length / 2 + 1e-6, length / 2 + 1e-4, 400)     # in the tunnel's frame
    out = np.array([[x, length / 2 + 1e-4] for x in np.linspace(0.0, -0.2, 400)[1:]])   # the face slopes down to -x
    frame = np.vstack([np.column_stack([np.zeros_like(along), along]), out])
    path = np.column_stack([frame @ R.T, np.zeros(len(frame))])
    return scene, path


def _bracket(scene, pose, reference_lower=None, reference_upper=None):
    a = ebcage.analyze(scene, pose, samples=SAMPLES, seed=0, time_limit=None)
    assert a.upper is not None, "no certified escape path"
    # certified again, independently; deeper bisection than the default: the routes keep a
    # clearance of t / 1000 (1 um for the needle) from the gates' walls
    esc = a.escape
    assert np.array_equal(esc.path[0], np.asarray(pose, float)) and beyond(scene, esc.path[-1])
    P = scene.potential_at(esc.path)
    assert a.upper == pytest.approx(max(0.0, P.max() - P[0]), abs=1e-12)
    assert_certified(scene, esc.path, depth=24)
    assert a.lower <= a.upper
    assert a.upper <= 1.15 * a.lower, (a.lower, a.upper)    # within 15 %
    if reference_lower is not None:
        assert reference_lower <= a.upper
    if reference_upper is not None:
        assert a.lower <= reference_upper
    return a


def test_gate_zones_sit_at_the_alignment_angle_nearest_the_focus():
    scene, _ = Q.needle_slot()
    c = gate_centres(scene, [1.54, 1.55, 4.7])               # near upright, twice, and upright the other way
    assert np.allclose(np.sort(c), [np.pi / 2, 3 * np.pi / 2])
    e = gate_edges(scene, np.linspace(0, 2 * np.pi, 181), c, [0.0])
    w = np.diff(e)
    fine = GATE_FINE * part_thickness(scene) / scene.rho
    for angle in c:                                           # a zero-width slab at each, fine ones beside
        k = np.flatnonzero((np.abs(e[:-1] - angle) < 1e-12) & (w == 0.0))
        assert len(k) == 1
        assert w[k[0] - 1] <= fine * (1 + 1e-9) and w[k[0] + 1] <= fine * (1 + 1e-9)
    assert e[0] == e[1] == 0.0 and e[-1] == 2 * np.pi and np.all(w >= 0.0)


@pytest.mark.slow
def test_analyze_brackets_the_needle_over_a_1_percent_slot():
    from _needle_path import needle_slot_path
    from test_escape_planner import slot_bar_lower_bound
    scene, _ = Q.needle_slot()
    rest = (0.0, 0.0005, 0.0)
    path = needle_slot_path()
    assert_certified(scene, path)
    p = scene.potential_at(path)
    closed = slot_bar_lower_bound(scene, rest, length=0.1, width=0.001, slot=0.00102)   # <= u*
    a = _bracket(scene, rest, reference_lower=closed, reference_upper=float(p.max() - p[0]))
    assert a.escape.path[-1][1] < -0.01                      # out through the floor: the only exit
    assert a.escape.method.startswith("slices(")


def test_analyze_brackets_a_bar_in_a_sliver_tunnel():
    scene, path = sliver_tunnel()
    assert_certified(scene, path)                            # the explicit path, independently
    p = scene.potential_at(path)
    a = _bracket(scene, path[0], reference_upper=float(p.max() - p[0]))
    assert a.upper <= float(p.max() - p[0]) * 1.01


@pytest.mark.slow
def test_analyze_brackets_a_key_in_a_1_percent_keyhole():
    # the T of the quality scenes with its stem in a slot 1 % wider than it (50 um a side), at 45 degrees
    scene, level = Q.t_rotated_slot(45.0, clearance=0.00005)
    rest = np.zeros(3)
    reference = level(rest) - float(scene.potential_at(rest))   # the straight path out along the slot
    _bracket(scene, rest, reference_upper=reference)


def c_ring(radius=0.05, thick=0.01, length=0.04, width=0.008, ratio=0.01):
    """A 40 x 8 mm bar lying inside a ring (64-gon arcs) whose top has a gap 1 % wider than the
    bar, gravity: it must stand up and rise out through the gap."""
    import shapely
    g = 0.5 * width * (1 + ratio)
    ring = shapely.Point(0, 0).buffer(radius + thick, 64).difference(shapely.Point(0, 0).buffer(radius, 64))
    c = shapely.orient_polygons(ring.difference(shapely.box(-g, 0.0, g, 1.0)))
    grip = tuple(np.asarray(p.exterior.coords)[:-1] for p in shapely.get_parts(c))
    scene = Scene(polygon=rectangle(-length / 2, 0.0, length / 2, width), gripper=grip,
                  potential=Potential("gravity"), name="c-ring")
    return scene, np.array([0.0, -np.sqrt(radius ** 2 - (length / 2) ** 2) + width / 2 + 1e-5, 0.0])


@pytest.mark.slow
def test_analyze_brackets_a_bar_in_a_c_ring_with_a_1_percent_gap():
    scene, rest = c_ring()
    a = _bracket(scene, rest)
    # out through the gap only: until its lower end leaves it the bar stands within a degree of
    # upright, its centroid 20 mm above that end, which must reach the ring's outer circle at
    # the gap's edges (y = 0.0598): the bound is near m g (0.0598 + 0.0199 - y_rest)
    assert a.lower >= 0.9 * scene.mass * 9.81 * (0.0598 + 0.0199 - rest[1])


def test_escape_path_finds_the_gate_by_itself():
    """Without a focus from ``analyze`` (as ``add_upper_bounds``, the report, the anytime loop and
    the studio call it), the route reads the decisive angles off the slices' lower bound: the
    needle leaves through its 1 % floor slot; without gate zones no route is found at all."""
    from ebcage.escape import escape_path
    from ebcage.escape.slice_route import decisive_angles
    scene, _ = Q.needle_slot()
    rest = (0.0, 0.0005, 0.0)
    angles = decisive_angles(scene, rest)
    assert len(angles) and np.all(np.abs(np.sin(angles)) > 0.99)     # the needle upright, in the slot
    plain = escape_path(scene, rest, time_limit=None, planner="slices", focus=None)
    auto = escape_path(scene, rest, time_limit=None, planner="slices")
    assert not plain.found
    assert auto.found and auto.path[-1][1] < -0.01                   # out through the floor
    assert_certified(scene, auto.path, depth=24)
    p = scene.potential_at(auto.path)
    assert auto.upper == pytest.approx(float(p.max() - p[0]), abs=1e-12)
    assert 0.475 <= auto.upper <= 1.02 * 0.486                       # u* in [0.475, 0.486] J
    with pytest.raises(ebcage.errors.ParameterError, match="focus"):
        escape_path(scene, rest, time_limit=None, planner="slices", focus="everywhere")
