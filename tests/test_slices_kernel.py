"""The slices' compiled kernels against shapely: the Minkowski sums of convex pieces
(``_core.convex_sums``, batched over slabs, with the sums inside others left out) and the
broad-phase collision tests (``_core.overlapping``, ``_core.penetration_depth``).

The lower bound stays sound only if the obstacles never cover more than the true ones: every
kept sum is checked against GEOS's hull of the same differences, every culled one against the
kept ones, and the union of the kept sums against the union of all of them, in that direction.
"""

import math

import numpy as np
import pytest
import shapely

from _shapes import random_convex
from ebcage import _core
from ebcage.geometry import pack_pieces
from ebcage.slices import SliceGraph
from ebcage.slices._graph import minkowski_sums


def _geos_sums(clouds, pieces):
    """GEOS's hull of {g_i - a_j} for every (cloud, piece) pair, cloud-major (the reference)."""
    pts = [(g[None, :, :] - a[:, None, :]).reshape(-1, 2) for a in clouds for g in pieces]
    return shapely.convex_hull(shapely.multipoints(np.concatenate(pts),
                                                   indices=np.repeat(np.arange(len(pts)), [len(p) for p in pts])))


def _random_pieces(rng, n, scale, spread):
    return [random_convex(rng, int(rng.integers(3, 9)), scale, rng.uniform(-spread, spread, 2)) for _ in range(n)]


@pytest.mark.parametrize("seed", range(6))
def test_sums_are_geos_hulls_of_the_same_differences(seed):
    rng = np.random.default_rng(seed)
    clouds = _random_pieces(rng, 7, 0.01, 0.03) + [rng.normal(size=(5, 2)) * 0.01]   # any cloud, not only convex
    pieces = _random_pieces(rng, 5, 0.02, 0.05)
    ours, group, cloud = minkowski_sums(clouds, np.zeros(len(clouds), np.int64), 1, pieces)
    ref = _geos_sums(clouds, pieces)
    assert len(ours) == len(ref) and np.all(group == 0)
    assert np.array_equal(cloud, np.repeat(np.arange(len(clouds)), len(pieces)))
    for a, b in zip(ours, ref):
        assert a.is_valid and shapely.is_ccw(a.exterior)
        # the same vertices (the rounded differences), so the same polygon exactly
        assert {tuple(v) for v in np.asarray(a.exterior.coords)} == {tuple(v) for v in np.asarray(b.exterior.coords)}


@pytest.mark.parametrize("seed", range(6))
def test_culled_sums_lie_inside_the_kept_ones_and_the_union_only_shrinks(seed):
    rng = np.random.default_rng(100 + seed)
    groups = 3
    clouds = [_random_pieces(rng, 12, rng.uniform(0.002, 0.02), 0.02) for _ in range(groups)]
    clouds = [c for per in clouds for c in per]
    group = np.repeat(np.arange(groups), 12)
    pieces = _random_pieces(rng, 6, 0.03, 0.04) + [np.array([[-0.2, -0.01], [0.2, -0.01], [0.2, 0.0], [-0.2, 0.0]])]
    tol = 1e-12
    kept, kg, kc = minkowski_sums(clouds, group, groups, pieces, cull_tol=tol)
    every, eg, _ = minkowski_sums(clouds, group, groups, pieces)
    assert len(kept) < len(every)                                   # some were inside others
    for k in range(groups):
        u_all, u_kept = shapely.union_all(every[eg == k]), shapely.union_all(kept[kg == k])
        # kept sums are a subset of all sums: their union never covers more
        assert shapely.buffer(u_all, 1e-15).covers(u_kept)
        # and every sum left out lies within tol of a kept one: the union is the same up to tol
        assert shapely.buffer(u_kept, 2 * tol, join_style="mitre").covers(u_all)
        assert abs(u_all.area - u_kept.area) <= 1e-9 * u_all.area


def test_bad_arguments_of_the_sums_are_refused():
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    xy, off = pack_pieces([sq])
    with pytest.raises(ValueError, match="group"):
        _core.convex_sums(xy, off, np.array([3]), 2, xy, off)
    with pytest.raises(ValueError, match="offsets"):
        _core.convex_sums(xy, np.array([0, 9]), np.array([0]), 1, xy, off)


@pytest.mark.parametrize("seed", range(4))
def test_overlap_and_depth_with_the_broad_phase_match_every_pair(seed):
    # the grid only skips pairs whose boxes are apart: the same depth as the loop over all pairs
    rng = np.random.default_rng(200 + seed)
    part = _random_pieces(rng, 9, 0.004, 0.01)
    grip = _random_pieces(rng, 40, 0.003, 0.05) + [np.array([[-0.3, -0.02], [0.3, -0.02], [0.3, -0.01], [-0.3, -0.01]])]
    q = np.column_stack([rng.uniform(-0.07, 0.07, 400), rng.uniform(-0.07, 0.07, 400), rng.uniform(0, 2 * np.pi, 400)])
    q[:3] = [np.nan, 0.0, 0.0], [0.0, 0.0, np.inf], [1e3, 1e3, 0.0]     # outside the grid, and not finite
    packed = pack_pieces(part) + pack_pieces(grip)
    depth = _core.penetration_depth(*packed, q)
    ref = np.zeros(len(q))
    for i, (x, y, t) in enumerate(q[3:], start=3):
        R = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
        ref[i] = max(_core.convex_depth(np.ascontiguousarray(p @ R.T + [x, y]), g) for p in part for g in grip)
    # (the reference places the pieces with numpy: the same up to the rounding of the rotation)
    assert np.array_equal(depth[3:] > 0, ref[3:] > 0)
    assert np.allclose(depth[3:], ref[3:], rtol=1e-9, atol=1e-15)
    hit = _core.overlapping(*packed, q)
    assert hit.dtype == np.uint8 and np.array_equal(hit[3:] == 1, ref[3:] > 0)
    assert 0 < np.count_nonzero(hit) < len(q)
    assert hit[2] == 0                                                   # far away: free


def _old_obstacles(g, lo, hi):
    """The slices' obstacles as they were built before the compiled sums: GEOS hulls of every pair."""
    from ebcage.geometry import convex_pieces_with_holes
    from ebcage.slices._cores import is_convex, polygon_rings
    cores, erosion = g.cores(lo, hi)
    clouds, owner = [], []
    for j, core in enumerate(cores):
        for shell, holes in polygon_rings(core):
            if not holes and is_convex(shell):
                kept = shapely.simplify(shapely.Polygon(shell), 0.5 * erosion[j], preserve_topology=False)
                pieces = [np.asarray(kept.exterior.coords)[:-1]] if kept.area > 0 else [shell]
            else:
                pieces = convex_pieces_with_holes(shell, holes)
            for p in pieces:
                for gp in g._gripper:
                    clouds.append((gp[None, :, :] - p[:, None, :]).reshape(-1, 2))
                    owner.append(j)
    index = np.repeat(np.arange(len(clouds)), [len(c) for c in clouds])
    return shapely.convex_hull(shapely.multipoints(np.concatenate(clouds), indices=index)), np.asarray(owner, np.int64)


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 5, 8])
def test_bounds_with_the_compiled_sums_are_the_old_ones_or_lower(seed, monkeypatch):
    from test_slices import _free_poses, _random_scene
    s = _random_scene(seed)
    new = SliceGraph(s, 30)
    with monkeypatch.context() as m:
        m.setattr(SliceGraph, "_obstacles", _old_obstacles)
        old = SliceGraph(s, 30, _cache={})
    q = _free_poses(s, 3000, np.random.default_rng(300 + seed))
    a, b = new.lower_bound(q), old.lower_bound(q)
    finite = np.isfinite(b)
    assert np.array_equal(np.isfinite(a), finite)
    # the kept sums are a subset of the old ones: the free slices only grow, the bounds only fall ...
    assert np.all(a[finite] <= b[finite] + 1e-9 * np.abs(b[finite]) + 1e-12)
    # ... and only by the culling's sliver
    assert np.all(a[finite] >= b[finite] - 1e-6 * np.maximum(1.0, np.abs(b[finite])))


@pytest.mark.parametrize("seed", [0, 3])
def test_split_slabs_built_from_their_parents_free_slice_are_the_slabs_built_alone(seed, monkeypatch):
    # a refined graph's split slabs start from their parent's free slice and unite only the
    # sums that meet it; exact_free starts from its slab's free slice: the same sets (up to
    # GEOS's rounding), the same bounds, and every free pose still inside its slab's slice
    from test_slices import _free_poses, _random_scene
    s = _random_scene(seed)
    g = SliceGraph(s, 24, _cache={})       # its own cache: the split slabs are built here, from their parents
    split = g.refined([2, 9, 15], parts=4)
    with monkeypatch.context() as m:
        m.setattr(SliceGraph, "_nested_reuse", False)
        alone = SliceGraph(s, split.edges, _cache={})
        exact_alone = [alone.exact_free(t) for t in split.edges[[3, 10, 20]]]
    tol = 1e-12 * g._box.area
    for a, b in zip(split._slabs, alone._slabs):
        assert shapely.symmetric_difference(a.free, b.free).area <= tol
    for t, e in zip(split.edges[[3, 10, 20]], exact_alone):
        assert shapely.symmetric_difference(split.exact_free(t), e).area <= tol
    q = _free_poses(s, 3000, np.random.default_rng(400 + seed))
    k = split.slab_of(q[:, 2])
    inside = [shapely.intersects_xy(split._slabs[j].free.buffer(split.margin), x, y) for j, (x, y) in zip(k, q[:, :2])]
    assert all(inside)
    a, b = split.lower_bound(q), alone.lower_bound(q)
    finite = np.isfinite(b)
    assert np.array_equal(np.isfinite(a), finite) and finite.any()
    assert np.allclose(a[finite], b[finite], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_staged_union_leaves_the_plain_unions_free_set(seed, monkeypatch):
    # rows of random overlapping convex polygons, some rows too small to be staged, some bases
    # smaller than the box: base - staged union is base - the plain union (GEOS's rounding
    # aside), while the stages drop polygons that the plain union would have merged
    from ebcage.slices._graph import _staged_union, _union_rows
    rng = np.random.default_rng(500 + seed)
    rows = 6
    count = [int(rng.integers(40, 120)) if r % 3 else 5 for r in range(rows)]
    polys = [shapely.Polygon(random_convex(rng, int(rng.integers(3, 9)), rng.uniform(0.002, 0.02),
                                           rng.uniform(-0.03, 0.03, 2))) for c in count for _ in range(c)]
    hulls, owner = np.array(polys, dtype=object), np.repeat(np.arange(rows), count)
    box = shapely.box(-0.06, -0.06, 0.06, 0.06)
    base = np.array([box if r % 2 else shapely.box(-0.04, -0.05, 0.05, 0.03) for r in range(rows)], dtype=object)
    plain = _union_rows(hulls, owner, rows)
    united = []
    monkeypatch.setattr("ebcage.slices._graph._union_rows",
                        lambda h, o, n: (united.append(len(h)), _union_rows(h, o, n))[1])
    staged = _staged_union(hulls, owner, base, (0.15, 0.3, 0.5), 32)
    for b, p, s in zip(base, plain, staged):
        assert shapely.symmetric_difference(shapely.difference(b, p), shapely.difference(b, s)).area <= 1e-12 * box.area
    # the polygons given to GEOS in all stages, each stage's union counted as one: fewer than all
    assert sum(united) - (len(united) - 1) * sum(c >= 32 for c in count) < len(polys)


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4, 5])
def test_staged_free_slices_are_the_plain_unions_with_the_same_bounds(seed, monkeypatch):
    # the slabs' free slices (and exact_free's) from the staged union against the plain union:
    # the same sets up to GEOS's rounding, the same triangles up to a few, the same bounds
    from test_slices import _free_poses, _random_scene
    s = _random_scene(seed)
    monkeypatch.setattr(SliceGraph, "STAGED_MIN", 4)       # the random scenes' slabs are small
    staged = SliceGraph(s, 24, _cache={})
    with monkeypatch.context() as m:
        m.setattr(SliceGraph, "STAGES", ())
        plain = SliceGraph(s, 24, _cache={})
        exact_plain = [plain.exact_free(t) for t in (0.3, 2.0, 4.5)]
    tol = 1e-12 * staged._box.area
    for a, b in zip(staged._slabs, plain._slabs):
        assert shapely.symmetric_difference(a.free, b.free).area <= tol
    for t, e in zip((0.3, 2.0, 4.5), exact_plain):
        assert shapely.symmetric_difference(staged.exact_free(t), e).area <= tol
    assert abs(staged.triangles - plain.triangles) <= 0.01 * plain.triangles
    q = _free_poses(s, 3000, np.random.default_rng(600 + seed))
    a, b = staged.lower_bound(q), plain.lower_bound(q)
    finite = np.isfinite(b)
    assert np.array_equal(np.isfinite(a), finite) and finite.any()
    assert np.allclose(a[finite], b[finite], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("name", ["sawtooth", "comb"])
def test_staged_free_slices_on_interlocking_parts_are_the_plain_unions(name, monkeypatch):
    # the scenes the stages are for (hundreds of sums a slab): the same slices and bounds
    from _scenes_quality import BUILDERS
    from test_slices import _free_poses
    s, _ = BUILDERS[name]()
    staged = SliceGraph(s, 12, _cache={})
    with monkeypatch.context() as m:
        m.setattr(SliceGraph, "STAGES", ())
        plain = SliceGraph(s, 12, _cache={})
    tol = 1e-12 * staged._box.area
    assert all(shapely.symmetric_difference(a.free, b.free).area <= tol for a, b in zip(staged._slabs, plain._slabs))
    c = s.centroid
    q = np.vstack([[[c[0], c[1] + 1e-6, 0.0]], _free_poses(s, 2000, np.random.default_rng(7))])
    a, b = staged.lower_bound(q), plain.lower_bound(q)
    assert np.array_equal(np.isfinite(a), np.isfinite(b))
    assert np.allclose(a[np.isfinite(b)], b[np.isfinite(b)], rtol=1e-12, atol=1e-15)
    assert a[0] > 0.0                                   # the resting pose is caged in both


def test_core_pieces_tile_the_core_with_no_more_pieces_than_hertel_mehlhorn():
    # the screw's cores (about 100 vertices, no holes): the fewer of Hertel-Mehlhorn's and
    # Greene's pieces, each convex, of the core's own vertices, their areas the core's
    from _scenes_quality import BUILDERS
    from ebcage.geometry import convex_pieces, signed_area
    from ebcage.slices._cores import polygon_rings
    from ebcage.slices._graph import _core_pieces
    s, _ = BUILDERS["screw"]()
    g = SliceGraph(s, 4, _cache={})
    edges = np.linspace(0.0, 2.0 * math.pi, 91)[::3]            # slabs of the default width, every third
    cores, _ = g.cores(edges[:-1], edges[:-1] + 2.0 * math.pi / 90)
    fewer = 0
    for core in cores:
        for shell, holes in polygon_rings(core):
            assert not holes and len(shell) > 40
            pieces = _core_pieces(shell, holes)
            hm = convex_pieces(shell, "hertel-mehlhorn")
            assert len(pieces) <= len(hm)
            fewer += len(pieces) < len(hm)
            own = {tuple(v) for v in shell}
            assert all(tuple(v) in own for p in pieces for v in p)
            convex = [shapely.Polygon(p).convex_hull.area <= signed_area(p) * (1 + 1e-9) for p in pieces]
            assert all(convex) and all(shapely.Polygon(p).is_valid for p in pieces)
            assert math.isclose(sum(signed_area(p) for p in pieces), shapely.Polygon(shell).area, rel_tol=1e-12)
    assert fewer > 0                                   # Greene's was chosen somewhere
