"""Stages 4-5: filtration by potential and H2 persistence of the voids.

The filtration runs in decreasing potential: f(sigma) = +inf on the alpha shape A,
otherwise the minimum of P over the tetrahedron's vertices, and for triangles either
the papers' vertex minimum (``rule="vertex"``), the sharper, still sound infimum of P over
the closed triangle minus its three vertex balls (``rule="sharp"``, the default of these
functions), or that value raised by the vertices' double-cone collision regions
(``rule="cone"``, the default of :class:`~ebcage.options.ComplexOptions` and so of
``synthesize``).  H2 pairs are read off by union-find on the dual graph, in the compiled
core.  "What the numbers mean" (sections 4 and 5, in the docs) says why each is sound.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from . import _core
from .complex import DualGraph, WeightedComplex
from .errors import ParameterError
from .lifting import LiftedSamples

__all__ = ["Filtration", "VoidPairs", "extract", "filtration_values", "face_values", "triangle_values", "void_pairs"]

RULES = ("sharp", "cone", "vertex")


@dataclass
class Filtration:
    """Filtration values of the dual graph: nodes (tetrahedra) and edges (triangles)."""

    node_value: np.ndarray
    edge_value: np.ndarray
    rule: str


# Face j of a tetrahedron as a row (triangle opposite vertex j, then vertex j).
_FACE_ROWS = np.array([[1, 2, 3, 0], [0, 2, 3, 1], [0, 1, 3, 2], [0, 1, 2, 3]])


def triangle_values(faces: np.ndarray, lifted: LiftedSamples, gradient: Tuple[float, float],
                    rule: str = "sharp", threads: int = 0) -> np.ndarray:
    """Filtration value of each face row (a, b, c, d): triangle abc of a tetrahedron whose
    fourth vertex is d (only the cone rule looks at d).
    """
    a, b = gradient
    faces = np.ascontiguousarray(faces, dtype=np.int32)
    if rule == "sharp":
        return _core.triangle_values_sharp(lifted.points, lifted.radii, float(a), float(b), faces, threads)
    if rule == "cone":
        reach = lifted.radii * np.sqrt(1.0 + 1.0 / lifted.lam ** 2)
        return _core.triangle_values_cone(lifted.points, reach, lifted.lam, float(a), float(b), faces, 6, threads)
    if rule == "vertex":
        vp = a * lifted.points[:, 0] + b * lifted.points[:, 1]
        return vp[faces[:, :3]].min(axis=1)
    raise ParameterError(f"filtration rule must be one of {RULES}, got {rule!r}")


def face_values(tets: np.ndarray, lifted: LiftedSamples, gradient: Tuple[float, float],
                rule: str = "sharp", threads: int = 0) -> np.ndarray:
    """Value of the face opposite vertex j of each tetrahedron, shape (m, 4)."""
    rows = np.asarray(tets)[:, _FACE_ROWS].reshape(-1, 4)
    return triangle_values(rows, lifted, gradient, rule, threads).reshape(-1, 4)


def filtration_values(graph: DualGraph, cx: WeightedComplex, lifted: LiftedSamples,
                      gradient: Tuple[float, float], rule: str = "sharp", threads: int = 0) -> Filtration:
    """Values of the nodes and edges of the dual graph for the potential a x + b y
    (triangle values only for the faces that are edges).
    """
    a, b = gradient
    node_tets = cx.tets[graph.node_tet]
    vp = a * lifted.points[:, 0] + b * lifted.points[:, 1]
    node_value = vp[node_tets].min(axis=1)
    rows = node_tets[graph.edge_node[:, None], _FACE_ROWS[graph.edge_face]]
    edge_value = triangle_values(rows, lifted, gradient, rule, threads)
    return Filtration(node_value=np.ascontiguousarray(node_value), edge_value=np.ascontiguousarray(edge_value),
                      rule=rule)


@dataclass
class VoidPairs:
    """H2 persistence pairs of the decreasing filtration.

    ``birth`` is the value of the triangle that closes the void (+inf: born in A, a
    complete cage), ``death`` the value of the tetrahedron that fills it; ``node`` is
    that tetrahedron's node, ``edge`` the closing edge (-1 for complete cages) and
    ``best`` the node of the void with the lowest-potential collision-free centroid
    (-1: none).  ``escape_level[v]`` is the level at which node v first joins the outside.
    """

    birth: np.ndarray
    death: np.ndarray
    node: np.ndarray
    edge: np.ndarray
    best: np.ndarray
    escape_level: np.ndarray
    parent: Optional[np.ndarray] = None       # merge forest per node (see _core.Persistence)
    merge_level: Optional[np.ndarray] = None

    @classmethod
    def from_core(cls, out: "_core.Persistence") -> "VoidPairs":
        """The arrays of the core's union-find (:func:`_core.void_persistence`)."""
        return cls(birth=out.birth, death=out.death, node=out.node, edge=out.edge, best=out.best,
                   escape_level=out.escape_level, parent=out.parent, merge_level=out.merge_level)

    @property
    def persistence(self) -> np.ndarray:
        """Birth minus death of each pair."""
        return self.birth - self.death

    @property
    def complete(self) -> np.ndarray:
        """Which pairs never close: voids born inside the alpha shape (complete cages)."""
        return np.isinf(self.birth)

    def __len__(self) -> int:
        return len(self.birth)


def void_pairs(graph: DualGraph, filtration: Filtration, candidate: np.ndarray) -> VoidPairs:
    """Run the dual union-find; ``candidate[v]`` is P at node v's centroid (inf if in collision)."""
    out = _core.void_persistence(filtration.node_value, graph.edge_node, graph.edge_other,
                                 filtration.edge_value, np.ascontiguousarray(candidate, dtype=float))
    return VoidPairs.from_core(out)


def extract(pairs: VoidPairs, points: np.ndarray, gradient: Tuple[float, float],
            threshold: float) -> Tuple[np.ndarray, np.ndarray]:
    """Pairs to report and their energies, highest first, one per cage pose.

    Every void is examined: the core already found, for each, the lowest-potential
    collision-free node point (tetrahedron centroid or witness) among its members.  Its
    energy is that pose's own bound, the level at which its tetrahedron joins the outside
    minus P(pose) (what :meth:`CageComplex.escape_lower_bound` computes), not the void's
    birth: a nested void's pose escapes only when its host does.  All members of a void
    share its escape level (they hang below the void's node in the merge forest), which is
    at least the void's birth, so the lowest-potential member is the void's best pose.

    A void is reported when its best pose is caged by the void itself (birth above the
    pose's potential, or a complete void): the same voids as with birth-based energies, so
    the collision bubbles inside a cage whose best pose lies above their birth are not
    reported again as cages of their own.
    """
    a, b = gradient
    has = pairs.best >= 0
    best = np.maximum(pairs.best, 0)
    at = points[best]
    p_best = np.where(has, a * at[:, 0] + b * at[:, 1], 0.0)
    level = pairs.escape_level[best] if len(pairs.escape_level) else np.zeros(len(best))
    with np.errstate(invalid="ignore"):
        own = np.where(pairs.complete, np.inf, pairs.birth - p_best)
        energy = np.where(np.isinf(level), np.inf, level - p_best)
    ok = has & (pairs.persistence > 0) & (own > 0) & (energy > threshold)
    idx = np.flatnonzero(ok)
    # highest energy first; ties broken by node for determinism
    order = np.lexsort((pairs.best[idx], -energy[idx]))
    idx = idx[order]
    # one report per pose: a nested void can reach the same best node as its host
    _, first = np.unique(pairs.best[idx], return_index=True)
    idx = idx[np.sort(first)]
    return idx, energy[idx]
