"""The slices' own thread pool (``SliceGraph(threads=...)``): slabs built in contiguous chunks side
by side, and the exact free translations of a witness round computed together, give the same
graph bit for bit as one thread; ``threads=1`` (and a synthesis's ``threads=1``) stays in the
calling thread.
"""

import threading

import numpy as np
import pytest
import shapely

from _scenes_quality import BUILDERS
from ebcage import synthesize
from ebcage.slices import SliceGraph, _graph
from test_slices import _free_poses, _random_scene


def _pool_threads(monkeypatch):
    """Record, per step of the build, the names of the threads that ran it."""
    seen = {"slabs": [], "exact": [], "witness": [], "sums": []}

    def recording(name, method):
        def wrapper(*args, **kwargs):
            seen[name].append(threading.current_thread().name)
            return method(*args, **kwargs)
        return wrapper

    monkeypatch.setattr(SliceGraph, "_made_slabs", recording("slabs", SliceGraph._made_slabs))
    monkeypatch.setattr(SliceGraph, "_exact_free_batch", recording("exact", SliceGraph._exact_free_batch))
    monkeypatch.setattr(SliceGraph, "_witness_candidates", recording("witness", SliceGraph._witness_candidates))
    sums = _graph.minkowski_sums

    def counted_sums(*args, **kwargs):
        seen["sums"].append(kwargs.get("threads", 0))
        return sums(*args, **kwargs)
    monkeypatch.setattr(_graph, "minkowski_sums", counted_sums)
    return seen


@pytest.fixture
def any_size(monkeypatch):
    """The pool for every build of at least PARALLEL_MIN slabs or angles, however few their sums."""
    monkeypatch.setattr(_graph, "PARALLEL_MIN_SUMS", 0)


def _in_pool(names):
    return sum(n.startswith("ebcage-slabs") for n in names)


def _assert_same(a: SliceGraph, b: SliceGraph, scene, seed: int) -> None:
    assert a.slabs == b.slabs and np.array_equal(a.edges, b.edges)
    for sa, sb in zip(a._slabs, b._slabs):
        assert shapely.to_wkb(sa.free) == shapely.to_wkb(sb.free)
        assert np.array_equal(sa.triangles, sb.triangles)
        assert np.array_equal(sa.witness, sb.witness) and np.array_equal(sa.witness_triangle, sb.witness_triangle)
        assert (sa.searched is None) == (sb.searched is None)
        assert sa.searched is None or np.array_equal(sa.searched, sb.searched)
    for field in ("node", "best", "birth", "death", "escape_level", "edge", "parent", "merge_level"):
        assert np.array_equal(getattr(a.pairs, field), getattr(b.pairs, field)), field
    assert np.array_equal(a.node_pose, b.node_pose, equal_nan=True)
    q = _free_poses(scene, 4000, np.random.default_rng(seed))
    assert len(q) > 100
    assert np.array_equal(a.lower_bound(q), b.lower_bound(q))


@pytest.mark.parametrize("name, slabs", [("comb", 90), ("random-4", 40)])
def test_threaded_graphs_are_the_serial_ones(name, slabs, monkeypatch, any_size):
    scene = _random_scene(4) if name.startswith("random") else BUILDERS[name]()[0]
    seen = _pool_threads(monkeypatch)
    serial = SliceGraph(scene, slabs, threads=1, _cache={})
    assert _in_pool(seen["slabs"] + seen["exact"] + seen["witness"]) == 0
    assert set(seen["sums"]) == {1}                           # the core's sums on one thread too
    for k in seen:
        seen[k].clear()
    threaded = SliceGraph(scene, slabs, threads=2, _cache={})
    # the pool did build the slabs, in several chunks
    assert _in_pool(seen["slabs"]) == len(seen["slabs"]) >= 4
    assert _in_pool(seen["exact"]) >= 2 and _in_pool(seen["witness"]) >= 2     # and the witness rounds
    _assert_same(serial, threaded, scene, 7)
    # the refined graphs (split slabs from their parents' slices, witness rounds) as well
    poses, _, _ = serial.cages()
    assert len(poses)
    rs, rt = serial.refined_for(poses[:2], 2), threaded.refined_for(poses[:2], 2)
    assert rs.slabs > serial.slabs and rt.threads == 2
    _assert_same(rs, rt, scene, 8)


def test_the_pool_only_for_many_sums(monkeypatch):
    # the cup's convex part has 3 sums a slab (its time is numpy's, under the GIL): one thread;
    # the sawtooth's 700 a slab: the pool, for slabs and for a witness round's angles alike
    cup = SliceGraph(BUILDERS["cup"]()[0], 12, threads=2)
    assert cup.workers == 2 and cup._pool_size(90) == 1
    saw = SliceGraph(BUILDERS["sawtooth"]()[0], 12, threads=2)
    assert saw._pool_size(12) == 2 and saw._pool_size(_graph.PARALLEL_MIN - 1) == 1


def test_exact_free_batched_is_one_by_one(any_size):
    scene = BUILDERS["comb"]()[0]
    g = SliceGraph(scene, 30, threads=2, _cache={})
    h = SliceGraph(scene, 30, threads=1, _cache={})
    rng = np.random.default_rng(3)
    thetas = np.concatenate([g.edges[[0, 5, 11]], rng.uniform(0.0, 2.0 * np.pi, 13)])
    batched = g.exact_free_many(thetas)
    assert len(batched) == len(thetas)
    for t, poly in zip(thetas, batched):
        assert shapely.to_wkb(poly) == shapely.to_wkb(h.exact_free(float(t)))
    assert g.exact_free_many([thetas[4], thetas[4]])[1] is batched[4]      # cached
    assert g.exact_free_many([]) == []


def test_a_synthesis_with_one_thread_keeps_the_slices_in_one(monkeypatch, any_size):
    scene = _random_scene(4)
    seen = _pool_threads(monkeypatch)
    _graph._CACHE.clear()          # the slabs are built, not found in the cache of an earlier test
    one = synthesize(scene, samples=4000, seed=1, slices=40, threads=1)
    # not even the thread that builds the slices while the complex is built
    assert set(seen["slabs"] + seen["exact"] + seen["witness"]) == {"MainThread"} and len(seen["slabs"]) >= 1
    assert set(seen["sums"]) == {1}
    for k in seen:
        seen[k].clear()
    _graph._CACHE.clear()
    two = synthesize(scene, samples=4000, seed=1, slices=40, threads=2)
    assert _in_pool(seen["slabs"]) >= 4
    assert [c.energy for c in one.cages] == [c.energy for c in two.cages]
    assert np.array_equal(np.array([c.pose for c in one.cages]), np.array([c.pose for c in two.cages]))


def test_workers_follow_the_thread_count():
    assert _graph.slice_workers(1) == 1 and _graph.slice_workers(2) == 2
    assert 1 <= _graph.slice_workers(0) <= _graph.MAX_SLICE_THREADS
    assert _graph.slice_workers(1000) == _graph.MAX_SLICE_THREADS
    assert SliceGraph(BUILDERS["cup"]()[0], 12, threads=1).workers == 1
