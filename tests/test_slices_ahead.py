"""The slices' work done ahead (issue 24): in the slices' thread, once the first graph is built,
its cages, resting poses and refined graphs; after the complex the synthesis takes them where
they are what it asks for.  The answers are the same with and without it, to the last digit,
whether the thread's guess of the refined graphs is right, wrong or short; and the vectorised
boundary reading equals the per-ring one.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely

import ebcage
from _scenes_quality import comb_push, t_rotated_slot, v_nested
from ebcage.library import scenes
from ebcage.library.specs import compose_scene
from ebcage.slices import SliceGraph, boundary_vertices, resting_poses
from ebcage.slices import _graph as slice_graph_module
from ebcage.slices._ahead import on_overlay
from ebcage.slices._rest import boundary_vertices_of
from ebcage.synthesis import pipeline
from ebcage.tolerances import COORDINATE_RTOL, DEGENERATE_BISECTOR

SAMPLES = 20_000


@pytest.fixture
def fresh_caches():
    """Every run from empty slab caches, as in a new process (the caches change what a graph
    starts from: the witnesses other graphs added)."""
    def clear():
        slice_graph_module._CACHE.clear()
        slice_graph_module._REFINED.clear()
    clear()
    yield clear
    clear()


def _reading(res):
    """Everything a result says but its seconds."""
    return ([(c.pose.tolist(), c.energy, c.birth, c.death, c.certified_by, c.found_by, c.node) for c in res.cages],
            sorted((k, repr(v)) for k, v in res.stats.items()), res.reported_pairs.tolist())


def _with_and_without(scene, clear, monkeypatch, **kw):
    monkeypatch.setattr(pipeline.CageComplex, "_speculate", True)
    on = ebcage.synthesize(scene, samples=SAMPLES, seed=0, **kw)
    clear()
    monkeypatch.setattr(pipeline.CageComplex, "_speculate", False)
    off = ebcage.synthesize(scene, samples=SAMPLES, seed=0, **kw)
    return on, off


def _log_adoptions(monkeypatch):
    """Each taking of graphs built ahead: how many, and whether they were taken."""
    log = []
    real = pipeline.adopt

    def adopt(chain):
        taken = real(chain)
        log.append((len(chain), taken is not None))
        return taken
    monkeypatch.setattr(pipeline, "adopt", adopt)
    return log


@pytest.mark.parametrize("name", ["cup", "L-push", "v-nested", "comb-push", "t-slot"])
def test_the_same_cages_with_and_without_the_work_ahead(name, fresh_caches, monkeypatch):
    scene = {"cup": lambda: scenes.load("cup"),
             "L-push": lambda: compose_scene("L:size=0.08", "parallel-jaw", "push:direction=0,1"),
             "v-nested": lambda: v_nested()[0], "comb-push": lambda: comb_push()[0],
             "t-slot": lambda: t_rotated_slot()[0]}[name]()
    log = _log_adoptions(monkeypatch)
    on, off = _with_and_without(scene, fresh_caches, monkeypatch)
    assert on.cages and _reading(on) == _reading(off)
    # the thread's refined graphs were the ones asked for; the T's complex finds cages that move
    # the focus elsewhere: built after the complex
    assert log == ([] if name == "t-slot" else [(2, True)])
    assert on.timings["slices_speculation"] > 0 and "slices_speculation" not in off.timings


@pytest.mark.parametrize("guess", ["wrong", "short"])
def test_a_wrong_or_short_guess_of_the_refined_graphs_changes_nothing(guess, fresh_caches, monkeypatch):
    """The thread refines at another focus (slab 0 split, twice: not where the cup's escape is
    decided), or stops after one round: the synthesis builds what it asks for from a cache the
    guess left untouched (wrong), or goes on from the guess (short), with the same answers."""
    scene = scenes.load("cup")
    real = pipeline._speculate

    def guessed(first_future, rounds, stop, ahead=None):
        ahead = real(first_future, rounds, stop, ahead)
        if guess == "short":
            ahead.chain = ahead.chain[:1]
        else:
            g, ahead.chain = on_overlay(ahead.first), []
            for _ in range(rounds):
                g = g.refined(np.array([0]))
                ahead.chain.append(g)
        return ahead
    monkeypatch.setattr(pipeline, "_speculate", guessed)
    log = _log_adoptions(monkeypatch)
    on, off = _with_and_without(scene, fresh_caches, monkeypatch)
    assert _reading(on) == _reading(off)
    assert log == ([(1, True)] if guess == "short" else [])


def test_one_thread_builds_nothing_ahead(fresh_caches, monkeypatch):
    scene = scenes.load("cup")
    cc = pipeline.CageComplex(scene, samples=SAMPLES, seed=0, threads=1)
    assert cc._speculation is None and cc._slices_ahead is None      # the slices after the complex
    one = cc.cages()
    fresh_caches()
    two = ebcage.synthesize(scene, samples=SAMPLES, seed=0, threads=2)
    assert _reading(one) == _reading(two)


def test_another_potential_stops_the_work_ahead(fresh_caches):
    """The thread's guesses are for the built scene's potential: another one stops them and
    gets its own answer, the one of a complex built for it."""
    cup = scenes.load("cup")
    pushed = cup.with_potential(ebcage.Potential("push", direction=(0.3, 1.0)))
    cc = pipeline.CageComplex(cup, samples=SAMPLES, seed=0)
    other = cc.cages(pushed)
    assert cc._speculation is None
    fresh_caches()
    alone = pipeline.CageComplex(cup, samples=SAMPLES, seed=0)
    alone._speculated(stop=True)
    assert _reading(other) == _reading(alone.cages(pushed))


def test_a_refined_graph_is_built_once_while_its_slabs_are_unchanged(fresh_caches):
    scene = scenes.load("cup")
    g = SliceGraph(scene, 24)
    a = g.refined(np.array([3, 4]))
    assert g.refined(np.array([3, 4])) is a                       # the same slabs, potential, scene
    assert g.refined(np.array([3])) is not a
    pushed = scene.with_potential(ebcage.Potential("push", direction=(0.0, 1.0)))
    assert SliceGraph(pushed, 24).refined(np.array([3, 4])) is not a     # another scene object
    sl = next(sl for sl in a._slabs if len(sl.witness))
    sl.witness = np.concatenate([sl.witness, sl.witness[:1]])     # another graph added a witness
    sl.witness_triangle = np.concatenate([sl.witness_triangle, sl.witness_triangle[:1]])
    b = g.refined(np.array([3, 4]))
    assert b is not a and np.array_equal(b.edges, a.edges)
    assert g.refined(np.array([3, 4])) is b


def _per_ring(free, gradient, minima_only, lo, hi):
    """The per-ring reading boundary_vertices replaced (the reference)."""
    a, b = gradient
    out_v, out_n = [np.zeros((0, 2))], [np.zeros((0, 2))]
    for ring in shapely.get_rings(shapely.get_parts(shapely.orient_polygons(free, exterior_cw=False))):
        v = shapely.get_coordinates(ring)[:-1]
        if len(v) < 3:
            continue
        d = np.roll(v, -1, axis=0) - v
        n = np.column_stack([-d[:, 1], d[:, 0]])
        n /= np.hypot(n[:, 0], n[:, 1])[:, None]
        w = n + np.roll(n, 1, axis=0)
        size = np.hypot(w[:, 0], w[:, 1])
        w = np.where(size[:, None] > DEGENERATE_BISECTOR, w / size[:, None], n)
        keep = ~(np.any(v == lo, axis=1) | np.any(v == hi, axis=1))
        if minima_only:
            dp = np.roll(d, 1, axis=0)
            p = a * v[:, 0] + b * v[:, 1]
            tol = COORDINATE_RTOL * (abs(a) + abs(b)) * max(1.0, float(np.abs(v).max()))
            keep &= (dp[:, 0] * d[:, 1] - dp[:, 1] * d[:, 0] > 0) & (p <= np.roll(p, 1) + tol) \
                & (p <= np.roll(p, -1) + tol)
        out_v.append(v[keep])
        out_n.append(w[keep])
    return np.concatenate(out_v), np.concatenate(out_n)


def test_boundary_vertices_read_every_ring_as_the_per_ring_loop_did():
    rng = np.random.default_rng(7)
    lo, hi = np.array([-1.5, -1.5]), np.array([1.5, 1.5])
    frees = []
    for case in range(60):
        blobs = []
        for _ in range(rng.integers(1, 5)):
            t = np.sort(rng.uniform(0, 2 * np.pi, rng.integers(3, 12)))
            r = rng.uniform(0.05, 0.5) * rng.uniform(0.3, 1.0, len(t))
            blobs.append(shapely.Polygon(rng.uniform(-1, 1, 2) + np.column_stack([np.cos(t), np.sin(t)]) * r[:, None])
                         .buffer(0))
        free = shapely.union_all(blobs)
        if case % 2:      # a box with obstacles: the box's own vertices are left out
            free = shapely.difference(shapely.box(*lo, *hi), free)
        if case % 3 == 0:   # holes
            free = shapely.difference(free, shapely.box(-0.2, -0.2, 0.2, 0.2))
        frees.append(free)
        gradient = tuple(rng.normal(size=2))
        for minima in (True, False):
            xy, inward = boundary_vertices(free, gradient, minima, lo, hi)
            ref_xy, ref_in = _per_ring(free, gradient, minima, lo, hi)
            assert np.array_equal(xy, ref_xy) and np.array_equal(inward, ref_in)
    assert sum(len(shapely.get_rings(shapely.get_parts(f))) for f in frees) > 2 * len(frees)   # many rings
    # all polygons at once: each one's vertices, in order, with its index
    xy, inward, of = boundary_vertices_of(frees + [shapely.Polygon()], (0.0, 1.0), True, lo, hi)
    for k, free in enumerate(frees):
        one = boundary_vertices(free, (0.0, 1.0), True, lo, hi)
        assert np.array_equal(xy[of == k], one[0]) and np.array_equal(inward[of == k], one[1])
    assert np.all(np.diff(of) >= 0) and not np.any(of == len(frees))


def test_resting_poses_at_many_angles_are_those_of_each_angle():
    scene = scenes.load("cup")
    angles = np.linspace(0.0, 2 * np.pi, 12, endpoint=False)
    together = resting_poses(SliceGraph(scene, 24, _cache={}), angles)
    one_by_one = [resting_poses(SliceGraph(scene, 24, _cache={}), angles[k:k + 1]) for k in range(len(angles))]
    assert len(together) > len(angles)
    assert np.array_equal(together, np.concatenate(one_by_one))
