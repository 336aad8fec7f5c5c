"""The union-find of the slices' graph reuses its sort orders across the witness rounds: given
orders give the sweep that sorts by itself, bit for bit, and an order that is not exactly the
(value, index) one is ignored, never trusted.
"""

import numpy as np
import pytest

from _scenes_quality import comb
from ebcage import _core
from ebcage.slices import SliceGraph

FIELDS = ("birth", "death", "node", "edge", "best", "escape_level", "parent", "merge_level")


def _fields(p):
    return {f: np.asarray(getattr(p, f)).copy() for f in FIELDS}


def _same(a, b):
    fa, fb = _fields(a), _fields(b)
    return all(np.array_equal(fa[f], fb[f]) for f in FIELDS)


def _random_graph(seed, n=3000, m=9000):
    rng = np.random.default_rng(seed)
    value = np.round(rng.normal(size=n), 1)                 # many ties
    node = rng.integers(0, n, m).astype(np.int32)
    other = rng.integers(-1, n, m).astype(np.int32)         # -1: the outside
    edge_value = np.where(rng.random(m) < 0.5, -np.inf, np.round(rng.normal(size=m), 1))
    edge_value[rng.random(m) < 0.05] = np.inf               # walls that never open
    cand = np.where(rng.random(n) < 0.3, value + rng.random(n), np.inf)
    return value, node, other, edge_value, cand


def _orders(value, node, other, edge_value):
    level = np.maximum(edge_value, value[node])
    level = np.where(other >= 0, np.maximum(level, value[np.maximum(other, 0)]), level)
    return (np.argsort(value, kind="stable").astype(np.int32), np.argsort(level, kind="stable").astype(np.int32))


@pytest.mark.parametrize("seed", range(4))
def test_given_orders_give_the_sorting_sweep(seed):
    value, node, other, edge_value, cand = _random_graph(seed)
    plain = _core.void_persistence(value, node, other, edge_value, cand)
    on, oe = _orders(value, node, other, edge_value)
    assert _same(plain, _core.void_persistence(value, node, other, edge_value, cand, on, oe))
    assert len(np.asarray(plain.birth)) > 10        # a sweep with voids, not an empty one


@pytest.mark.parametrize("seed", range(3))
def test_an_order_that_is_not_the_value_order_is_ignored(seed):
    value, node, other, edge_value, cand = _random_graph(seed)
    plain = _core.void_persistence(value, node, other, edge_value, cand)
    on, oe = _orders(value, node, other, edge_value)
    rng = np.random.default_rng(seed)
    ties = on.copy()
    k = int(np.flatnonzero(value[ties[:-1]] == value[ties[1:]])[0])    # two equal values: index order broken
    ties[[k, k + 1]] = ties[[k + 1, k]]
    repeated = oe.copy()
    repeated[1] = repeated[0]                                           # not a permutation
    for bad_nodes, bad_edges in ((rng.permutation(on), oe), (ties, oe), (on, repeated),
                                 (on, np.full_like(oe, len(oe)))):      # out of range
        out = _core.void_persistence(value, node, other, edge_value, cand, bad_nodes.astype(np.int32),
                                     bad_edges.astype(np.int32))
        assert _same(plain, out)
    with pytest.raises(ValueError, match="one index per node"):
        _core.void_persistence(value, node, other, edge_value, cand, on[:-1].copy(), oe)


def test_the_slice_graph_keeps_its_orders_and_its_pairs():
    scene, _ = comb()
    g = SliceGraph(scene, 24)
    on, oe = g._sweep_orders()
    assert g._sweep_orders()[0] is on                   # kept for the witness rounds' reruns
    cand = np.where(np.arange(len(g.node_value)) % 5 == 0, g.node_value + 1e-3, np.inf)
    value = np.ascontiguousarray(g.node_value)
    plain = _core.void_persistence(value, g._edge_node, g._edge_other, g._edge_value, cand)
    assert _same(plain, _core.void_persistence(value, g._edge_node, g._edge_other, g._edge_value, cand, on, oe))
