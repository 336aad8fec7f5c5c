"""Slices from inside: translations free at every angle of a slab, and escape routes through them.

The slices of :class:`~ebcage.slices.SliceGraph` hold every free pose (lower bounds).  Turned
around, the same graph gives paths: over a slab [a, b], each convex piece p of the part sweeps
a region inside the hull of its copies at a and b grown by its sagitta r (1 - cos((b - a) / 2))
(every point's arc lies within that of its chord), so a translation t outside the union of
g + (-swept p) grown by ``clearance`` (GEOS mitred buffers, which contain the round ones) keeps
the part at least ``clearance`` from the gripper at every angle of the slab.  Call that set F_k.
A path of the graph is then a motion: within a slab, straight translations along triangulation
edges of F_k at one angle of the slab; between slabs, a rotation at a vertex of F_k & F_k+1.
Slabs of zero width (an edge repeated) are the exact translation spaces at one angle: the start
angle and the angles at which an edge of the part lies parallel to an edge of the gripper, where
narrow slots open.

The route found is only a candidate: :func:`ebcage.escape.slice_route.slice_escape` certifies every
segment of it with the clearance rule before it counts as an upper bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Dict, List, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike

from .._checks import check_number
from ..errors import ParameterError
from ..tolerances import (
    ANGLE_KEY_QUANTUM,
    ENERGY_RTOL,
    ROUTE_EDGE_FLOOR_FRACTION,
    SWEEP_GROWTH_INFLATION,
    TURN_SNAP_FRACTION,
)
from ._graph import SliceGraph, _Shapes, _Slab, minkowski_sums

if TYPE_CHECKING:  # pragma: no cover
    from ..scene import Scene

__all__ = ["FreeSliceGraph", "SliceRoute", "alignment_angles"]


@dataclass(frozen=True)
class SliceRoute:
    """An escape route of a :class:`FreeSliceGraph`: ``poses`` (k, 3), theta unwrapped, from the
    start to a pose on the box around the reach; ``level`` the highest potential of its nodes;
    ``decisive`` the slabs of the nodes at that level (where finer slabs could lower it).
    """

    poses: np.ndarray
    level: float
    decisive: np.ndarray


class FreeSliceGraph(SliceGraph):
    """The slice graph of translations free at every angle of each slab (see the module docstring).

    Parameters
    ----------
    scene : Scene
    slabs : int or array_like
        The number of equal slabs, or non-decreasing edges from 0 to 2 pi (a repeated edge is a
        slab of zero width); no slab wider than pi / 2.
    clearance : float
        Least distance kept from the gripper at every point of every F_k.
    threads : int, optional
        Threads of the build (default and 0: the machine's cores; see :class:`SliceGraph`).

    Examples
    --------
    >>> from ebcage.library.scenes import cup_scene
    >>> s = cup_scene()
    >>> g = FreeSliceGraph(s, 64, clearance=1e-4)
    >>> r = g.route(np.array([0.0, 0.06, 0.0]))   # above the disk's resting pose
    >>> bool(s.mass * 9.81 * 0.11 <= r.level <= s.mass * 9.81 * 0.125)   # over the rim
    True
    """

    _zero_width = True
    _planned = False                    # its callers place the slabs (zero-width ones included)
    _exact_search = False               # no voids are read from these
    _nested_reuse = False               # a larger slab's (smaller) free slice would lose routes

    def __init__(self, scene: "Scene", slabs: "int | ArrayLike", clearance: float,
                 _cache: Optional[Dict] = None, threads: Optional[int] = None):
        self.clearance = check_number(clearance, "clearance", positive=True)
        super().__init__(scene, slabs, sub=1, _cache=_cache, threads=threads)
        if np.max(np.diff(self.edges)) > 0.5 * math.pi:
            raise ParameterError("slabs: FreeSliceGraph needs slabs no wider than pi / 2")

    @staticmethod
    def _gripper_pieces(scene: "Scene") -> List[np.ndarray]:
        return scene.gripper_pieces      # the true polygons: routes are certified against them

    @staticmethod
    def _part_pieces(scene: "Scene") -> List[np.ndarray]:
        return scene.object_pieces

    @classmethod
    def _shapes_of(cls, scene: "Scene") -> _Shapes:
        import shapely  # never simplified: routes are certified against the truth
        return _Shapes(shapely.Polygon(scene.local_polygon, list(scene.local_holes)), scene.object_pieces,
                       scene.gripper_pieces)

    def _fallback(self) -> object:
        import shapely
        return shapely.Polygon()        # a slice not triangulated holds no route

    def _check_outside(self, made: List[_Slab]) -> None:
        pass                            # an empty or clipped slice only loses routes

    def _value_margin(self) -> float:
        return 0.0                      # routes are certified afterwards; exact values

    def _finish_slabs(self, made: List[_Slab]) -> None:
        for sl in made:                 # no voids read from these: no witnesses
            sl.witness, sl.witness_triangle = np.zeros((0, 3)), np.zeros(0, np.int64)

    def _cache_key(self) -> Tuple:
        return super()._cache_key() + ("free", self.clearance,
                                       tuple(np.asarray(p).tobytes() for p in self._part_pieces(self.scene)))

    def _with_edges(self, edges: np.ndarray) -> "FreeSliceGraph":
        return FreeSliceGraph(self.scene, edges, self.clearance, _cache=self._cache, threads=self.threads)

    def _obstacles(self, lo: np.ndarray, hi: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Per slab and pair of convex pieces, the hull of g - (p at a and at b), grown by p's
        sagitta over the slab and the clearance: translations where the part comes closer.
        """
        import shapely
        pieces = [np.asarray(p, float) for p in self._part_pieces(self.scene)]
        radius = np.array([float(np.max(np.hypot(p[:, 0], p[:, 1]))) for p in pieces])
        clouds: List[np.ndarray] = []
        owner: List[int] = []
        grow: List[float] = []
        for j, (a, b) in enumerate(zip(lo, hi)):
            angles = [a] if b == a else [a, b]
            rot = [np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]]) for t in angles]
            for p, r in zip(pieces, radius):
                clouds.append(np.concatenate([p @ m.T for m in rot]))
                owner.append(j)
                grow.append(r * (1.0 - math.cos(0.5 * (b - a))) * (1.0 + SWEEP_GROWTH_INFLATION) + self.clearance)
        # every sum is kept (no culling): these obstacles must cover the true ones
        hulls, group, cloud = minkowski_sums(clouds, owner, len(lo), self._gripper, threads=self._core_threads)
        return shapely.buffer(hulls, np.asarray(grow)[cloud], join_style="mitre", mitre_limit=4.0), group

    # ------------------------------------------------------------------ routes
    @property
    def _box_size(self) -> float:
        return float(np.max(self.box_hi - self.box_lo))

    def _angle(self, k: int) -> float:
        return 0.5 * (self.edges[k] + self.edges[k + 1])

    def start_slab(self, theta: float) -> int:
        """The slab of zero width at ``theta`` (mod 2 pi) if there is one, else the slab holding it."""
        t = float(np.mod(theta, 2.0 * math.pi))
        zero = np.flatnonzero((self.edges[:-1] == self.edges[1:]) &
                              (np.abs(self.edges[:-1] - t) <= TURN_SNAP_FRACTION * 2.0 * math.pi))
        return int(zero[0]) if len(zero) else int(self.slab_of(np.array([t]))[0])

    def route(self, start: np.ndarray) -> Optional[SliceRoute]:
        """The route of least highest potential from ``start`` (x, y, theta) to the box around the
        reach, along the graph (None if the start's triangles do not reach the outside).
        """
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import dijkstra
        q0 = np.asarray(start, float)
        k0 = self.start_slab(q0[2])
        _, tri = self._slabs[k0].locate(q0[None, :2], self.margin)
        if not len(tri):
            return None
        nodes = self._lows[k0][tri]
        level = self.pairs.escape_level[nodes]
        first = int(nodes[np.argmin(level)])
        top = float(level.min())
        if not np.isfinite(top):
            return None
        outside = len(self.node_value)
        u = self._edge_node.astype(np.int64)
        v = np.where(self._edge_other < 0, outside, self._edge_other).astype(np.int64)
        value = np.append(self.node_value, -np.inf)
        open_ = np.maximum(value[u], value[v]) <= top + ENERGY_RTOL * max(1.0, abs(top))
        u, v = u[open_], v[open_]
        # the shortest route of the sublevel set (edges weighted by the distance moved; a tiny
        # floor keeps zero-length edges, which the sparse graph would drop)
        xy = np.vstack([self.node_xy, self.node_xy[:1]])
        length = np.hypot(*(xy[u] - xy[v]).T)
        length[v == outside] = 0.0
        n = outside + 1
        graph = coo_matrix((length + ROUTE_EDGE_FLOOR_FRACTION * self._box_size, (u, v)), shape=(n, n)).tocsr()
        _, pred = dijkstra(graph, directed=False, indices=first, return_predecessors=True)
        if pred[outside] < 0:
            return None
        chain = [outside]
        while chain[-1] != first:
            chain.append(int(pred[chain[-1]]))
        chain = chain[::-1][:-1]                # start's node ... last node before the outside
        return self._poses(q0, k0, chain, top)

    def _poses(self, q0: np.ndarray, k0: int, chain: List[int], top: float) -> SliceRoute:
        """Poses along a chain of nodes: translations at one angle per slab, rotations at seams."""
        n_slabs, nv = len(self.edges) - 1, self.n_vertex_nodes

        def angle(k: int) -> float:             # the start's slab keeps the start's angle
            return float(np.mod(q0[2], 2.0 * math.pi)) if k == k0 else self._angle(k)

        def turn(a: int, b: int) -> float:      # signed turn between two slabs' angles
            return float((angle(b) - angle(a) + math.pi) % (2.0 * math.pi) - math.pi)

        poses = [q0.copy()]
        slab, theta = k0, float(q0[2])
        decisive: List[int] = []
        for i, node in enumerate(chain):
            xy = self.node_xy[node]
            if node < nv:
                poses.append(np.array([xy[0], xy[1], theta]))
                if self.node_value[node] >= top:
                    decisive.append(slab)
                continue
            # an auxiliary node: go there in this slab, then turn to the next node's slab
            poses.append(np.array([xy[0], xy[1], theta]))
            nxt = chain[i + 1] if i + 1 < len(chain) else node
            to = int(self.node_slab[nxt]) if nxt < nv else slab
            if self.node_value[node] >= top:
                decisive += [slab, to]
            if to != slab:
                theta += turn(slab, to)
                slab = to
                poses.append(np.array([xy[0], xy[1], theta]))
        path = np.array(poses)
        keep = np.ones(len(path), bool)          # drop repeated poses
        keep[1:] = np.any(np.diff(path, axis=0) != 0.0, axis=1)
        return SliceRoute(path[keep], top, np.unique(np.asarray(decisive, np.int64) % n_slabs))


def alignment_angles(scene: "Scene", most: int = 32) -> np.ndarray:
    """Angles (in [0, 2 pi)) at which an edge of the part lies parallel to an edge of the
    gripper, the longest pairs first (at most ``most``): where slots as wide as the part open.
    """
    def directions(rings: List[np.ndarray]) -> Tuple[np.ndarray, np.ndarray]:
        d = np.concatenate([np.roll(r, -1, axis=0) - r for r in rings])
        return np.arctan2(d[:, 1], d[:, 0]), np.hypot(d[:, 0], d[:, 1])
    part_dir, part_len = directions([np.asarray(scene.local_polygon, float)])
    grip_dir, grip_len = directions([np.asarray(g, float) for g in scene.gripper])
    turn = (grip_dir[:, None] - part_dir[None, :]).ravel()
    weight = np.minimum(grip_len[:, None], part_len[None, :]).ravel()
    turn = np.concatenate([turn, turn + math.pi])
    weight = np.concatenate([weight, weight])
    key = np.round(np.mod(turn, 2.0 * math.pi) / ANGLE_KEY_QUANTUM).astype(np.int64) % \
        int(round(2.0 * math.pi / ANGLE_KEY_QUANTUM))
    order = np.lexsort((-weight, key))
    first = order[np.unique(key[order], return_index=True)[1]]      # the heaviest pair per angle
    best = first[np.argsort(-weight[first], kind="stable")[:most]]
    return np.sort(key[best] * ANGLE_KEY_QUANTUM)
