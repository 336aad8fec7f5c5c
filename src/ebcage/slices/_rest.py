"""Resting poses on the exact free translations: cage candidates constructed, not guessed.

At one angle theta the translations at which the part misses the gripper form a polygon (the
box minus the Minkowski sums g + (-p) of the convex pieces; :meth:`SliceGraph.exact_free`).
A linear potential P has its local minima over that polygon at vertices whose two neighbours
along the boundary are not lower: the part lying at the bottom of a cavity (under gravity the
lowest vertex of each pocket, under a push the vertex farthest along the push).  Those vertices,
pulled a little into the polygon and tested exactly, are where a part comes to rest; each one's
energy is the slice graph's certified lower bound at that pose (sound whatever the pose), so a
candidate can only be worth less than it looks, never more.

The same construction gives witnesses in any region of the configuration space: the vertices of
the free polygon inside that region (:func:`free_vertex_poses`), e.g. the region of a void of
the sampled complex where no sampled point was found free.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Callable, Dict, List, Sequence, Tuple

import numpy as np

from ..tolerances import COORDINATE_RTOL, DEGENERATE_BISECTOR, REST_PULL_FRACTIONS, TINY_POSITIVE

if TYPE_CHECKING:  # pragma: no cover
    from ._graph import SliceGraph

__all__ = ["boundary_vertices", "boundary_vertices_of", "free_vertex_poses", "resting_poses", "rest_cages",
           "void_angles"]

#: How far a vertex of the free polygon is pulled into it before the exact test, in units of
#: the box's size: the first step at which the pose is free counts (the contact itself touches).
PULL_STEPS = REST_PULL_FRACTIONS


def boundary_vertices(free: object, gradient: Tuple[float, float], minima_only: bool,
                      box_lo: np.ndarray, box_hi: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Vertices of the free polygon's rings (none on the box: that is the outside) and a unit
    direction into the polygon at each (the sum of its two edges' inward normals).  With
    ``minima_only``, only the local minima of P over the polygon: convex corners whose two
    neighbours along the boundary are not lower.

    Examples
    --------
    >>> import shapely
    >>> pocket = shapely.box(-0.5, -0.8, 0.5, 0.9)     # the free translations inside a cup
    >>> xy, inward = boundary_vertices(pocket, (0.0, 1.0), True, np.array([-1, -1]), np.array([1, 1]))
    >>> xy.tolist()                                   # its two lowest corners: resting on the floor
    [[0.5, -0.8], [-0.5, -0.8]]
    >>> inward.round(3).tolist()
    [[-0.707, 0.707], [0.707, 0.707]]
    """
    xy, inward, _ = boundary_vertices_of([free], gradient, minima_only, box_lo, box_hi)
    return xy, inward


def boundary_vertices_of(frees: Sequence[object], gradient: Tuple[float, float], minima_only: bool,
                         box_lo: np.ndarray, box_hi: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`boundary_vertices` of each of several free polygons at once (every ring of every
    polygon in one pass): the vertices, their inward directions, and the polygon of each (its
    index in ``frees``); in the order of the polygons, of their rings and of the rings' vertices.
    """
    import shapely
    a, b = gradient
    oriented = shapely.orient_polygons(np.asarray(list(frees) if len(frees) else [], dtype=object),
                                       exterior_cw=False)                                  # interior to the left
    polys, poly_of = shapely.get_parts(oriented, return_index=True)
    rings, ring_poly = shapely.get_rings(polys, return_index=True)
    coords, ring_of = shapely.get_coordinates(rings, return_index=True)
    count = np.bincount(ring_of, minlength=len(rings))
    start = np.concatenate([[0], np.cumsum(count)])[:-1]
    # each ring without its closing vertex, and only rings of at least three vertices
    n = np.maximum(count - 1, 0)
    use = n >= 3
    n, start, owner = n[use], start[use], poly_of[ring_poly[use]]
    if not len(n):
        return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0, np.int64)
    first = np.repeat(np.cumsum(n) - n, n)            # each vertex's ring's first row (output rows)
    pos = np.arange(len(first)) - first                # its place in its ring
    ring_n = np.repeat(n, n)
    v = coords[np.repeat(start, n) + pos]
    nxt = first + (pos + 1) % ring_n
    prv = first + (pos - 1) % ring_n
    d = v[nxt] - v                                     # edge i: v_i -> v_i+1
    normal = np.column_stack([-d[:, 1], d[:, 0]])      # left: into the free polygon
    normal /= np.maximum(np.hypot(normal[:, 0], normal[:, 1]), TINY_POSITIVE)[:, None]
    inward = normal + normal[prv]                      # edges i - 1 and i meet at v_i
    size = np.hypot(inward[:, 0], inward[:, 1])
    inward = np.where(size[:, None] > DEGENERATE_BISECTOR, inward / np.maximum(size, TINY_POSITIVE)[:, None], normal)
    keep = ~(np.any(v == box_lo, axis=1) | np.any(v == box_hi, axis=1))
    if minima_only:   # convex corners of the free polygon (a reflex one lets the part sink further)
        dp = d[prv]
        turn = dp[:, 0] * d[:, 1] - dp[:, 1] * d[:, 0]
        keep &= turn > 0.0
        p = a * v[:, 0] + b * v[:, 1]
        reach = np.maximum.reduceat(np.abs(v).max(axis=1), np.cumsum(n) - n)      # per ring
        tol = COORDINATE_RTOL * (abs(a) + abs(b)) * np.maximum(1.0, np.repeat(reach, n))
        keep &= (p <= p[prv] + tol) & (p <= p[nxt] + tol)
    return v[keep], inward[keep], np.repeat(owner, n)[keep].astype(np.int64)


def free_vertex_poses(xy: np.ndarray, inward: np.ndarray, theta: "float | np.ndarray", scale: float,
                      collision_free: Callable[[np.ndarray], np.ndarray]) -> Tuple[np.ndarray, np.ndarray]:
    """Poses (m, 3) at the vertices ``xy`` pulled along ``inward`` by the first of
    :data:`PULL_STEPS` (times ``scale``) at which the exact test finds them free, at the angle(s)
    ``theta``; and the vertex of each.  One exact query for all.
    """
    n = len(xy)
    if not n:
        return np.zeros((0, 3)), np.zeros(0, np.int64)
    th = np.broadcast_to(np.asarray(theta, float), (n,))
    steps = np.asarray(PULL_STEPS) * scale
    q = np.concatenate([np.column_stack([xy + s * inward, th]) for s in steps])
    free = collision_free(q).reshape(len(steps), n)
    ok = free.any(axis=0)
    first = np.argmax(free, axis=0)
    rows = first[ok] * n + np.flatnonzero(ok)
    return q[rows], np.flatnonzero(ok)


def void_angles(graph: "SliceGraph", voids: np.ndarray, most: int = 24) -> np.ndarray:
    """Angles at which to look for the resting poses of the given outermost voids (their elder
    nodes): both ends of the slabs holding the voids' lowest nodes (those in the lowest quarter
    of each void's range of potential, lowest first, at most ``most`` slabs a void), and the
    angles inside those slabs at which an edge of the part lies parallel to one of the gripper's
    (where a part lies flat on a face: :func:`~ebcage.slices.alignment_angles`).
    """
    from ._free import alignment_angles
    nv = graph.n_vertex_nodes
    level = graph.pairs.escape_level[:nv]
    value = graph.node_value[:nv]
    slabs = []
    for v in np.asarray(voids, np.int64):
        top, bottom = float(graph.pairs.escape_level[v]), float(graph.node_value[v])
        reach = bottom + 0.25 * (top - bottom) if math.isfinite(top) else math.inf
        nodes = np.flatnonzero((level == top) & (value <= reach))
        nodes = nodes[np.argsort(value[nodes], kind="stable")]
        mine = graph.node_slab[nodes]
        _, first = np.unique(mine, return_index=True)
        slabs.append(mine[np.sort(first)][:most])
    if not slabs:
        return np.zeros(0)
    chosen = np.unique(np.concatenate(slabs))
    lo, hi = graph.edges[chosen], graph.edges[chosen + 1]
    flat = alignment_angles(graph.scene)
    inside = (flat[:, None] >= lo[None, :]) & (flat[:, None] <= hi[None, :])
    angles = np.concatenate([lo, hi, flat[inside.any(axis=1)]])
    return np.unique(np.mod(angles, 2.0 * math.pi))


def resting_poses(graph: "SliceGraph", angles: np.ndarray) -> np.ndarray:
    """Collision-free poses (m, 3) at the local minima of the potential on the exact free
    translations at each of ``angles`` (see the module docstring), angle by angle.
    """
    per = _resting_at(graph, np.asarray(angles, float))
    return np.concatenate(per) if per else np.zeros((0, 3))


def _resting_at(graph: "SliceGraph", angles: np.ndarray) -> List[np.ndarray]:
    """The resting poses at each angle, kept in the graph's geometry cache per angle and
    potential (they depend on neither the slabs nor the voids asked for); the angles not kept
    yet are searched together, one exact query for all.
    """
    gx, gy = graph.scene.gradient()
    gradient = (float(gx), float(gy))
    cache = graph._cache
    keys = [("rest", float(t), gradient) for t in angles]
    todo = [i for i, k in enumerate(keys) if k not in cache]
    if todo:
        scale = float(np.max(graph.box_hi - graph.box_lo))
        frees = graph.exact_free_many([float(angles[i]) for i in todo])
        xy, inward, which = boundary_vertices_of(frees, gradient, True, graph.box_lo, graph.box_hi)
        poses, vertex = free_vertex_poses(xy, inward, angles[todo][which], scale, graph._collision_free)
        at = which[vertex]
        for j, i in enumerate(todo):
            cache[keys[i]] = poses[at == j]
    return [cache[k] for k in keys]


def _rest_table(graph: "SliceGraph", angles: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The resting poses at ``angles`` with, per pose, its void and certified energy in this
    graph (both per pose, kept per angle on the graph).
    """
    angles = np.asarray(angles, float)
    per = _resting_at(graph, angles)
    memo: Dict[float, Tuple[np.ndarray, np.ndarray]] = graph.__dict__.setdefault("_rest_memo", {})
    todo = [i for i, t in enumerate(angles.tolist()) if t not in memo]
    if todo:
        q = np.concatenate([per[i] for i in todo])
        voids = graph.voids_of(q) if len(q) else np.zeros(0, np.int64)
        energy = graph.lower_bound(q) if len(q) else np.zeros(0)
        split = np.cumsum([len(per[i]) for i in todo])[:-1]
        for i, v, u in zip(todo, np.split(voids, split), np.split(energy, split)):
            memo[float(angles[i])] = (v, u)
    if not len(angles):
        return np.zeros((0, 3)), np.zeros(0, np.int64), np.zeros(0)
    rows = [memo[t] for t in angles.tolist()]
    return (np.concatenate(per), np.concatenate([v for v, _ in rows]), np.concatenate([u for _, u in rows]))


def rest_cages(graph: "SliceGraph", held: Dict[int, float], threshold: float = 0.0, most: int = 16
               ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Resting poses as cages of the graph's outermost voids: for each of the ``most`` deepest
    (escape level minus lowest node) that is not a complete cage already held (``held``: void ->
    best energy reported there), its resting pose of highest certified energy, if that beats
    what is held.

    Returns (poses (n, 3), energies (the graph's lower bounds there), voids), highest energy first.
    """
    p = graph.pairs
    outer = (p.persistence > threshold) & (p.birth >= p.escape_level[p.node])
    depth = np.where(outer, p.escape_level[p.node] - graph.node_value[p.node], -np.inf)
    want = [i for i in np.flatnonzero(outer) if held.get(int(p.node[i]), 0.0) != math.inf]
    want = sorted(want, key=lambda i: -depth[i])[:most]
    empty = (np.zeros((0, 3)), np.zeros(0), np.zeros(0, np.int64))
    if not want:
        return empty
    targets = p.node[np.asarray(want, np.int64)]
    poses, voids, energy = _rest_table(graph, void_angles(graph, targets))
    if not len(poses):
        return empty
    wanted = set(targets.tolist())
    best: Dict[int, int] = {}
    for k, (v, u) in enumerate(zip(voids.tolist(), energy.tolist())):
        if v in wanted and u > threshold and u > held.get(v, -1.0) and (v not in best or u > energy[best[v]]):
            best[v] = k
    rows = np.asarray(sorted(best.values(), key=lambda k: -energy[k]), np.int64)
    return poses[rows], energy[rows], voids[rows]
