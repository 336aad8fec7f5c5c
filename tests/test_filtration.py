"""Soundness of the triangle values: never above P at any collision-free point of the triangle."""
import numpy as np
import pytest
import shapely

from ebcage import _core
from ebcage.library import scenes
from ebcage.synthesis import CageComplex


def rows_of(tets):
    """Face rows (triangle opposite vertex j, then vertex j) of the tetrahedra, j = 0..3."""
    from ebcage.synthesis.filtration import _FACE_ROWS
    return np.ascontiguousarray(tets[:, _FACE_ROWS].reshape(-1, 4), dtype=np.int32)


def bary_grid(k):
    i, j = np.meshgrid(np.arange(k + 1), np.arange(k + 1), indexing="ij")
    keep = i + j <= k
    a, b = i[keep] / k, j[keep] / k
    return np.column_stack([1 - a - b, a, b])


def face_points(tri, k):
    return bary_grid(k) @ tri


def random_case(rng):
    pts = rng.uniform(0, 1, (4, 3))
    radii = rng.uniform(0.05, 0.7, 4)
    g = rng.normal(size=2)
    if rng.random() < 0.15:
        g[:] = 0.0  # constant potential
    return pts, radii, g


def test_sharp_value_below_dense_minimum(rng):
    k = 120
    bary = bary_grid(k)
    above_vertex_min = 0
    for case in range(300):
        pts, radii, g = random_case(rng)
        tets = np.array([[0, 1, 2, 3]], dtype=np.int32)
        fv = _core.triangle_values_sharp(pts, radii, g[0], g[1], rows_of(tets))
        for j in range(4):
            idx = [v for v in range(4) if v != j]
            tri = pts[idx]
            x = bary @ tri
            free = np.ones(len(x), bool)
            for v in idx:
                free &= np.linalg.norm(x - pts[v], axis=1) > radii[v]
            P = x[:, :2] @ g
            vmin = (tri[:, :2] @ g).min()
            if free.any():
                m = P[free].min()
                assert fv[j] <= m + 1e-12, (case, j)
                # and it is tight up to the grid resolution
                h = np.linalg.norm(tri - tri.mean(0), axis=1).max() * 2 / k
                assert fv[j] >= m - 2 * h * np.linalg.norm(g) - 1e-12
                above_vertex_min += fv[j] > vmin + 1e-9
            assert fv[j] >= vmin - 1e-12
    assert above_vertex_min > 100  # the rule is sharper than the vertex minimum


def test_cone_value_below_dense_minimum_outside_cones(rng):
    k = 80
    bary = bary_grid(k)
    for case in range(200):
        pts, radii, g = random_case(rng)
        lam = rng.uniform(0.5, 2.0)
        reach = radii * np.sqrt(1 + 1 / lam ** 2)
        tets = np.array([[0, 1, 2, 3]], dtype=np.int32)
        fv = _core.triangle_values_cone(pts, reach, lam, g[0], g[1], rows_of(tets), 6)
        sharp = _core.triangle_values_sharp(pts, radii, g[0], g[1], rows_of(tets))
        for j in range(4):
            idx = [v for v in range(4) if v != j]
            x = bary @ pts[idx]
            free = np.ones(len(x), bool)
            for v in range(4):  # the cone rule may use all four vertices of the tetrahedron
                d = np.hypot(x[:, 0] - pts[v, 0], x[:, 1] - pts[v, 1]) + np.abs(x[:, 2] - pts[v, 2]) / lam
                free &= d >= reach[v]
            if free.any():
                assert fv[j] <= (x[free, :2] @ g).min() + 1e-12, (case, j)
            assert fv[j] >= sharp[j] - 1e-15  # never worse than the ball rule


@pytest.mark.parametrize("name", ["cup", "v-gravity"])
def test_face_values_below_potential_of_collision_free_poses(name):
    """End to end against exact geometry: points of the dual graph's walls that are collision-free
    poses of the real scene (shapely) are never below the wall's value."""
    scene = scenes.load(name)
    cc = CageComplex(scene, samples=20_000, seed=3)
    rng = np.random.default_rng(0)
    gradient = scene.gradient()
    for rule in ("cone", "sharp"):
        filt, _, _ = cc.persistence(gradient, rule)
        finite = np.flatnonzero(np.isfinite(filt.edge_value))
        pick = rng.choice(finite, size=min(400, len(finite)), replace=False)
        bary = bary_grid(6)
        grip = shapely.union_all([shapely.Polygon(g) for g in scene.gripper])
        worst = np.inf
        for e in pick:
            t = cc.complex.tets[cc.graph.node_tet[cc.graph.edge_node[e]]]
            tri = cc.lifted.points[np.delete(t, cc.graph.edge_face[e])]
            x = bary @ tri
            poses = np.column_stack([x[:, :2], x[:, 2] / (cc.lam * scene.rho)])
            polys = shapely.polygons([scene.object_at(q) for q in poses])
            free = shapely.area(shapely.intersection(polys, grip)) <= 1e-12 * scene.object_diameter ** 2
            if free.any():
                slack = (x[free, :2] @ np.asarray(gradient)).min() - filt.edge_value[e]
                worst = min(worst, slack)
        assert worst >= -1e-12, rule
