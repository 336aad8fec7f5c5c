// Dual graph of the complement of the alpha = 0 complex (notes section 4): nodes are the
// tetrahedra outside it, edges its faces; in the periodic quotient (notes section 5) one node
// per translation class of tetrahedra.
#include "class_key.hpp"
#include "core.hpp"

#include <algorithm>
#include <unordered_map>

namespace ebcage {

DualGraph dual_graph_plain(const RegularComplex &c) {
  DualGraph g;
  const std::int64_t m = std::int64_t(c.tet_alpha.size());
  std::vector<std::int32_t> node_of(m, -1);
  for (std::int64_t i = 0; i < m; ++i)
    if (!c.tet_alpha[i]) { node_of[i] = std::int32_t(g.node_tet.size()); g.node_tet.push_back(std::int32_t(i)); }
  g.node_certified.assign(g.node_tet.size(), 1);
  for (std::int64_t i = 0; i < m; ++i) {
    if ((i & 4095) == 0) interruption_point();
    if (c.tet_alpha[i]) continue;
    for (int j = 0; j < 4; ++j) {
      if (c.face_alpha[4 * i + j]) continue;
      std::int32_t nb = c.neighbors[4 * i + j];
      if (nb >= 0 && nb < i) continue;  // each interior face once
      g.edge_node.push_back(node_of[i]);
      g.edge_face.push_back(j);
      g.edge_other.push_back(nb < 0 ? -1 : node_of[nb]);
    }
  }
  return g;
}

namespace {
using ClassMap = std::unordered_map<ClassKey, std::int32_t, ClassKeyHash>;

// Nodes of the quotient: the tetrahedra outside the complex whose class is anchored in the
// middle copy (one per translation class), appended to g.node_tet; returns key -> node.
ClassMap central_nodes(const RegularComplex &c, std::int64_t samples, int R, DualGraph &g) {
  ClassMap central;
  const std::int64_t m = std::int64_t(c.tet_alpha.size());
  for (std::int64_t i = 0; i < m; ++i) {
    if ((i & 4095) == 0) interruption_point();
    if (c.tet_alpha[i]) continue;
    int anchor;
    ClassKey k = class_key(&c.tets[4 * i], samples, R, anchor);
    if (anchor != 0) continue;
    central.emplace(k, std::int32_t(g.node_tet.size()));
    g.node_tet.push_back(std::int32_t(i));
  }
  return central;
}
}  // namespace

DualGraph dual_graph_periodic(const RegularComplex &c, const double *xyz, const double *w,
                              std::int64_t samples, int R, double height) {
  DualGraph g;
  g.periodic = true;
  const std::int64_t m = std::int64_t(c.tet_alpha.size());
  const double wmax = *std::max_element(w, w + c.n_points);
  const double zlo = -R * height * (1 - 1e-12), zhi = (R + 1) * height * (1 - 1e-12);
  const ClassMap central = central_nodes(c, samples, R, g);
  std::vector<std::int8_t> cert(m, -1);
  auto is_cert = [&](std::int32_t i) {
    if (cert[i] < 0) cert[i] = certified_periodic(xyz, w, &c.tets[4 * std::size_t(i)], zlo, zhi, wmax);
    return bool(cert[i]);
  };
  for (std::size_t n = 0; n < g.node_tet.size(); ++n) {
    if ((n & 4095) == 0) interruption_point();
    std::int32_t i = g.node_tet[n];
    bool ok = is_cert(i);
    g.node_certified.push_back(ok);
    if (!ok) ++g.uncertified;
    for (int j = 0; j < 4; ++j) {
      if (c.face_alpha[4 * std::size_t(i) + j]) continue;
      std::int32_t nb = c.neighbors[4 * std::size_t(i) + j];
      std::int32_t other = -1;
      if (ok && nb >= 0 && is_cert(nb)) {
        int anchor;
        auto it = central.find(class_key(&c.tets[4 * std::size_t(nb)], samples, R, anchor));
        if (it != central.end()) other = it->second;
        else ++g.missing_translates;
      } else if (ok && nb >= 0) {
        ++g.missing_translates;
      }
      // an unverifiable neighbour is joined to the outside: more connectivity is always sound
      g.edge_node.push_back(std::int32_t(n));
      g.edge_face.push_back(j);
      g.edge_other.push_back(other);
    }
  }
  return g;
}

}  // namespace ebcage
