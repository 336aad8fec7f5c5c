"""Stages 4-5: filtration by potential and H2 persistence of the voids.

The filtration runs in decreasing potential: f(sigma) = +inf on the alpha shape A,
otherwise the minimum of P over the tetrahedron's vertices, and for triangles either
the papers' vertex minimum (``rule="vertex"``), the sharper, still sound infimum of P over
the closed triangle minus its three vertex balls (``rule="sharp"``, the default of these
functions), or that value raised by the vertices' double-cone collision regions
(``rule="cone"``, the default of :class:`~ebcage.options.ComplexOptions` and so of
``synthesize``).  H2 pairs are read off by union-find on the dual graph, in the compiled
core, into the shared :class:`~ebcage.persistence.VoidPairs`.  "What the numbers mean"
(sections 4 and 5, in the docs) says why each is sound.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Tuple

import numpy as np

from .. import _core
from ..errors import ParameterError
from ..persistence import VoidPairs
from .complex import DualGraph, WeightedComplex
from .lifting import LiftedSamples

__all__ = ["Filtration", "filtration_values", "face_values", "triangle_values", "void_pairs", "RULES"]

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


def void_pairs(graph: DualGraph, filtration: Filtration, candidate: np.ndarray) -> VoidPairs:
    """Run the dual union-find; ``candidate[v]`` is P at node v's centroid (inf if in collision)."""
    out = _core.void_persistence(filtration.node_value, graph.edge_node, graph.edge_other,
                                 filtration.edge_value, np.ascontiguousarray(candidate, dtype=float))
    return VoidPairs.from_core(out)
