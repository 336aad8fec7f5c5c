"""Polygons with holes: validation, area and centroid, exact convex tilings, collisions, depth
bounds, the JSON shape, plotting, and classic hole cages (a washer on a pin, a ring finger)."""

import numpy as np
import pytest
import shapely

import ebcage
from ebcage.errors import GeometryError, SceneError
from ebcage.geometry import (
    area_centroid_with_holes,
    area_with_holes,
    convex_pieces_with_holes,
    depth_pieces,
    rectangle,
    regular_polygon,
    signed_area,
    transform_polygon,
    validate_polygon_with_holes,
)
from ebcage.scene import Scene

SQUARE = rectangle(-2, -2, 2, 2)
L_SHAPE = np.array([[0, 0], [8, 0], [8, 3], [3, 3], [3, 8], [0, 8]], float)
SHAPES = {
    "square, one hole": (SQUARE, [rectangle(-1, -1, 1, 1)]),
    "square, three holes": (SQUARE, [rectangle(-1.5, -1.5, -0.5, -0.5), rectangle(0.5, 0.5, 1.5, 1.5),
                                     regular_polygon(7, 0.4, (0.8, -1.0))]),
    "washer 32/16": (regular_polygon(32, 3.0), [regular_polygon(16, 1.2, phase=0.1)]),
    "L with a slot": (L_SHAPE, [rectangle(1, 1, 2, 6)]),
    "star with a hole": (np.array([[np.cos(a) * r, np.sin(a) * r] for a, r in
                                   zip(np.linspace(0, 2 * np.pi, 12, endpoint=False), [3, 1.6] * 6)]),
                         [regular_polygon(5, 0.7, (0.2, 0.1))]),
}


def _region(shell, holes):
    return shapely.Polygon(shell, holes)


def test_validation_normalises_and_refuses_bad_holes():
    shell, holes = validate_polygon_with_holes(SQUARE[::-1], [rectangle(-1, -1, 1, 1)[::-1]])
    assert signed_area(shell) > 0 and signed_area(holes[0]) > 0
    with pytest.raises(GeometryError, match="not strictly inside"):
        validate_polygon_with_holes(SQUARE, [rectangle(1, 1, 3, 3)])
    with pytest.raises(GeometryError, match="not strictly inside"):  # touching the shell
        validate_polygon_with_holes(SQUARE, [rectangle(0, 0, 2, 1)])
    with pytest.raises(GeometryError, match="overlap or touch"):
        validate_polygon_with_holes(SQUARE, [rectangle(-1, -1, 0.5, 0.5), rectangle(0, 0, 1, 1)])
    with pytest.raises(GeometryError, match="overlap or touch"):
        validate_polygon_with_holes(SQUARE, [rectangle(-1, -1, 0, 0), rectangle(0, 0, 1, 1)])
    with pytest.raises(GeometryError, match="self-intersecting"):
        validate_polygon_with_holes(SQUARE, [[[-1, -1], [1, 1], [1, -1], [-1, 1]]])


@pytest.mark.parametrize("name", list(SHAPES))
def test_area_and_centroid_match_shapely(name):
    shell, holes = validate_polygon_with_holes(*SHAPES[name])
    ref = _region(shell, holes)
    assert area_with_holes(shell, holes) == pytest.approx(ref.area, rel=1e-12)
    np.testing.assert_allclose(area_centroid_with_holes(shell, holes), ref.centroid.coords[0], atol=1e-12)


@pytest.mark.parametrize("name", list(SHAPES))
def test_convex_pieces_tile_the_region_exactly(name):
    shell, holes = validate_polygon_with_holes(*SHAPES[name])
    pieces = convex_pieces_with_holes(shell, holes)
    ref = _region(shell, holes)
    polys = [shapely.Polygon(p) for p in pieces]
    for p in pieces:  # convex, counter-clockwise
        e = np.roll(p, -1, axis=0) - p
        assert np.all(e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0] >= 0)
    assert sum(p.area for p in polys) == pytest.approx(ref.area, rel=1e-12)  # no overlap ...
    union = shapely.union_all(polys)
    assert union.symmetric_difference(ref).area <= 1e-12 * ref.area        # ... and no gap
    assert len(pieces) < len(shell) + sum(len(h) for h in holes)           # merged, not triangles


@pytest.mark.parametrize("name", list(SHAPES))
def test_depth_pieces_stay_inside_the_region(name):
    shell, holes = validate_polygon_with_holes(*SHAPES[name])
    ref = _region(shell, holes).buffer(1e-12)
    for p in depth_pieces(shell, convex_pieces_with_holes(shell, holes), holes):
        assert ref.covers(shapely.Polygon(p))


def _holed_scene():
    """A slotted L (part) near a ring-shaped finger (a gripper polygon with a hole) and a bar."""
    part = (L_SHAPE * 0.01, [rectangle(0.01, 0.01, 0.02, 0.06)])
    ring = (regular_polygon(24, 0.05, (0.1, 0.0)), [regular_polygon(12, 0.03, (0.1, 0.0))])
    return Scene(polygon=part[0], holes=part[1], gripper=(ring[0], rectangle(-0.1, -0.08, 0.2, -0.06)),
                 gripper_holes=(ring[1], ()), name="holes")


def test_scene_centroid_and_json_round_trip():
    s = _holed_scene()
    ref = _region(s.polygon, s.holes)
    np.testing.assert_allclose(s.centroid, ref.centroid.coords[0], atol=1e-15)
    d = s.to_dict()
    assert d["object"]["holes"] and isinstance(d["gripper"]["polygons"][0], dict)
    assert isinstance(d["gripper"]["polygons"][1], list)  # a plain vertex list as before
    s2 = Scene.from_dict(d)
    assert len(s2.holes) == 1 and len(s2.gripper_holes[0]) == 1 and s2.gripper_holes[1] == ()
    np.testing.assert_array_equal(s2.polygon, s.polygon)
    with pytest.raises(SceneError, match="holes"):
        Scene.from_dict({**d, "object": {"polygon": d["object"]["polygon"], "holes": 3}})


def _exact_overlap(s, q):
    part = _region(s.object_at(q), s.holes_at(q))
    grip = shapely.union_all([_region(g, h) for g, h in zip(s.gripper, s.gripper_holes)])
    return part.intersection(grip).area


def test_collisions_and_depth_against_shapely(rng):
    s = _holed_scene()
    c = s.gripper_center
    q = np.column_stack([c[0] + rng.uniform(-0.15, 0.15, 400), c[1] + rng.uniform(-0.15, 0.15, 400),
                         rng.uniform(0, 2 * np.pi, 400)])
    free = s.collision_free(q)
    depth = s.penetration_depth(q)
    checked = 0
    for qi, fi, di in zip(q, free, depth):
        area = _exact_overlap(s, qi)
        if 1e-14 < area < 1e-9:
            continue  # grazing: below what the float test decides
        assert fi == (area <= 1e-14)
        assert (di > 0) == (not fi)
        if di > 0:  # any translation shorter than the depth keeps an overlap
            for a in rng.uniform(0, 2 * np.pi, 4):
                moved = qi + np.array([0.98 * di * np.cos(a), 0.98 * di * np.sin(a), 0.0])
                assert _exact_overlap(s, moved) > 0
        checked += 1
    assert checked > 350 and 0 < free.sum() < len(free)


def test_pose_inside_a_hole_is_free():
    # a small square inside the ring finger's hole: free, though inside the ring's shell
    s = Scene(polygon=rectangle(-0.005, -0.005, 0.005, 0.005), gripper=(regular_polygon(24, 0.05),),
              gripper_holes=((regular_polygon(12, 0.03),),))
    assert s.collision_free(np.array([[0.0, 0.0, 0.3]]))[0]
    assert not s.collision_free(np.array([[0.04, 0.0, 0.0]]))[0]


@pytest.mark.slow
def test_washer_on_a_pin_is_a_complete_cage():
    outer, inner, pin = regular_polygon(32, 0.03), regular_polygon(32, 0.012), regular_polygon(16, 0.006)
    s = Scene(polygon=outer, holes=[inner], gripper=(pin,), name="washer on a pin")
    res = ebcage.synthesize(s, samples=60_000, seed=0)
    assert res.cages and res.cages[0].complete
    q = res.cages[0].pose
    hole = shapely.Polygon(transform_polygon(s.local_holes[0], q))
    assert hole.contains(shapely.Polygon(pin))  # the pin passes through the hole
    # without the hole the same part is never caged by one pin
    solid = Scene(polygon=outer, gripper=(pin,))
    assert not ebcage.synthesize(solid, samples=3_000, seed=0).cages


@pytest.mark.slow
def test_part_inside_a_ring_finger_is_a_complete_cage():
    s = Scene(polygon=regular_polygon(3, 0.012), gripper=(regular_polygon(24, 0.05),),
              gripper_holes=((regular_polygon(24, 0.03),),), name="triangle in a ring")
    res = ebcage.synthesize(s, samples=40_000, seed=0)
    assert res.cages and res.cages[0].complete
    assert np.hypot(*res.cages[0].pose[:2]) < 0.03


def test_plot_draws_holes_as_holes(tmp_path):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from ebcage.plotting.scene import region_patch
    fig = Figure(figsize=(2, 2), dpi=50)
    FigureCanvasAgg(fig)
    ax = fig.add_axes([0, 0, 1, 1])
    ax.set_xlim(-2, 2)
    ax.set_ylim(-2, 2)
    ax.axis("off")
    ax.add_patch(region_patch(SQUARE, [rectangle(-1, -1, 1, 1)], facecolor="k", edgecolor="none"))
    fig.canvas.draw()
    pixels = np.asarray(fig.canvas.buffer_rgba())
    assert pixels[50, 50, :3].min() == 255 and pixels[10, 10, :3].max() == 0  # hole empty, ring filled
    out = tmp_path / "holes.png"
    _holed_scene().plot(out)
    assert out.stat().st_size > 5000
