"""Vectorised point location (CageComplex.nodes_at, RegularComplex.locate_many) and the
core's translation-class key, against independent references: barycentric coordinates,
the scalar CGAL locate, and the key recomputed here in NumPy.
"""

import numpy as np
import pytest

from ebcage import _core
from ebcage.errors import ParameterError
from ebcage.library import scenes
from ebcage.synthesis import CageComplex
from ebcage.synthesis.lifting import lifted_to_pose


def reference_keys(tets, samples, copies):
    """The translation-class key written out independently: sorted (sample, copy - anchor)
    codes, anchor = copy of the vertex with the smallest (sample, copy)."""
    R = copies
    tets = np.asarray(tets, dtype=np.int64)
    sample, copy = tets % samples, tets // samples - R
    lexi = sample * (2 * R + 1) + (copy + R)
    anchor = copy[np.arange(len(tets)), np.argmin(lexi, axis=1)]
    return np.sort(sample * (4 * R + 3) + (copy - anchor[:, None] + 2 * R + 1), axis=1)


def barycentric(points, corners):
    """Barycentric coordinates (n, 4) of points (n, 3) in tetrahedra (n, 4, 3)."""
    t = np.transpose(corners[:, 1:] - corners[:, :1], (0, 2, 1))
    lam = np.linalg.solve(t, (points - corners[:, 0])[:, :, None])[:, :, 0]
    return np.column_stack([1 - lam.sum(axis=1), lam])


def lifted(cc, poses):
    z = cc.lam * cc.scene.rho * np.mod(poses[:, 2], 2 * np.pi)
    return np.column_stack([poses[:, 0], poses[:, 1], z])


def random_poses(cc, n, seed):
    """Poses over the box of the colliding samples, theta also outside [0, 2 pi)."""
    rng = np.random.default_rng(seed)
    lo, hi = cc.lifted.points[:, :2].min(axis=0), cc.lifted.points[:, :2].max(axis=0)
    return np.column_stack([rng.uniform(lo[0], hi[0], n), rng.uniform(lo[1], hi[1], n),
                            rng.uniform(-1.0, 2 * np.pi + 1.0, n)])


@pytest.fixture(scope="module", params=[("cup", True), ("cup", False), ("ring-spin", True),
                                        ("ring-spin", False)], ids=lambda p: f"{p[0]}-{p[1]}")
def complex_(request):
    name, periodic = request.param
    return CageComplex(scenes.load(name), samples=20_000, seed=3, periodic=periodic)


def test_locate_many_returns_a_containing_cell(complex_):
    cc = complex_
    poses = random_poses(cc, 400, 1)
    pts = lifted(cc, poses)
    cells = cc.complex.core.locate_many(pts, 0)
    assert cells.dtype == np.int32 and cells.shape == (400,)
    scalar = np.array([cc.complex.core.locate(*p) for p in pts])
    np.testing.assert_array_equal(cells, scalar)
    inside = cells >= 0
    assert inside.sum() > 100
    corners = cc.lifted.points[cc.complex.tets[cells[inside]]]
    assert (barycentric(pts[inside], corners) >= -1e-9).all()
    # points outside the hull of the lifted stack are reported as -1
    far = pts.copy()
    far[:, 0] += 100 * cc.scene.half_width
    assert (cc.complex.core.locate_many(far, 0) == -1).all()


def test_locate_many_does_not_depend_on_threads(complex_):
    cc = complex_
    pts = lifted(cc, random_poses(cc, 3000, 2))
    one = cc.complex.core.locate_many(pts, 1)
    np.testing.assert_array_equal(one, cc.complex.core.locate_many(pts, 2))
    np.testing.assert_array_equal(one, cc.complex.core.locate_many(pts[::-1].copy(), 2)[::-1])


def test_locate_on_a_vertex_picks_the_lowest_incident_cell(complex_):
    cc = complex_
    tets = cc.complex.tets
    v = int(tets[len(tets) // 2, 0])
    cell = cc.complex.core.locate(*cc.lifted.points[v])
    incident = np.flatnonzero((tets == v).any(axis=1))
    if len(incident) and cc.complex.core.n_vertices == cc.complex.core.n_points:
        assert cell == incident.min()


def test_class_keys_match_the_reference_and_the_dual_graph(complex_):
    cc = complex_
    tets = cc.complex.tets
    np.testing.assert_array_equal(cc._class_keys(tets), reference_keys(tets, cc.lifted.samples, cc.copies))
    if not cc.periodic:
        return
    g = cc.graph
    node_keys = cc._class_keys(tets[g.node_tet])
    assert len(np.unique(node_keys, axis=0)) == len(node_keys)
    # an edge to another node joins a neighbour tetrahedron that is a translate of that node's
    joined = np.flatnonzero(g.edge_other >= 0)
    assert len(joined) > 0
    nb = cc.complex.neighbors[g.node_tet[g.edge_node[joined]], g.edge_face[joined]]
    np.testing.assert_array_equal(cc._class_keys(tets[nb]), node_keys[g.edge_other[joined]])


def test_nodes_at_agrees_with_a_per_pose_reference(complex_):
    cc = complex_
    poses = random_poses(cc, 300, 4)
    nodes, certified = cc.nodes_at(poses)
    assert nodes.shape == certified.shape == (300,) and certified.dtype == bool
    g = cc.graph
    node_keys = {tuple(k): i for i, k in enumerate(reference_keys(cc.complex.tets[g.node_tet],
                                                                   cc.lifted.samples, cc.copies).tolist())}
    expected = []
    for p in lifted(cc, poses):
        cell = cc.complex.core.locate(*p)
        if cell < 0:
            expected.append((-1, False))
        elif not cc.periodic:
            hit = np.flatnonzero(g.node_tet == cell)
            expected.append((int(hit[0]), True) if len(hit) else (-1, False))
        else:
            key = tuple(reference_keys(cc.complex.tets[[cell]], cc.lifted.samples, cc.copies)[0].tolist())
            node = node_keys.get(key, -1)
            expected.append((node, bool(node >= 0 and g.node_certified[node])))
    np.testing.assert_array_equal(nodes, [e[0] for e in expected])
    np.testing.assert_array_equal(certified, [e[1] for e in expected])
    assert (nodes >= 0).sum() > 20
    for k in range(0, 300, 37):
        assert cc.node_at(poses[k]) == expected[k]


def test_nodes_at_finds_the_node_of_each_centroid(complex_):
    cc = complex_
    corners = cc.lifted.points[cc.complex.tets[cc.graph.node_tet]]
    centroid = corners.mean(axis=1)
    if not cc.periodic:  # the plain stack's nodes of the middle copy
        keep = (centroid[:, 2] >= 0) & (centroid[:, 2] < cc.lifted.height)
    else:
        keep = np.ones(len(centroid), dtype=bool)
    poses = lifted_to_pose(centroid, cc.lam, cc.scene.rho)
    # back in the centroid's copy, the round trip through theta moved the point by rounding
    # only: keep the centroids that are still clearly inside their tetrahedron
    back = lifted(cc, poses)
    h = cc.lifted.height
    back[:, 2] += np.round((centroid[:, 2] - back[:, 2]) / h) * h
    inside = (barycentric(back, corners) > 1e-9).all(axis=1)
    which = np.flatnonzero(keep & inside)
    assert len(which) > 0.9 * keep.sum() > 100
    nodes, _ = cc.nodes_at(poses[which])
    np.testing.assert_array_equal(nodes, which)


def test_nodes_at_rejects_bad_shapes(complex_):
    with pytest.raises(ParameterError, match="poses"):
        complex_.nodes_at(np.zeros((3, 2)))
    with pytest.raises(ParameterError, match="poses"):
        complex_.nodes_at([[0.0, 0.0, np.nan]])
    empty_nodes, empty_cert = complex_.nodes_at(np.zeros((0, 3)))
    assert len(empty_nodes) == len(empty_cert) == 0


def test_class_keys_checks_indices():
    with pytest.raises(ValueError):
        _core.class_keys(np.array([[0, 1, 2, 99]], dtype=np.int32), 10, 1)
