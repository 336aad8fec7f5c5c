// Entry points of the ebcage core that the Python bindings expose.
#pragma once
#include "common.hpp"

#include <memory>
#include <string>

namespace ebcage {

// rings.cpp: polygons with holes as rings (outer ring first); poly_off[p] .. poly_off[p + 1] are
// the rings of polygon p, ring_off[r] .. ring_off[r + 1] the vertices of ring r.
struct RingSet {
  std::vector<double> xy;
  std::vector<std::int64_t> ring_off, poly_off;
  PieceSet edges;            // each edge a two-vertex piece, for the grid of the broad phase
  std::vector<double> box;   // per polygon, the box of its outer ring (x0, y0, x1, y1)
  // consecutive edges in chains (ring, first edge, edges) with a bounding circle each
  std::vector<std::int64_t> chain_ring, chain_start, chain_len;
  std::vector<double> chain_cx, chain_cy, chain_r;
  RingSet(const double *v, std::int64_t nv, const std::int64_t *ro, std::int64_t nr1, const std::int64_t *po,
          std::int64_t np1);
};
// Whether the interiors of `part` (one polygon) placed at (x, y, th) and of `grip` meet, decided
// exactly from the boundaries: 1 they do, 0 they do not, -1 the boundaries touch (undecided).
int rings_overlap(const RingSet &part, const RingSet &grip, double x, double y, double th,
                  std::vector<double> &buf);

// partition.cpp
std::vector<std::vector<double>> convex_partition(const double *xy, std::int64_t n,
                                                  const std::string &method);

// complex.cpp: regular (weighted Delaunay) triangulation of weighted points and its alpha = 0 complex.
struct RegularComplex {
  std::int64_t n_points = 0, n_vertices = 0;
  std::vector<std::int32_t> tets;        // m x 4 point indices
  std::vector<std::int32_t> neighbors;   // m x 4, neighbour across the face opposite vertex j, -1 = infinite
  std::vector<std::uint8_t> tet_alpha;   // m, tetrahedron in the alpha = 0 complex
  std::vector<std::uint8_t> face_alpha;  // m x 4, face opposite vertex j in the alpha = 0 complex
  struct Impl;
  std::shared_ptr<Impl> impl;            // the CGAL triangulation, kept for point location
  std::int64_t locate(double x, double y, double z) const;  // finite cell index or -1
  // locate() of n points (xyz, n x 3) into out (n), on up to `threads` threads
  void locate_many(const double *xyz, std::int64_t n, int threads, std::int32_t *out) const;
  double seconds_triangulation = 0, seconds_alpha = 0;
};

RegularComplex build_regular_complex(const double *xyz, const double *w, std::int64_t n,
                                     int threads);

// filtration.cpp.  Face rows are (a, b, c, d): the triangle abc of a tetrahedron and its opposite vertex d.
// Sharper triangle value (notes 5b) of each face row.
void triangle_values_sharp(const double *xyz, const double *radius, double gx, double gy,
                           const std::int32_t *faces, std::int64_t m, double *out, int threads);

// Sharper value raised by the cone refinement (collision regions |dt| + rho|dtheta| < reach).
void triangle_values_cone(const double *xyz, const double *reach, double lam, double gx, double gy,
                          const std::int32_t *faces, std::int64_t m, int max_level, double *out,
                          int threads);

// Dual graph of the complement: nodes are tetrahedra not in the alpha complex, edges are
// faces (node, face j) joining two nodes or a node to the outside (-1).
struct DualGraph {
  std::vector<std::int32_t> node_tet;                          // tetrahedron of each node
  std::vector<std::int32_t> edge_node, edge_face, edge_other;  // edge_other = -1: outside
  std::vector<std::uint8_t> node_certified;  // node tetrahedron is in the infinite periodic triangulation
  std::int64_t missing_translates = 0, uncertified = 0;
  bool periodic = false;
};

// dual_graph.cpp
DualGraph dual_graph_plain(const RegularComplex &c);
// Periodic quotient (notes 5): points are ordered copy-major, `samples` per copy,
// copies -R..R, period `height` along z.
DualGraph dual_graph_periodic(const RegularComplex &c, const double *xyz, const double *w,
                              std::int64_t samples, int R, double height);

// certificate.cpp: true when tetrahedron t (4 point indices) provably belongs to the regular
// triangulation of the infinite periodic point set, given that the stack holds the copies with
// zlo <= z < zhi and that no weight exceeds wmax.
bool certified_periodic(const double *xyz, const double *w, const std::int32_t *t, double zlo,
                        double zhi, double wmax);

// persistence.cpp
struct Persistence {
  // finite-persistence pairs and complete cages (birth = +inf, edge = -1)
  std::vector<double> birth, death;
  std::vector<std::int32_t> node, edge, best;
  std::vector<double> escape_level;  // per node: level at which it joins the outside
  // per node, the merge forest: the older node its component died into (N: the outside; -1:
  // never, a complete cage or the last survivor) and the level of that merge
  std::vector<std::int32_t> parent;
  std::vector<double> merge_level;
};

// order_nodes / order_edges (may be null): the nodes by (value, index) and the edges by (opening
// level, index), as a caller that runs the same graph again with other candidates keeps them;
// an order that is not exactly that is ignored (the sort runs), so the result never depends on it.
Persistence void_persistence(const double *node_value, std::int64_t N, const std::int32_t *edge_node,
                             const std::int32_t *edge_other, const double *edge_value,
                             std::int64_t E, const double *candidate,
                             const std::int32_t *order_nodes = nullptr, const std::int32_t *order_edges = nullptr);

// witness.cpp: 7 candidate points (x, y, z) per tetrahedron (m x 4 point indices) into out
// (m x 7 x 3), NaN inside a vertex ball, the rest first in increasing gx x + gy y.
void witness_candidates(const double *xyz, const double *radius, const std::int32_t *tets, std::int64_t m,
                        double gx, double gy, double *out, int threads);

// sums.cpp: Minkowski sums b - a of convex pieces b and point clouds a (their hull), batched.
// Cloud a (vertices a_off[a] .. a_off[a + 1]) belongs to group a_group[a] < groups; per group
// and per pair (a, b), the counter-clockwise convex hull of {b_i - a_j} (exact orientation
// tests: its vertices are the rounded differences themselves), sums without interior left out.
// With cull_tol >= 0, a sum whose vertices all lie within cull_tol of a larger kept sum of its
// group is dropped too (its union with the others shrinks by at most that sliver).
struct ConvexSums {
  std::vector<double> xy;              // vertices of the kept sums, group by group
  std::vector<std::int64_t> offsets;   // sums + 1
  std::vector<std::int64_t> group;     // group of each sum
  std::vector<std::int64_t> cloud;     // point cloud of each sum
  std::int64_t culled = 0;             // sums dropped as lying inside another
};

ConvexSums convex_sums(const double *a_xy, const std::int64_t *a_off, std::int64_t na, const std::int64_t *a_group,
                       std::int64_t groups, const PieceSet &b, double cull_tol, int threads);

}  // namespace ebcage
