"""Baseline: the EBCS-2D persistence and extraction written with GUDHI, as a Python user would.

The same lifted weighted points as ebcage (same samples, seed and lift), then

1. ``gudhi.AlphaComplex(points, weights)`` and its simplex tree: the regular triangulation
   and the alpha = 0 shape A (simplices with alpha^2 <= 0);
2. the tetrahedra and the triangles of A read out of that tree;
3. a new ``SimplexTree`` carrying our decreasing filtration in GUDHI's increasing order
   (values negated; A, vertices and edges at a very low value ``LOW``), filled with the
   vectorised ``insert_batch``; the triangle values are ebcage's own kernel
   (:func:`ebcage.synthesis.filtration.face_values`), a tetrahedron's value is the minimum of P over
   its vertices, exactly as in ebcage;
4. ``compute_persistence`` and the H2 pairs;
5. extraction of the best energy for the NON-periodic pipeline (GUDHI has no periodic
   identification): the void of an H2 pair of birth b is the connected component of its
   dying tetrahedron (from ``persistence_pairs``) in the dual graph of the tetrahedra
   joined through triangles of value below b, found by a breadth-first search; its best
   pose is its lowest-potential collision-free point: a tetrahedron centroid
   (``scene.collision_free``) or, where a centroid of the middle copy collides, the lowest
   free one of ebcage's witness candidates (:func:`ebcage.synthesis.lifting.witness_points`, tested
   exactly); the pose's energy is the level at which its tetrahedron joins the outside
   (minimax over paths, from scipy's minimum spanning tree: independent of ebcage's
   union-find) minus its potential, reported when the void cages it (b above it) and its
   centroid lies in the middle copy of the stack, as ``ebcage.synthesize(...,
   periodic=False)`` does.  Every pair is examined (a pose's energy can exceed b - d).
"""

from __future__ import annotations

import time
from typing import Dict, Tuple

import numpy as np

LOW = -1e6  # stands for "+inf in our decreasing filtration" in GUDHI's increasing one


def face_keys(tri: np.ndarray, n: int) -> np.ndarray:
    """Integer key of sorted vertex triples (n^3 must fit in int64)."""
    t = tri.astype(np.int64)
    return (t[..., 0] * n + t[..., 1]) * n + t[..., 2]


def escape_levels(nb: np.ndarray, fv: np.ndarray, tv: np.ndarray) -> np.ndarray:
    """Per tetrahedron, the lowest level at which it joins the outside: the minimax, over paths of
    face-adjacent tetrahedra to the outside, of the face and tetrahedron values met (+inf: never).
    Minimax paths run along a minimum spanning tree (scipy), so it is the largest weight on the
    tree path to the outside node.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order, minimum_spanning_tree

    m = len(tv)
    src = np.repeat(np.arange(m), 4)
    dst = nb.reshape(-1)
    w = np.maximum(fv.reshape(-1), tv[src])
    w = np.where(dst < m, np.maximum(w, tv[np.minimum(dst, m - 1)]), w)
    keep = np.isfinite(w) & ((dst == m) | (src < dst))  # each inner face once
    src, dst, w = src[keep], dst[keep], w[keep]
    if len(w) == 0:
        return np.full(m, np.inf)
    # scipy takes a zero weight as no edge: shift every weight to >= 1 (the order is what counts)
    lo = float(w.min())
    graph = coo_matrix((w - lo + 1.0, (src, dst)), shape=(m + 1, m + 1)).tocsr()
    tree = minimum_spanning_tree(graph)
    tree = (tree + tree.T).tocsr()
    order, pred = breadth_first_order(tree, m, directed=False, return_predecessors=True)
    level = np.full(m + 1, np.inf)
    level[m] = -np.inf
    up = np.full(m + 1, m)
    reached = order[1:]
    up[reached] = pred[reached]
    level[reached] = np.asarray(tree[reached, pred[reached]]).ravel() + lo - 1.0
    for _ in range(int(np.ceil(np.log2(m + 2))) + 1):  # pointer jumping: the max over the tree path
        level = np.maximum(level, level[up])
        up = up[up]
    return level[:m]


def run(scene, lifted, middle: Tuple[float, float], threads: int = 0) -> Dict:
    """The GUDHI pipeline on ``lifted``; returns timings, sizes, the H2 diagram and the best energy."""
    import gudhi

    from ebcage.synthesis.filtration import face_values
    from ebcage.synthesis.lifting import lifted_to_pose, witness_points

    t: Dict[str, float] = {}
    n = len(lifted.points)
    if n >= 2_000_000:
        raise ValueError("face keys need fewer than 2M lifted points")
    gradient = scene.gradient()
    a, b = gradient

    t0 = time.perf_counter()
    ac = gudhi.AlphaComplex(points=lifted.points, weights=lifted.weights)
    st = ac.create_simplex_tree()
    t["alpha_complex"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    tets, tet_alpha, tri_a = [], [], []
    for s, f in st.get_simplices():
        if len(s) == 4:
            tets.append(s)
            tet_alpha.append(f)
        elif len(s) == 3 and f <= 0.0:
            tri_a.append(s)
    by_dim = list(st.num_simplices_by_dimension()) if hasattr(st, "num_simplices_by_dimension") else None
    del st, ac
    tets = np.sort(np.array(tets, dtype=np.int32).reshape(-1, 4), axis=1)
    tet_in_a = np.array(tet_alpha) <= 0.0
    tri_a = np.sort(np.array(tri_a, dtype=np.int64).reshape(-1, 3), axis=1)
    t["read_tree"] = time.perf_counter() - t0

    # our filtration: faces opposite vertex j of each tetrahedron, in sorted vertex order
    t0 = time.perf_counter()
    m = len(tets)
    faces = np.stack([np.delete(tets, j, axis=1) for j in range(4)], axis=1)  # (m, 4, 3), sorted
    fkey = face_keys(faces, n)
    akey = np.sort(face_keys(tri_a, n))
    pos = np.minimum(np.searchsorted(akey, fkey), max(len(akey) - 1, 0))
    face_in_a = (akey[pos] == fkey) if len(akey) else np.zeros(fkey.shape, bool)
    face_in_a |= tet_in_a[:, None]
    fv = face_values(tets, lifted, gradient, "sharp", threads)  # potential units, decreasing
    fv = np.where(face_in_a, np.inf, fv)
    vp = a * lifted.points[:, 0] + b * lifted.points[:, 1]
    tv = np.where(tet_in_a, np.inf, vp[tets].min(axis=1))
    t["filtration_values"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    st2 = gudhi.SimplexTree()
    edges = np.concatenate([tets[:, [i, j]] for i in range(4) for j in range(i + 1, 4)])
    st2.insert_batch(edges.T, np.full(len(edges), LOW))
    del edges
    tri_flat = faces.reshape(-1, 3)
    st2.insert_batch(tri_flat.T, np.maximum(-fv.reshape(-1), LOW))
    st2.insert_batch(tets.T, np.maximum(-tv, LOW))
    t["simplex_tree"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    st2.compute_persistence(homology_coeff_field=2)
    pp = [(bs, ds) for bs, ds in st2.persistence_pairs() if len(bs) == 3]
    num_simplices = st2.num_simplices()
    vals = np.array([(st2.filtration(bs), st2.filtration(ds) if ds else -LOW) for bs, ds in pp]).reshape(-1, 2)
    death_tet = np.array([ds for _, ds in pp if ds], dtype=np.int64).reshape(-1, 4)
    has_death = np.array([bool(ds) for _, ds in pp], bool)
    del st2
    t["persistence"] = time.perf_counter() - t0
    birth, death = -vals[:, 0], -vals[:, 1]
    birth = np.where(birth >= -LOW / 2, np.inf, birth)  # born in A: a complete cage
    death = np.where(death >= -LOW / 2, np.inf, death)

    # extraction (non-periodic): the void of a pair is the component of its dying tetrahedron
    # among the tetrahedra joined through triangles below the birth level
    t0 = time.perf_counter()
    flat = fkey.reshape(-1)
    order_f = np.argsort(flat, kind="stable")
    sk = flat[order_f]
    tet_of = order_f // 4
    # neighbour across face j of tetrahedron i (m: the outside, beyond the convex hull)
    nb = np.full(4 * m, m, dtype=np.int64)
    twin = np.flatnonzero(sk[1:] == sk[:-1])
    nb[order_f[twin]] = tet_of[twin + 1]
    nb[order_f[twin + 1]] = tet_of[twin]
    nb = nb.reshape(m, 4)
    # index of each pair's dying tetrahedron, through its first face
    dt = np.full(len(pp), -1, dtype=np.int64)
    if len(death_tet):
        k3 = face_keys(np.sort(death_tet, axis=1)[:, :3], n)
        pos = np.searchsorted(sk, k3)
        c0 = tet_of[np.minimum(pos, len(sk) - 1)]
        c1 = tet_of[np.minimum(pos + 1, len(sk) - 1)]
        dts = np.sort(death_tet, axis=1)
        dt[has_death] = np.where((tets[c0] == dts).all(axis=1), c0, c1)
        assert (tets[dt[has_death]] == dts).all()
    # potential and collision status of every tetrahedron's centroid, once; where a centroid
    # of the middle copy collides, the lowest free point among ebcage's witness candidates
    zlo, zhi = middle
    cen_all = lifted.points[tets].mean(axis=1)
    free_all = scene.collision_free(lifted_to_pose(cen_all, lifted.lam, lifted.rho), threads)
    p_all = np.where(free_all, a * cen_all[:, 0] + b * cen_all[:, 1], np.inf)
    need = np.flatnonzero(~free_all & ~tet_in_a & (cen_all[:, 2] >= zlo) & (cen_all[:, 2] < zhi))
    cand = witness_points(lifted.points, lifted.radii, tets[need], gradient).reshape(-1, 3)
    test = np.flatnonzero(np.isfinite(cand[:, 0]))
    p_cand = np.full(len(cand), np.inf)
    free_c = scene.collision_free(lifted_to_pose(cand[test], lifted.lam, lifted.rho), threads)
    p_cand[test[free_c]] = a * cand[test[free_c], 0] + b * cand[test[free_c], 1]
    p_all[need] = p_cand.reshape(len(need), -1).min(axis=1)
    esc = escape_levels(nb, fv, tv)
    pers = birth - death
    order = np.argsort(-pers, kind="stable")
    stamp = np.zeros(m, dtype=np.int32)
    best_u, best_pair, examined = None, None, 0
    for gen, i in enumerate(order.tolist(), start=1):
        if not pers[i] > 0 or dt[i] < 0:
            continue
        examined += 1  # a pose's energy is its own escape level's, which can exceed b - d: no early stop
        lev = float(birth[i])
        # breadth-first search of the void from its dying tetrahedron
        start = int(dt[i])
        stamp[start] = gen
        stack, best_p, best_t = [start], np.inf, -1
        while stack:
            x = stack.pop()
            if p_all[x] < best_p:
                best_p, best_t = float(p_all[x]), x
            for y, val in zip(nb[x].tolist(), fv[x].tolist()):
                if val < lev:
                    if y == m:
                        raise RuntimeError("a void reaches the outside: the filtration is not what it seems")
                    if stamp[y] != gen:
                        stamp[y] = gen
                        stack.append(y)
        if best_t < 0 or not (zlo <= cen_all[best_t, 2] < zhi):
            continue  # no free centroid, or its translate in the middle copy is the one reported
        if not lev - best_p > 0:
            continue  # the void does not cage its best pose (it lies above the birth)
        u = float(esc[best_t] - best_p)  # the level at which the pose's tetrahedron joins the outside
        if u > 0 and (best_u is None or u > best_u):
            best_u, best_pair = u, (lev, float(death[i]))
    t["extraction"] = time.perf_counter() - t0
    t["total"] = sum(t.values())
    return {"timings": t, "tetrahedra": int(m), "simplices": int(num_simplices), "by_dim": by_dim,
            "pairs_h2": int(len(pp)), "examined_pairs": examined,
            "best_energy": best_u, "best_pair": best_pair,
            "diagram": (birth, death)}
