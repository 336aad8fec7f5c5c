"""Compiled core of ebcage (C++17, CGAL).

Type stub of the nanobind extension ``ebcage._core``, generated with ``python -m nanobind.stubgen -m
ebcage._core`` and tidied: array arguments are C-contiguous, read-only CPU arrays of the dtype named
(``_F64`` ...: nanobind converts other arrays); array fields are read-only views of the core's arrays.
tests/test_core_stub.py checks it against the extension (every bound name, parameter, default and dtype).
"""

import numpy
from numpy.typing import NDArray
from typing_extensions import TypeAlias

_F64: TypeAlias = NDArray[numpy.float64]
_I64: TypeAlias = NDArray[numpy.int64]
_I32: TypeAlias = NDArray[numpy.int32]

HAVE_TBB: bool

def convex_partition(polygon: _F64, method: str = 'optimal') -> list[NDArray[numpy.float64]]:
    """Convex pieces (counter-clockwise) of a simple polygon with CGAL Partition_2."""

def penetration_depth(object_vertices: _F64, object_offsets: _I64, gripper_vertices: _F64, gripper_offsets: _I64,
    poses: _F64, threads: int = 0) -> NDArray[numpy.float64]:
    """Max over convex piece pairs of the exact translational penetration depth, per pose."""

def overlapping(object_vertices: _F64, object_offsets: _I64, gripper_vertices: _F64, gripper_offsets: _I64,
    poses: _F64, threads: int = 0) -> NDArray[numpy.uint8]:
    """
    1 where some convex piece pair overlaps (penetration_depth > 0: interiors meet), else 0, per
    pose (uint8); stops at the first overlapping pair.
    """

def rings_overlap(object_vertices: _F64, object_rings: _I64, gripper_vertices: _F64, gripper_rings: _I64,
    gripper_polygons: _I64, poses: _F64, threads: int = 0) -> NDArray[numpy.int8]:
    """
    Whether the part (one polygon: its outer ring, then its holes) placed at each pose and the
    gripper polygons (rings grouped by gripper_polygons, outer ring first) have interiors that
    meet, decided exactly from the boundaries (int8): 1 they do (edges cross properly, or one lies
    inside the other), 0 they do not, -1 the boundaries touch (undecided: ask the convex tilings).
    """

def clearance(object_vertices: _F64, object_offsets: _I64, gripper_vertices: _F64, gripper_offsets: _I64, poses: _F64,
    threads: int = 0) -> NDArray[numpy.float64]:
    """
    Min over convex piece pairs of the Euclidean distance (0 if overlapping or touching), per pose;
    never larger than the true distance (a relative margin of 1e-12 is subtracted).
    """

def convex_depth(a: _F64, b: _F64) -> float:
    """Exact penetration depth of two convex counter-clockwise polygons."""

class ConvexSums:
    """
    Minkowski sums of convex pieces per group (read-only views of the core's arrays).

    vertices : float64 (v, 2), counter-clockwise vertices of each kept sum, group by group
    offsets : int64 (sums + 1,), sum i is vertices[offsets[i]:offsets[i + 1]]
    group : int64 (sums,), the group (slab) of each sum
    cloud : int64 (sums,), the point cloud of each sum
    culled : int, sums dropped as lying inside a larger one of their group
    """

    @property
    def vertices(self) -> NDArray[numpy.float64]:
        """float64 (v, 2): vertices of the kept sums"""

    @property
    def offsets(self) -> NDArray[numpy.int64]:
        """int64 (sums + 1,): where each sum's vertices start"""

    @property
    def group(self) -> NDArray[numpy.int64]:
        """int64 (sums,): group of each sum"""

    @property
    def cloud(self) -> NDArray[numpy.int64]:
        """int64 (sums,): point cloud of each sum"""

    @property
    def culled(self) -> int:
        """sums dropped as lying inside a larger one"""

def convex_sums(cloud_vertices: _F64, cloud_offsets: _I64, cloud_group: _I64, groups: int, piece_vertices: _F64,
    piece_offsets: _I64, cull_tol: float = -1.0, threads: int = 0) -> ConvexSums:
    """
    Per group and per pair (point cloud a of that group, convex piece b), the convex hull of
    {b_i - a_j} (exact orientation tests; its vertices are the rounded differences), sums without
    interior left out; with cull_tol >= 0 a sum lying within cull_tol of a larger kept sum of its
    group is dropped.  A ConvexSums.
    """

class DualGraph:
    """
    Dual graph of the complement of the alpha complex (read-only views of the core's arrays).

    node_tet : int32 (nodes,), the tetrahedron of each node
    edge_node, edge_face : int32 (edges,), each edge is face edge_face (opposite vertex j) of
        the tetrahedron of node edge_node
    edge_other : int32 (edges,), the node across that face, -1 for the outside
    node_certified : uint8 (nodes,), 1 where the node's tetrahedron is certified to belong to
        the triangulation of the infinite periodic stack (always 1 in the plain graph)
    missing_translates, uncertified : int, neighbours joined to the outside because their
        translate is missing or not certified; nodes not certified
    periodic : bool, whether this is the periodic quotient
    """

    @property
    def node_tet(self) -> NDArray[numpy.int32]:
        """int32 (nodes,): tetrahedron of each node"""

    @property
    def edge_node(self) -> NDArray[numpy.int32]:
        """int32 (edges,): node of each edge"""

    @property
    def edge_face(self) -> NDArray[numpy.int32]:
        """int32 (edges,): face j of that node's tetrahedron"""

    @property
    def edge_other(self) -> NDArray[numpy.int32]:
        """int32 (edges,): node across the face, -1: outside"""

    @property
    def node_certified(self) -> NDArray[numpy.uint8]:
        """uint8 (nodes,): 1 where certified periodic"""

    @property
    def missing_translates(self) -> int:
        """neighbours joined to the outside for want of their translate"""

    @property
    def uncertified(self) -> int:
        """nodes not certified"""

    @property
    def periodic(self) -> bool:
        """whether this is the periodic quotient"""

class Persistence:
    """
    H2 persistence of the decreasing filtration (read-only views of the core's arrays).

    birth, death : float64 (pairs,), value of the closing triangle (+inf: complete cage) and of
        the tetrahedron that fills the void
    node : int32 (pairs,), the dying node; edge : int32 (pairs,), the closing edge (-1: complete)
    best : int32 (pairs,), node of the void with the lowest candidate value (-1: none)
    escape_level : float64 (nodes,), level at which each node joins the outside
    parent, merge_level : the merge forest per node (the older node its component died into, N
        for the outside, -1 for none, and the level of that merge)
    """

    @property
    def birth(self) -> NDArray[numpy.float64]:
        """float64 (pairs,): value of the closing triangle"""

    @property
    def death(self) -> NDArray[numpy.float64]:
        """float64 (pairs,): value of the filling tetrahedron"""

    @property
    def node(self) -> NDArray[numpy.int32]:
        """int32 (pairs,): the dying node"""

    @property
    def edge(self) -> NDArray[numpy.int32]:
        """int32 (pairs,): the closing edge, -1 for complete cages"""

    @property
    def best(self) -> NDArray[numpy.int32]:
        """int32 (pairs,): best candidate node, -1: none"""

    @property
    def escape_level(self) -> NDArray[numpy.float64]:
        """float64 (nodes,): level at which a node joins the outside"""

    @property
    def parent(self) -> NDArray[numpy.int32]:
        """int32 (nodes,): the older node each node's component died into (nodes: the outside, -1: none)"""

    @property
    def merge_level(self) -> NDArray[numpy.float64]:
        """float64 (nodes,): the level of that merge (inf: none)"""

class RegularComplex:
    """
    Regular triangulation of weighted points and its alpha = 0 complex, canonically numbered
    (read-only views of the core's arrays; the CGAL triangulation is kept for point location).

    tets : int32 (m, 4), sorted point indices of each finite tetrahedron, rows sorted
    neighbors : int32 (m, 4), tetrahedron across the face opposite vertex j, -1: infinite
    tet_in_alpha : uint8 (m,), tetrahedron in the alpha = 0 complex
    face_in_alpha : uint8 (m, 4), face opposite vertex j in the alpha = 0 complex
    n_points, n_vertices : int, points given and vertices kept (the others are hidden)
    seconds_triangulation, seconds_alpha : float, time of the two stages
    """

    @property
    def n_points(self) -> int:
        """points given"""

    @property
    def n_vertices(self) -> int:
        """vertices of the triangulation (others are hidden)"""

    @property
    def seconds_triangulation(self) -> float:
        """time of the insertion"""

    @property
    def seconds_alpha(self) -> float:
        """time of the numbering and classification"""

    @property
    def tets(self) -> NDArray[numpy.int32]:
        """int32 (m, 4): point indices of each tetrahedron"""

    @property
    def neighbors(self) -> NDArray[numpy.int32]:
        """int32 (m, 4): tetrahedron across face j, -1: infinite"""

    @property
    def tet_in_alpha(self) -> NDArray[numpy.uint8]:
        """uint8 (m,): tetrahedron in the alpha = 0 complex"""

    @property
    def face_in_alpha(self) -> NDArray[numpy.uint8]:
        """uint8 (m, 4): face opposite vertex j in the complex"""

    def locate(self, x: float, y: float, z: float) -> int:
        """
        Index of the finite cell containing the point (-1 outside the convex hull); on a shared
        face, edge or vertex the incident finite cell of lowest index.
        """

    def locate_many(self, points: _F64, threads: int = 0) -> NDArray[numpy.int32]:
        """locate() of each row of points (n, 3), in parallel; int32 cell indices, -1 outside."""

    def dual_graph_plain(self) -> DualGraph:
        """Dual graph of the complement of the alpha complex: one node per tetrahedron outside it."""

    def dual_graph_periodic(self, points: _F64, weights: _F64, samples: int, copies: int, height: float) -> DualGraph:
        """
        Dual graph of the periodic quotient: one node per translation class of tetrahedra outside the
        alpha complex (its representative in the middle copy).
        """

def class_keys(tets: _I32, samples: int, copies: int) -> NDArray[numpy.int64]:
    """
    Translation-class keys (m, 4) of tetrahedra of the periodic stack (points copy-major,
    `samples` per copy, copies -R..R): equal rows iff one tetrahedron is a translate of the other.
    The same key as dual_graph_periodic's.
    """

def regular_complex(points: _F64, weights: _F64, threads: int = 0) -> RegularComplex:
    """Regular triangulation of weighted points (weights = squared radii) and its alpha = 0 complex."""

def triangle_values_sharp(points: _F64, radii: _F64, gx: float, gy: float, faces: _I32,
    threads: int = 0) -> NDArray[numpy.float64]:
    """
    Minimum of gx*x + gy*y over each triangle (rows a, b, c, opposite d) minus its vertex balls;
    inf where the balls cover it.
    """

def triangle_values_cone(points: _F64, reach: _F64, lam: float, gx: float, gy: float, faces: _I32, max_level: int = 6,
    threads: int = 0) -> NDArray[numpy.float64]:
    """Sharper triangle values raised by the double-cone collision regions of the four vertices."""

def witness_candidates(points: _F64, radii: _F64, tets: _I32, gx: float, gy: float,
    threads: int = 0) -> NDArray[numpy.float64]:
    """
    Candidate free points inside each tetrahedron (m, 7, 3): orthocentre, 1/r and 1/r^2 barycentres,
    the centroid pushed towards each face; NaN inside a vertex ball, the rest first by potential.
    """

def void_persistence(node_value: _F64, edge_node: _I32, edge_other: _I32, edge_value: _F64,
    candidate: _F64, order_nodes: _I32 | None = None, order_edges: _I32 | None = None) -> Persistence:
    """
    H2 pairs (birth, death, dying node, merging edge, best candidate node) and per-node escape levels,
    as a Persistence.  order_nodes / order_edges: the nodes by (value, index) and the edges by
    (opening level, index), kept by a caller that runs the same graph with other candidates (an
    order that is not exactly that is ignored and the sort runs).
    """
