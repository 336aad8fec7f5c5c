"""Escape paths through exits the axis-aligned lattice cannot follow: exact contact with two
walls, and a channel rotated 45 degrees barely wider than the part (issue 12, item 5).
Every path found is checked independently with shapely, and brackets an analytic u*."""

import math

import numpy as np
import shapely

from ebcage.escape import escape_path, lattice_angles
from ebcage.geometry import rectangle
from ebcage.library.scenes import u_cup
from ebcage.scene import Potential, Scene


def _assert_free(scene, path, per_segment=40):
    tol = 1e-12 * shapely.Polygon(scene.polygon).area
    grip = shapely.MultiPolygon([shapely.Polygon(g) for g in scene.gripper])
    for q1, q2 in zip(path[:-1], path[1:]):
        for t in np.linspace(0.0, 1.0, per_segment):
            part = shapely.Polygon(scene.object_at(q1 + t * (q2 - q1)))
            assert part.intersection(grip).area <= tol, (q1, q2, t)


def test_square_touching_floor_and_both_walls_escapes_upwards():
    # a square exactly as wide as the cup: it touches the floor and both walls
    w, H = 0.02, 0.05
    scene = Scene(polygon=rectangle(-w, -w, w, w), gripper=tuple(u_cup(w, H, 0.01)),
                  potential=Potential("gravity"), mass=1.0)
    pose = (0.0, w, 0.0)
    res = escape_path(scene, pose, time_limit=None, iterations=256)
    assert res.found, res
    u_star = 9.81 * H  # lift the square by the wall height, then slide off the wall top
    assert u_star - 1e-9 <= res.upper <= 1.1 * u_star
    _assert_free(scene, res.path)


def _rotated(poly, angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.asarray(poly) @ np.array([[c, s], [-s, c]])


def _channel_scene(clearance=0.0006, angle=math.pi / 4):
    """A bar in a closed-bottom channel along ``angle``, 0.6 mm wider than the bar."""
    bar_l, bar_w, length, t = 0.06, 0.01, 0.12, 0.01
    half = bar_w / 2 + clearance / 2
    walls = [rectangle(0.0, half, length, half + t), rectangle(0.0, -half - t, length, -half),
             rectangle(-t, -half - t, 0.0, half + t)]  # the two sides and the closed bottom
    grip = tuple(_rotated(p, angle) for p in walls)
    scene = Scene(polygon=rectangle(-bar_l / 2, -bar_w / 2, bar_l / 2, bar_w / 2), gripper=grip,
                  potential=Potential("gravity"), mass=1.0)
    # the bar rests against the bottom, along the channel
    c, s = math.cos(angle), math.sin(angle)
    pose = (c * bar_l / 2, s * bar_l / 2, angle)
    # it cannot turn inside, so it must slide out: its lower end has to pass the walls' end
    u_star = 9.81 * (length - 0.0) * s
    return scene, pose, u_star


def test_bar_in_a_45_degree_channel_escapes_along_it():
    scene, pose, u_star = _channel_scene()
    assert any(abs(a - math.pi / 4) < 1e-9 for a in lattice_angles(scene))
    res = escape_path(scene, pose, time_limit=None, planner="lattice")   # counts: max_nodes
    assert res.found, res
    assert "angle=45deg" in res.method
    # the centroid rises by at least the channel's length minus half the bar (sin 45)
    assert res.upper >= 9.81 * (0.12 - 0.03) * math.sin(math.pi / 4) - 1e-9
    assert res.upper <= 1.15 * u_star
    _assert_free(scene, res.path)


def test_axis_aligned_lattice_alone_misses_the_rotated_channel():
    # the reason for the rotated lattices: the staircase of an axis-aligned lattice cannot move
    # a bar through a 0.6 mm clearance at 45 degrees
    scene, pose, _ = _channel_scene()
    res = escape_path(scene, pose, angles=[0.0], refinements=0, time_limit=None, planner="lattice")  # (OMPL finds it)
    assert not res.found
