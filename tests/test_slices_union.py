"""The lower-bound slices' union on the compiled core (``_core.free_slices``: Boost.Polygon's
integer scanline, every sum shrunk first by more than the grid's rounding) against GEOS's union
of the same sums, which the slices used before.

The lower bound stays sound only if the obstacles never cover more than the true ones: the
core's free slices must hold GEOS's (up to GEOS's own rounding), differ from them only by the
shrinking's sliver, keep the box's corners exact, and give bounds never above the GEOS path's.
"""

import numpy as np
import pytest
import shapely

from _scenes_quality import BUILDERS
from ebcage import _core
from ebcage.geometry import pack_pieces
from ebcage.slices import SliceGraph
from ebcage.slices._graph import free_slices, minkowski_sums
from ebcage.tolerances import SLICE_GRID_BITS, SLICE_GRID_SHRINK, SUM_CULL_FRACTION


def _compare(g, slabs):
    """Per slab of ``g``, (area of GEOS's free slice outside the core's, area of the core's outside
    GEOS's, the sliver the shrinking may add: the obstacles' perimeter times the shrink).
    """
    lo, hi = g.edges[:-1][slabs], g.edges[1:][slabs]
    core, geos = g._free_slices(lo, hi), g._geos_free(lo, hi)
    unit = float(np.max(g.box_hi - g.box_lo)) * 2.0 ** -SLICE_GRID_BITS
    out = []
    for c, r in zip(core, geos):
        assert c.is_valid
        obstacles = shapely.difference(g._box, r)
        out.append((shapely.difference(r, c).area, shapely.difference(c, r).area,
                    obstacles.length * (SLICE_GRID_SHRINK + 2.0) * unit + 1e-30))
    return np.array(out)


def _check_slices(g, slabs):
    missing, extra, sliver = _compare(g, slabs).T
    box = g._box.area
    # every translation GEOS finds free the core finds free (up to GEOS's rounding, ~1e-16) ...
    assert np.all(missing <= 1e-13 * box), missing.max() / box
    # ... and the core adds no more than the shrinking's sliver around the obstacles
    assert np.all(extra <= sliver), (extra / sliver).max()
    assert np.any(extra > 0)     # the shrinking is real


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 5, 8, 13, 21])
def test_core_free_slices_hold_geos_ones_on_random_scenes(seed):
    from test_slices import _random_scene
    g = SliceGraph(_random_scene(seed), 12)
    _check_slices(g, np.arange(12))


@pytest.mark.parametrize("name", ["sawtooth", "screw", "comb", "cup", "slot-bar", "t-slot", "tight-box"])
def test_core_free_slices_hold_geos_ones_on_quality_scenes(name):
    g = SliceGraph(BUILDERS[name]()[0], 8)
    _check_slices(g, np.arange(8))


def test_the_box_corners_stay_exact_and_voids_stay_holes():
    # a ring of four bars around an empty square: the free slice is the box less the ring, and
    # the square inside it, whose vertices are grid points; the box's corners are exact
    bars = [np.array(b, float) for b in ([[-3, -3], [3, -3], [3, -2], [-3, -2]], [[2, -3], [3, -3], [3, 3], [2, 3]],
                                         [[-3, 2], [3, 2], [3, 3], [-3, 3]], [[-3, -3], [-2, -3], [-2, 3], [-3, 3]])]
    point = [np.zeros((1, 2))]
    lo, hi = np.array([-5.0, -4.0]), np.array([5.1, 4.3])
    free = free_slices(point, [0], 1, bars, lo, hi)[0]
    assert free.geom_type == "MultiPolygon" and len(free.geoms) == 2
    outer = max(free.geoms, key=lambda p: p.area)
    corners = {(lo[0], lo[1]), (hi[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1])}
    assert corners <= {tuple(v) for v in np.asarray(outer.exterior.coords)}      # bit for bit
    inner = min(free.geoms, key=lambda p: p.area)
    unit = 10.1 * 2.0 ** -SLICE_GRID_BITS
    assert 16.0 <= inner.area < 16.0 + 16.0 * (SLICE_GRID_SHRINK + 1.0) * unit     # grown by the shrink only
    assert shapely.box(-2, -2, 2, 2).within(inner)


@pytest.mark.parametrize("seed", range(4))
def test_cgal_exact_union_agrees(seed):
    # CGAL's exact union of the same kept sums (no grid): the grid's slices hold it and differ by the sliver
    rng = np.random.default_rng(400 + seed)
    from test_slices_kernel import _random_pieces
    clouds = _random_pieces(rng, 20, 0.01, 0.03)
    group = np.repeat([0, 1], 10)
    pieces = _random_pieces(rng, 8, 0.02, 0.05)
    lo, hi = np.array([-0.2, -0.2]), np.array([0.2, 0.2])
    grid = free_slices(clouds, group, 2, pieces, lo, hi, cull_tol=1e-12)
    exact = free_slices(clouds, group, 2, pieces, lo, hi, cull_tol=1e-12, method="cgal")
    kept, kg, _ = minkowski_sums(clouds, group, 2, pieces, cull_tol=1e-12)
    unit = 0.4 * 2.0 ** -SLICE_GRID_BITS
    for k in range(2):
        union = shapely.union_all(kept[kg == k])
        assert abs(exact[k].area - (0.16 - union.area)) < 1e-15
        assert shapely.difference(exact[k], grid[k]).area < 1e-18
        assert shapely.difference(grid[k], exact[k]).area <= union.length * (SLICE_GRID_SHRINK + 2.0) * unit


def test_thin_sums_vanish_and_bad_arguments_are_refused():
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    thin = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1e-9], [0.0, 1e-9]])
    xy, off = pack_pieces([np.zeros((1, 2))])
    pxy, poff = pack_pieces([sq, thin + [0.0, 2.0]])
    lo, hi = np.array([-5.0, -5.0]), np.array([5.0, 5.0])
    out = _core.free_slices(xy, off, np.array([0]), 1, pxy, poff, -1.0, lo, hi)
    assert (out.sums, out.vanished, out.culled) == (1, 1, 0)
    assert out.unit == 10.0 * 2.0 ** -29
    assert np.array_equal(out.polygon_group, [0]) and len(out.ring_offsets) == 3   # the box and one hole
    with pytest.raises(ValueError, match="method"):
        _core.free_slices(xy, off, np.array([0]), 1, pxy, poff, -1.0, lo, hi, method="geos")
    with pytest.raises(ValueError, match="grid_bits"):
        _core.free_slices(xy, off, np.array([0]), 1, pxy, poff, -1.0, lo, hi, grid_bits=31)
    with pytest.raises(ValueError, match="group"):
        _core.free_slices(xy, off, np.array([2]), 1, pxy, poff, -1.0, lo, hi)


def _geos_graph(scene, slabs):
    """The same graph with GEOS's union, as before (a fresh cache)."""
    class Geos(SliceGraph):
        _free_slices = SliceGraph._geos_free
    return Geos(scene, slabs, _cache={})


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 5, 8])
def test_bounds_with_the_core_union_are_geos_ones_or_lower_on_random_scenes(seed):
    from test_slices import _free_poses, _random_scene
    s = _random_scene(seed)
    new, old = SliceGraph(s, 30), _geos_graph(s, 30)
    q = _free_poses(s, 3000, np.random.default_rng(500 + seed))
    _check_bounds(new.lower_bound(q), old.lower_bound(q))


@pytest.mark.parametrize("name", ["comb", "cup", "slot-bar", "sawtooth"])
def test_bounds_with_the_core_union_are_geos_ones_or_lower_on_quality_scenes(name):
    from test_slices import _free_poses
    s = BUILDERS[name]()[0]
    new, old = SliceGraph(s, 30), _geos_graph(s, 30)
    q = _free_poses(s, 3000, np.random.default_rng(600))
    c = s.centroid
    q = np.concatenate([q, [[c[0], c[1] + 1e-6, 0.0]]])
    _check_bounds(new.lower_bound(q), old.lower_bound(q))


def _check_bounds(a, b):
    finite = np.isfinite(b)
    assert np.array_equal(np.isfinite(a), finite)
    assert np.any(b[finite] > 0)
    # the core's free slices hold GEOS's: the bounds only fall ...
    assert np.all(a[finite] <= b[finite] + 1e-9 * np.abs(b[finite]) + 1e-12)
    # ... and only by the shrinking's sliver
    assert np.all(a[finite] >= b[finite] - 1e-6 * np.maximum(1.0, np.abs(b[finite])))


def test_cull_tolerance_is_the_slices_one():
    # the core's union keeps the sums the GEOS path kept (the same culling)
    from test_slices import _random_scene
    g = SliceGraph(_random_scene(1), 6)
    lo, hi = g.edges[:-1], g.edges[1:]
    pieces, owner = g._core_pieces(lo, hi)
    xy, off = pack_pieces(pieces)
    pxy, poff = pack_pieces(g._gripper)
    out = _core.free_slices(xy, off, np.asarray(owner, np.int64), len(lo), pxy, poff, SUM_CULL_FRACTION * g.margin,
                            g.box_lo, g.box_hi)
    hulls, _ = g._obstacles(lo, hi)
    assert out.sums + out.vanished == len(hulls)
