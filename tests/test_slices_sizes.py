"""Real polygon sizes (issue 24 item 2): beyond 400 part vertices or 1,000 pairs of convex pieces
the lower-bound slices use inner approximations (checked with GEOS's exact ``covers``) instead
of being skipped; a part inside the real one only adds free space, so the bounds stay sound."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from ebcage import _core
from ebcage.scene import Potential, Scene
from ebcage.slices import FreeSliceGraph, SliceGraph
from ebcage.slices._cores import inner_polygon, vertex_count
from ebcage.slices._graph import slice_shapes

W, H, T = 0.07, 0.06, 0.02


def star(n: int, r: float = 0.05, amp: float = 0.002, lobes: int = 40) -> np.ndarray:
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    rr = r - amp * (0.5 + 0.5 * np.cos(lobes * t))
    return np.column_stack([rr * np.cos(t), rr * np.sin(t)])


def wavy_cup(per_face: int) -> tuple:
    """A U cup of three polygons whose inner faces carry ``per_face`` small inward bumps (0.2 mm):
    the wall tops stay at H, so the disk-like part's u* keeps the cup's closed-form bracket."""
    y = np.linspace(0.0, H, per_face)
    bump = 0.0002 * (0.5 + 0.5 * np.sin(np.arange(per_face) * 2.1))
    left = np.vstack([[[-W - T, 0.0]], np.column_stack([-W + bump, y])[:: 1], [[-W - T, H]]])
    right = np.vstack([[[W + T, H]], np.column_stack([W - bump, y])[::-1], [[W + T, 0.0]]])
    floor = np.array([[-W - T, -T], [W + T, -T], [W + T, 0.0], [-W - T, 0.0]])
    return floor, left[::-1], right[::-1]


def big_scene(part_vertices: int = 2000, per_face: int = 248) -> Scene:
    p = star(part_vertices)
    r_out = float(np.hypot(*p.T).max())
    return Scene(polygon=p + [0.0, r_out + 1e-4], gripper=wavy_cup(per_face), potential=Potential("gravity"))


def test_inner_polygon_lies_inside_and_meets_its_budget():
    poly = shapely.Polygon(star(2000), [star(300, r=0.01, amp=0.001, lobes=7)[::-1]])
    inner = inner_polygon(poly, 160)
    assert inner is not None and vertex_count(inner) <= 160 and poly.covers(inner)
    assert inner.area > 0.95 * poly.area
    assert inner_polygon(shapely.box(0, 0, 1, 1), 160).equals(shapely.box(0, 0, 1, 1))   # small: unchanged


@pytest.mark.slow
def test_a_2000_vertex_part_against_a_500_vertex_gripper_keeps_sound_slices():
    s = big_scene()
    assert len(s.polygon) == 2000 and sum(len(g) for g in s.gripper) >= 500
    assert SliceGraph.too_large(s) is None                       # no longer skipped
    assert FreeSliceGraph.too_large(s) is not None                # routes keep the true polygons
    shapes = slice_shapes(s)
    assert "part 2000 ->" in shapes.simplified
    part = shapely.Polygon(s.local_polygon)
    assert part.covers(shapes.part)
    g = SliceGraph(s)
    rest = np.array([[0.0, s.centroid[1], 0.0]])
    r = np.hypot(*s.local_polygon.T)
    mg = 9.81 * s.mass
    lower, upper = mg * (H + r.min() - rest[0, 1]), mg * (H + r.max() - rest[0, 1])   # u* in between
    u = g.lower_bound(rest)[0]
    assert 0.9 * lower <= u <= upper
    rng = np.random.default_rng(0)
    q = np.column_stack([rng.uniform(-W, W, 3000), rng.uniform(0.0, 0.12, 3000), rng.uniform(0, 2 * np.pi, 3000)])
    q = q[s.collision_free(q)]
    # clear of the bumps: from such a pose the straight rise until the whole part clears the
    # walls, then out sideways, is free
    x = np.array([s.object_at(p)[:, 0] for p in q])
    q = q[(x.min(axis=1) > -W + 0.0003) & (x.max(axis=1) < W - 0.0003)]
    assert len(q) > 100
    bound = g.lower_bound(q)
    assert np.all(bound <= mg * np.maximum(0.0, H + r.max() - q[:, 1]) + 1e-12)


def test_the_slices_exact_test_on_a_part_they_simplify_is_the_tilings_answer():
    # a part the slices simplify: its candidate poses are tested on the real part, from its
    # boundaries (fast on a many-vertex part), with the answers of its convex tilings
    s = big_scene(part_vertices=600, per_face=40)
    g = SliceGraph(s, 4)
    assert g.simplified is not None
    rng = np.random.default_rng(1)
    q = np.column_stack([rng.uniform(-W, W, 3000), rng.uniform(0.0, 0.12, 3000), rng.uniform(0, 2 * np.pi, 3000)])
    free = g._collision_free(q)
    assert np.array_equal(free, _core.overlapping(*s._packed, q, 0) == 0)
    assert 100 < np.count_nonzero(free) < len(q)
