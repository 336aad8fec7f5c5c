"""H2 persistence and the alpha = 0 complex against GUDHI on random weighted points."""
import numpy as np
import pytest

gudhi = pytest.importorskip("gudhi")

from ebcage.synthesis.complex import build_complex, dual_graph  # noqa: E402
from ebcage.synthesis.filtration import filtration_values, void_pairs  # noqa: E402
from ebcage.synthesis.lifting import LiftedSamples  # noqa: E402

LOW = -1e6  # stands for "+inf in our decreasing filtration" in GUDHI's increasing one


def random_lifted(rng, n, rmax):
    pts = rng.uniform(0, 1, (n, 3))
    r = rng.uniform(0, rmax, n)
    return LiftedSamples(points=np.ascontiguousarray(pts), radii=r, samples=n, copies=0, lam=1.0, rho=1.0)


def faces_of(tets):
    """Unique triangles (sorted vertex triples) of the tetrahedra with their (tet, j) index."""
    tri = np.stack([np.delete(tets, j, axis=1) for j in range(4)], axis=1)  # (m, 4, 3)
    return np.sort(tri, axis=2)


def gudhi_h2(cx, lifted, fv_all, tet_value):
    """GUDHI persistence of the same filtration, negated into GUDHI's increasing order."""
    st = gudhi.SimplexTree()
    tets = cx.tets
    tri = faces_of(tets)
    n = len(lifted.points)
    for v in range(n):
        st.insert([v], LOW)
    edges = set()
    for a in range(4):
        for b in range(a + 1, 4):
            e = np.sort(tets[:, [a, b]], axis=1)
            edges.update(map(tuple, e.tolist()))
    for e in edges:
        st.insert(list(e), LOW)
    tri_val = {}
    for i in range(len(tets)):
        for j in range(4):
            t = tuple(tri[i, j].tolist())
            val = LOW if cx.face_in_alpha[i, j] else -fv_all[i, j]
            tri_val[t] = min(tri_val.get(t, np.inf), val)
    for t, v in tri_val.items():
        st.insert(list(t), v)
    for i in range(len(tets)):
        st.insert(tets[i].tolist(), LOW if cx.tet_in_alpha[i] else -tet_value[i])
    st.compute_persistence(homology_coeff_field=2, min_persistence=-1)
    iv = st.persistence_intervals_in_dimension(2)
    return iv


def ours_h2(cx, lifted, gradient, rule):
    g = dual_graph(cx, lifted, periodic=False)
    filt = filtration_values(g, cx, lifted, gradient, rule)
    pairs = void_pairs(g, filt, np.full(len(g.node_tet), np.inf))
    return g, filt, pairs


def as_multiset(birth, death, tol=1e-12):
    keep = birth - death > tol
    return sorted(zip(np.round(birth[keep], 10), np.round(death[keep], 10)))


@pytest.mark.parametrize("rule", ["sharp", "vertex", "cone"])
@pytest.mark.parametrize("seed, n", [(0, 300), (1, 800), (2, 2000)])
def test_h2_pairs_equal_gudhi(rule, seed, n):
    rng = np.random.default_rng(seed)
    lifted = random_lifted(rng, n, rmax=1.0 / n ** (1 / 3))
    cx = build_complex(lifted)
    gradient = tuple(rng.normal(size=2))
    g, filt, pairs = ours_h2(cx, lifted, gradient, rule)
    # GUDHI gets the value the dual graph used for each face (the cone value of a face depends
    # on which coface computed it; the plain graph has one edge per face)
    vp = gradient[0] * lifted.points[:, 0] + gradient[1] * lifted.points[:, 1]
    tet_value = vp[cx.tets].min(axis=1)
    fv_all = np.full((len(cx.tets), 4), np.inf)
    own = g.node_tet[g.edge_node]
    fv_all[own, g.edge_face] = filt.edge_value
    other = np.flatnonzero(g.edge_other >= 0)
    nb = cx.neighbors[own[other], g.edge_face[other]]
    mirror = np.argmax(cx.neighbors[nb] == own[other][:, None], axis=1)
    fv_all[nb, mirror] = filt.edge_value[other]
    iv = gudhi_h2(cx, lifted, fv_all, tet_value)
    g_birth, g_death = -iv[:, 0], -iv[:, 1]
    fin = g_birth < -LOW / 2
    ours_fin = ~pairs.complete
    assert as_multiset(pairs.birth[ours_fin], pairs.death[ours_fin]) == as_multiset(g_birth[fin], g_death[fin])
    # voids born inside the alpha shape: our complete cages
    complete = ~fin & (g_death < -LOW / 2)  # born in A, filled outside it
    assert sorted(np.round(pairs.death[pairs.complete], 10)) == sorted(np.round(g_death[complete], 10))
    assert np.count_nonzero(pairs.persistence > 1e-12) >= (1 if rule == "vertex" else 5)  # real voids


@pytest.mark.parametrize("seed", [3, 4])
def test_alpha_classification_equals_gudhi(seed):
    rng = np.random.default_rng(seed)
    lifted = random_lifted(rng, 1500, rmax=0.1)
    cx = build_complex(lifted)
    ac = gudhi.AlphaComplex(points=lifted.points, weights=lifted.weights, precision="exact")
    st = ac.create_simplex_tree()
    # GUDHI keeps the input index of each vertex
    shown = 0
    for i in range(len(lifted.points)):
        try:
            p = ac.get_point(i)
        except IndexError:  # hidden point
            continue
        assert np.allclose(p, lifted.points[i])
        shown += 1
    assert shown == cx.core.n_vertices
    g_tri, g_tet = set(), set()
    vertex_values = []
    for s, f in st.get_filtration():
        if len(s) == 1:
            vertex_values.append((s[0], f))
        if f > 0:
            continue
        if len(s) == 3:
            g_tri.add(tuple(sorted(s)))
        elif len(s) == 4:
            g_tet.add(tuple(sorted(s)))
    tri = faces_of(cx.tets)
    o_tri = {tuple(t) for t in tri[cx.face_in_alpha].tolist()}
    o_tet = {tuple(t) for t in np.sort(cx.tets[cx.tet_in_alpha], axis=1).tolist()}
    assert o_tet == g_tet and o_tri == g_tri
    assert len(o_tri) > 50 and len(o_tet) > 5
    # GUDHI did use the weights: vertex values are -r^2 at most in magnitude, some hidden
    idx = np.array([v for v, _ in vertex_values])
    vv = np.array([f for _, f in vertex_values])
    w = lifted.weights[idx]
    assert np.all(vv >= -w - 1e-12)
    assert np.count_nonzero(vv < 0) > len(vv) // 2
    assert np.count_nonzero(np.isclose(vv, -w, rtol=1e-9, atol=0)) > 0
    assert cx.hidden_points > 0


def test_periodic_quotient_counts_one_cage_per_class():
    """Periodic points (copies of one sample set) with one free tunnel along z: the tunnel wraps
    round the period.  The plain stack sees it as open at both ends (no void); the periodic
    quotient sees a closed tube around a free circle, i.e. one complete cage."""
    rng = np.random.default_rng(7)
    k, R = 4000, 2
    base = rng.uniform(0, 1, (k, 3))
    # carve a free tunnel parallel to z around (0.5, 0.5)
    d = np.hypot(base[:, 0] - 0.5, base[:, 1] - 0.5)
    base = base[d > 0.2]
    k = len(base)
    H = 1.0
    pts = np.concatenate([base + [0, 0, H * n] for n in range(-R, R + 1)])
    # radii: big enough to close the tube wall, never reaching into the tunnel axis
    r = np.tile(np.minimum(0.09, np.hypot(base[:, 0] - 0.5, base[:, 1] - 0.5) - 0.1), 2 * R + 1)
    lifted = LiftedSamples(points=np.ascontiguousarray(pts), radii=r, samples=k, copies=R, lam=1.0,
                           rho=H / (2 * np.pi))
    cx = build_complex(lifted)
    for periodic in (False, True):
        g = dual_graph(cx, lifted, periodic=periodic)
        filt = filtration_values(g, cx, lifted, (0.0, 0.0), "sharp")
        pairs = void_pairs(g, filt, np.zeros(len(g.node_tet)))
        cen = lifted.points[cx.tets[g.node_tet]].mean(axis=1)
        axis = (np.hypot(cen[:, 0] - 0.5, cen[:, 1] - 0.5) < 0.05) & (cen[:, 2] > 0) & (cen[:, 2] < H)
        assert np.count_nonzero(axis) > 10
        esc = pairs.escape_level[axis]
        if periodic:  # the tube closes on itself: a complete cage, found once
            assert np.all(np.isinf(esc))
            assert np.count_nonzero(pairs.complete) >= 1
        else:  # the finite stack is open at both ends
            assert np.all(np.isfinite(esc))
