"""Geometry kernels against independent exact references (shapely)."""
import numpy as np
import pytest
import shapely

from _shapes import random_convex
from ebcage import GeometryError, _core
from ebcage.geometry import area_centroid, convex_pieces, signed_area, validate_polygon


def minkowski_depth(a, b):
    """Exact translational penetration depth: distance from 0 to the boundary of A - B."""
    diff = (a[:, None, :] - b[None, :, :]).reshape(-1, 2)
    m = shapely.MultiPoint(diff).convex_hull
    origin = shapely.Point(0, 0)
    if m.geom_type != "Polygon" or not m.contains(origin):
        return 0.0
    return m.exterior.distance(origin)


def test_depth_matches_minkowski_difference(rng):
    checked = 0
    for _ in range(400):
        a = random_convex(rng, rng.integers(3, 10))
        b = random_convex(rng, rng.integers(3, 10), center=rng.normal(size=2) * 1.5)
        ref = minkowski_depth(a, b)
        got = _core.convex_depth(np.ascontiguousarray(a), np.ascontiguousarray(b))
        assert got == pytest.approx(ref, abs=1e-9)
        checked += ref > 0
    assert checked > 50  # enough overlapping pairs were exercised


def test_depth_zero_when_separated_or_touching():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    assert _core.convex_depth(sq, sq + [1.0, 0.0]) == 0.0        # edge contact
    assert _core.convex_depth(sq, sq + [1.0, 1.0]) == 0.0        # corner contact
    assert _core.convex_depth(sq, sq + [2.5, 0.3]) == 0.0        # apart


def test_depth_exact_on_axis_aligned_rectangles(rng):
    for _ in range(100):
        w1, h1, w2, h2 = rng.uniform(0.1, 2, 4)
        dx, dy = rng.uniform(-1, 1, 2)
        a = np.array([[0, 0], [w1, 0], [w1, h1], [0, h1]])
        b = np.array([[0, 0], [w2, 0], [w2, h2], [0, h2]]) + [dx, dy]
        ox = min(w1, dx + w2) - max(0, dx)
        oy = min(h1, dy + h2) - max(0, dy)
        expect = max(0.0, min(ox, oy)) if ox > 0 and oy > 0 else 0.0
        # for rectangles the escape is along an axis: push out left/right or up/down
        if expect > 0:
            expect = min(w1 - dx, dx + w2, h1 - dy, dy + h2)
        assert _core.convex_depth(a, b) == pytest.approx(expect, abs=1e-12)


def test_pose_depth_is_max_over_piece_pairs(rng):
    from ebcage import Scene
    L = [[0, 0], [2, 0], [2, 0.5], [0.5, 0.5], [0.5, 2], [0, 2]]
    s = Scene.from_dict({"object": {"polygon": L}, "gripper": {"polygons": [
        [[-1, -1], [3, -1], [3, -0.8], [-1, -0.8]], [[2.5, 0], [3, 0], [3, 3], [2.5, 3]]]},
        "potential": {"kind": "none"}})
    poses = np.column_stack([rng.uniform(-1, 3, 300), rng.uniform(-1, 3, 300), rng.uniform(0, 6.3, 300)])
    d = s.penetration_depth(poses)
    for q, dq in zip(poses, d):
        obj = shapely.Polygon(s.object_at(q))
        hit = any(obj.intersection(shapely.Polygon(g)).area > 1e-12 for g in s.gripper)
        assert (dq > 0) == hit
        if hit:  # the max over piece pairs of their exact depths
            from ebcage.geometry import transform_polygon
            ref = max(minkowski_depth(transform_polygon(p, q), g)
                      for p in s.object_pieces for g in s.gripper_pieces)
            assert dq == pytest.approx(ref, abs=1e-9)


def test_penetration_depth_independent_of_threads(rng):
    from ebcage.library import scenes
    s = scenes.load("cup")
    q = np.column_stack([rng.uniform(-0.2, 0.2, 5000), rng.uniform(-0.1, 0.2, 5000), rng.uniform(0, 6.3, 5000)])
    assert np.array_equal(s.penetration_depth(q, threads=1), s.penetration_depth(q, threads=2))


@pytest.mark.parametrize("poly", [
    [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]],
    [[0, 0], [4, 0], [4, 4], [3, 4], [3, 1], [1, 1], [1, 4], [0, 4]],
    [[np.cos(t) * (1 + 0.5 * (k % 2)), np.sin(t) * (1 + 0.5 * (k % 2))]
     for k, t in enumerate(np.linspace(0, 2 * np.pi, 14, endpoint=False))],
])
@pytest.mark.parametrize("method", ["auto", "optimal", "greene", "hertel-mehlhorn"])
def test_partition_pieces_are_convex_and_tile(poly, method):
    p = validate_polygon(poly)
    pieces = convex_pieces(p, method)
    whole = shapely.Polygon(p)
    total = 0.0
    for piece in pieces:
        sp = shapely.Polygon(piece)
        assert signed_area(piece) > 0
        assert sp.convex_hull.area == pytest.approx(sp.area, rel=1e-12)
        total += sp.area
    assert total == pytest.approx(whole.area, rel=1e-12)
    assert shapely.union_all([shapely.Polygon(q) for q in pieces]).symmetric_difference(whole).area < 1e-12


def test_centroid_and_orientation():
    sq = [[0, 0], [0, 2], [2, 2], [2, 0]]  # clockwise
    p = validate_polygon(sq)
    assert signed_area(p) == pytest.approx(4.0)
    assert area_centroid(p) == pytest.approx([1.0, 1.0])
    L = validate_polygon([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]])
    c = shapely.Polygon(L).centroid
    assert area_centroid(L) == pytest.approx([c.x, c.y])


def test_validation_cleans_repeats_and_collinear_runs():
    p = validate_polygon([[0, 0], [1, 0], [1, 0], [2, 0], [2, 2], [0, 2], [0, 0]])
    assert len(p) == 4


@pytest.mark.parametrize("bad, message", [
    ([[0, 0], [1, 0]], "at least 3"),
    ([[0, 0], [1, 0], [2, 0]], "at least 3"),
    ([[0, 0], [1, float("nan")], [0, 1]], "finite"),
    ([[0, 0], [1, 1], [1, 0], [0, 1]], "self-intersecting"),
    ([[0, 0], [1], [0, 1]], "[x, y]"),
    ([1, 2, 3], "[x, y] pairs"),
    ("abc", "[x, y]"),
])
def test_invalid_polygons(bad, message):
    with pytest.raises(GeometryError) as e:
        validate_polygon(bad)
    assert message in str(e.value)
    assert isinstance(e.value, ValueError)


@pytest.mark.parametrize("name", ["L", "star", "hook", "random:seed=4,n=20,irregularity=0.8"])
def test_depth_bound_is_sound_for_nonconvex_parts(name, rng):
    """Every pose change with |dt| + rho |dtheta| below the depth bound stays in collision."""
    from ebcage import Scene, library
    part, _ = library.parse_part_spec(name)
    s = Scene(part, library.parse_gripper_spec("barrett"))
    grip = shapely.union_all([shapely.Polygon(g) for g in s.gripper])
    q = np.column_stack([rng.uniform(-0.12, 0.12, 4000), rng.uniform(-0.05, 0.12, 4000), rng.uniform(0, 6.3, 4000)])
    d = s.penetration_depth(q)
    hit = np.flatnonzero(d > 1e-4)[:150]
    assert len(hit) > 50
    for i in hit:
        for _ in range(4):
            u = rng.normal(size=3)
            u /= np.abs(u[:2]).sum() ** 0 * (np.hypot(u[0], u[1]) + s.rho * abs(u[2]))
            q2 = q[i] + u * d[i] * rng.uniform(0.5, 0.999)
            assert shapely.Polygon(s.object_at(q2)).intersection(grip).area > 0


def test_inscribed_convex_piece_lies_in_the_polygon(rng):
    import json
    from pathlib import Path

    from ebcage.geometry import inscribed_convex
    polys = [validate_polygon(np.column_stack([np.cos(t) * r, np.sin(t) * r]))
             for t, r in ((np.linspace(0, 2 * np.pi, 40, endpoint=False), rng.uniform(0.6, 1.0, 40))
                          for _ in range(20))]
    butter = Path(__file__).resolve().parents[2] / "shared" / "data" / "mit-push-butter.json"
    if butter.exists():
        polys.append(validate_polygon(json.loads(butter.read_text())["polygon"]))
    fractions = []
    for p in polys:
        c = inscribed_convex(p)
        if c is None:
            continue
        sp, whole = shapely.Polygon(c), shapely.Polygon(p)
        assert whole.contains(sp)
        assert sp.convex_hull.area == pytest.approx(sp.area, rel=1e-9)
        fractions.append(sp.area / whole.area)
    assert len(fractions) >= 15
    assert min(fractions) > 0.1 and np.mean(fractions) > 0.35
