"""Stage 3: the weighted Delaunay (regular) triangulation, its alpha = 0 complex, and
the dual graph of the complement on which persistence runs ("What the numbers mean", sections 3 and 5, in the docs).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _core
from ..errors import ParameterError
from .lifting import LiftedSamples

__all__ = ["WeightedComplex", "DualGraph", "build_complex", "dual_graph"]

MIN_COLLIDING = 10


@dataclass
class WeightedComplex:
    """Finite tetrahedra of the regular triangulation and the alpha = 0 classification.

    ``tets[i, j]`` are lifted-point indices; ``neighbors[i, j]`` is the tetrahedron across
    the face opposite vertex j (-1: infinite); ``face_in_alpha[i, j]`` tells whether that
    face is in the alpha shape A (the nerve of the union of balls).
    """

    core: "_core.RegularComplex"
    tets: np.ndarray
    neighbors: np.ndarray
    tet_in_alpha: np.ndarray
    face_in_alpha: np.ndarray
    seconds_triangulation: float
    seconds_alpha: float

    @property
    def hidden_points(self) -> int:
        """Lifted points that are no vertex of the regular triangulation (covered by their neighbours' balls)."""
        return int(self.core.n_points - self.core.n_vertices)


@dataclass
class DualGraph:
    """Nodes: tetrahedra outside A (``node_tet``); edges: faces (``edge_node``, ``edge_face``)
    joining ``edge_node`` to ``edge_other`` (-1: the outside).
    """

    node_tet: np.ndarray
    edge_node: np.ndarray
    edge_face: np.ndarray
    edge_other: np.ndarray
    periodic: bool
    node_certified: np.ndarray
    missing_translates: int = 0
    uncertified: int = 0


def build_complex(lifted: LiftedSamples, threads: int = 0) -> WeightedComplex:
    """Regular triangulation (CGAL, parallel insertion with TBB) and alpha = 0 complex."""
    if lifted.samples < MIN_COLLIDING:
        raise ParameterError(
            f"only {lifted.samples} sampled poses are in collision: too few for a triangulation "
            f"(at least {MIN_COLLIDING}); take more samples")
    core = _core.regular_complex(lifted.points, lifted.weights, threads)
    # zero-copy read-only views of the core's arrays (0/1 bytes viewed as booleans)
    return WeightedComplex(core=core, tets=core.tets, neighbors=core.neighbors,
                           tet_in_alpha=core.tet_in_alpha.view(bool),
                           face_in_alpha=core.face_in_alpha.view(bool),
                           seconds_triangulation=core.seconds_triangulation,
                           seconds_alpha=core.seconds_alpha)


def dual_graph(cx: WeightedComplex, lifted: LiftedSamples, periodic: bool = True) -> DualGraph:
    """Dual graph of R^3 minus the complex; with ``periodic`` the copies are identified.

    In the periodic quotient each translation class of tetrahedra is one node (its
    representative in the middle copy).  A neighbour whose membership in the triangulation
    of the infinite periodic stack cannot be certified, or whose translate is missing, is
    joined to the outside: extra connectivity can only lower the bounds, never raise them.
    """
    if periodic:
        if lifted.copies < 1:
            raise ParameterError("periodic identification needs copies >= 1")
        g = cx.core.dual_graph_periodic(lifted.points, lifted.weights, lifted.samples, lifted.copies,
                                        lifted.height)
    else:
        g = cx.core.dual_graph_plain()
    # zero-copy read-only views of the core's arrays, read by name
    return DualGraph(node_tet=g.node_tet, edge_node=g.edge_node, edge_face=g.edge_face,
                     edge_other=g.edge_other, periodic=g.periodic, node_certified=g.node_certified.view(bool),
                     missing_translates=int(g.missing_translates), uncertified=int(g.uncertified))
