"""Robustness: invariances, scale, property-based kernels, fuzzed scene loading, limits."""
import json
import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ebcage
from _shapes import random_convex
from ebcage import Potential, Scene, _core
from ebcage.errors import EbcageError
from ebcage.geometry import convex_pieces, transform_polygon, validate_polygon
from ebcage.library import scenes


def moved(scene, angle=0.0, shift=(0.0, 0.0), scale=1.0, potential=None):
    c, s = math.cos(angle), math.sin(angle)
    R = np.array([[c, -s], [s, c]])
    f = lambda p: (np.asarray(p) @ R.T) * scale + np.asarray(shift)  # noqa: E731
    return Scene(f(scene.polygon), tuple(f(g) for g in scene.gripper),
                 potential or scene.potential, scene.mass, scene.name)


@pytest.fixture(scope="module")
def cup_sliced(cup):
    """The cup at 60,000 samples, seed 1, with the slices: the reference of the rigid motions."""
    return ebcage.synthesize(cup, samples=60_000, seed=1)


@pytest.fixture(scope="module")
def cup_unsliced(cup):
    """The same without the slices: the sampled complex alone."""
    return ebcage.synthesize(cup, samples=60_000, seed=1, slices=0)


def test_translation_moves_cages_and_keeps_energies(cup, cup_sliced):
    s, a = cup, cup_sliced
    b = ebcage.synthesize(moved(s, shift=(3.0, -2.0)), samples=60_000, seed=1)
    assert len(a.cages) == len(b.cages) > 0
    for ca, cb in zip(a.cages, b.cages):
        assert cb.pose[:2] == pytest.approx(ca.pose[:2] + [3.0, -2.0], abs=1e-9)
        assert cb.energy == pytest.approx(ca.energy, rel=1e-6)


@pytest.mark.parametrize("k", [1e-3, 1e3])
def test_scaling_scales_gravity_energies(k, cup, cup_sliced, cup_unsliced):
    s = cup
    # the sampled complex: to rounding
    a = cup_unsliced
    b = ebcage.synthesize(moved(s, scale=k), samples=60_000, seed=1, slices=0)
    assert len(a.cages) == len(b.cages) > 0
    for ca, cb in zip(a.cages, b.cages):
        assert cb.energy == pytest.approx(k * ca.energy, rel=1e-6)
        assert cb.pose[:2] == pytest.approx(k * ca.pose[:2], rel=1e-6, abs=1e-9 * k)
    # with the slices, GEOS's rounding can pick another of nearly equal witnesses or slabs to split
    a = cup_sliced
    b = ebcage.synthesize(moved(s, scale=k), samples=60_000, seed=1)
    assert b.best.energy == pytest.approx(k * a.best.energy, rel=1e-3)


def test_rotation_with_the_push_keeps_energies_sound_and_close():
    s = scenes.load("v-push")
    a = ebcage.synthesize(s, samples=100_000, seed=0)
    th = 0.7
    d = s.potential.direction
    rot = Potential("push", direction=(math.cos(th) * d[0] - math.sin(th) * d[1],
                                       math.sin(th) * d[0] + math.cos(th) * d[1]))
    b = ebcage.synthesize(moved(s, angle=th, potential=rot), samples=100_000, seed=0)
    assert a.best and b.best
    # the samples are not rotated with the scene, so equal only statistically
    assert b.best.energy == pytest.approx(a.best.energy, rel=0.25)
    c, sn = math.cos(th), math.sin(th)
    assert b.best.pose[:2] == pytest.approx([c * a.best.pose[0] - sn * a.best.pose[1],
                                             sn * a.best.pose[0] + c * a.best.pose[1]], abs=0.01)


def test_reversed_orientation_changes_nothing():
    s = scenes.load("v-gravity")
    r = Scene(s.polygon[::-1], tuple(g[::-1] for g in s.gripper), s.potential, s.mass, s.name)
    a = ebcage.synthesize(s, samples=40_000, seed=2).to_dict()
    b = ebcage.synthesize(r, samples=40_000, seed=2).to_dict()
    a.pop("timings"), b.pop("timings")
    assert json.dumps(a) == json.dumps(b)


@pytest.mark.parametrize("scale", [1e-6, 1e6])
def test_extreme_coordinate_scales_work(scale):
    s = moved(scenes.load("ring"), scale=scale)
    res = ebcage.synthesize(s, samples=80_000, seed=0)
    assert res.cages and res.best.complete


# ---------------------------------------------------------------- property-based kernels
convex_params = st.tuples(st.integers(0, 10_000), st.integers(3, 9), st.floats(-3, 3), st.floats(-3, 3))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(convex_params, convex_params, st.floats(0, 2 * math.pi), st.floats(-5, 5), st.floats(-5, 5))
def test_depth_nonnegative_rigid_invariant_and_zero_iff_disjoint(pa, pb, th, tx, ty):
    a = random_convex(np.random.default_rng(pa[0]), pa[1], center=pa[2:])
    b = random_convex(np.random.default_rng(pb[0]), pb[1], center=pb[2:])
    d = _core.convex_depth(a, b)
    assert d >= 0
    a2 = np.ascontiguousarray(transform_polygon(a, (tx, ty, th)))
    b2 = np.ascontiguousarray(transform_polygon(b, (tx, ty, th)))
    assert _core.convex_depth(a2, b2) == pytest.approx(d, abs=1e-9)
    inter = shapely.Polygon(a).intersection(shapely.Polygon(b)).area
    if inter > 1e-9:
        assert d > 0
    if d > 1e-9:
        assert inter > 0


star = st.lists(st.floats(0.3, 1.0), min_size=3, max_size=14)


@settings(max_examples=80, deadline=None)
@given(star, st.floats(0, 1))
def test_partition_pieces_convex_and_tile(radii, phase):
    n = len(radii)
    t = phase + 2 * np.pi * np.arange(n) / n
    poly = validate_polygon(np.column_stack([np.cos(t) * radii, np.sin(t) * radii]))
    pieces = convex_pieces(poly)
    whole = shapely.Polygon(poly)
    assert sum(shapely.Polygon(p).area for p in pieces) == pytest.approx(whole.area, rel=1e-9)
    for p in pieces:
        sp = shapely.Polygon(p)
        assert sp.convex_hull.area == pytest.approx(sp.area, rel=1e-9, abs=1e-15)
        assert whole.buffer(1e-9).contains(sp)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(50, 600))
def test_persistence_pairs_are_ordered(seed, n):
    from ebcage.synthesis.complex import build_complex, dual_graph
    from ebcage.synthesis.filtration import filtration_values, void_pairs
    from ebcage.synthesis.lifting import LiftedSamples
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 1, (n, 3))
    lifted = LiftedSamples(pts, rng.uniform(0, 1.2 / n ** (1 / 3), n), n, 0, 1.0, 1.0)
    cx = build_complex(lifted)
    g = dual_graph(cx, lifted, periodic=False)
    f = filtration_values(g, cx, lifted, tuple(rng.normal(size=2)), "sharp")
    p = void_pairs(g, f, np.zeros(len(g.node_tet)))
    assert np.all(p.birth >= p.death)
    assert np.all(np.isfinite(p.death))


@settings(max_examples=6, deadline=None)
@given(st.integers(0, 1000))
def test_random_small_scenes_energies_below_an_escape_path(seed):
    """Every reported energy is at most an independent upper bound (an explicit escape path)."""
    from ebcage.escape import escape_path
    rng = np.random.default_rng(seed)
    part = ebcage.library.scenes.regular_polygon(int(rng.integers(3, 7)), 0.03)
    grip = [random_convex(rng, 5, scale=0.03, center=rng.uniform(-0.08, 0.08, 2)) for _ in range(3)]
    grip = [g for g in grip if shapely.Polygon(g).area > 1e-5] or [random_convex(rng, 5, 0.03)]
    s = Scene(part, tuple(grip), Potential("gravity"), 1.0, "random")
    res = ebcage.synthesize(s, samples=30_000, seed=seed)
    for c in res.cages[:3]:
        esc = escape_path(s, c.pose, time_limit=None, iterations=256)
        if c.complete:  # no escape at any energy: a path would contradict the certificate
            assert not esc.found, (seed, c.pose)
        else:  # three bounded fingers: the part can always leave, and the path must be found
            assert esc.found, (seed, c.pose)
            assert c.energy <= esc.upper * (1 + 1e-9)


# ---------------------------------------------------------------- fuzzed scene loading
json_values = st.recursive(
    st.none() | st.booleans() | st.floats(allow_nan=True, allow_infinity=True) | st.integers() | st.text(max_size=5),
    lambda children: st.lists(children, max_size=5) | st.dictionaries(st.text(max_size=8), children, max_size=5),
    max_leaves=30)


@settings(max_examples=300, deadline=None)
@given(json_values)
def test_fuzzed_scene_dicts_never_crash(data):
    try:
        Scene.from_dict(data)
    except EbcageError:
        pass


@settings(max_examples=200, deadline=None)
@given(st.fixed_dictionaries({
    "object": st.fixed_dictionaries({"polygon": st.lists(st.lists(st.floats(-1e3, 1e3) | st.just(float("nan")),
                                                                    min_size=0, max_size=3), max_size=8)}),
    "gripper": st.fixed_dictionaries({"polygons": st.lists(st.lists(st.lists(st.floats(-10, 10), min_size=2,
                                                                             max_size=2), max_size=6), max_size=3)}),
    "potential": st.sampled_from([{"kind": "gravity"}, {"kind": "none"}, {"kind": "push", "direction": [0, 1]},
                                  {"kind": "push", "direction": [0, 0]}, {"kind": "x"}])}))
def test_fuzzed_near_valid_scenes_never_crash(data):
    try:
        s = Scene.from_dict(data)
    except EbcageError:
        return
    assert len(s.polygon) >= 3


def test_fuzzed_bytes_never_crash(tmp_path):
    rng = np.random.default_rng(0)
    good = json.dumps(scenes.load("cup").to_dict()).encode()
    for i in range(200):
        b = bytearray(good)
        for _ in range(rng.integers(1, 6)):
            b[rng.integers(0, len(b))] = rng.integers(0, 256)
        f = tmp_path / f"f{i}.json"
        f.write_bytes(bytes(b))
        try:
            Scene.from_json(f)
        except EbcageError:
            pass


def test_memory_limit_refuses_with_estimate():
    with pytest.raises(ebcage.ParameterError, match="max_memory") as e:  # the API's name and unit
        ebcage.synthesize(scenes.load("cup"), samples=100_000, max_memory=1e8)
    assert "bytes" in str(e.value) and "--max-memory" not in str(e.value)
