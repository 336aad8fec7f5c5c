// H2 persistence of the decreasing filtration by duality (notes section 4): union-find on the
// graph whose nodes are the tetrahedra outside the complex and whose edges are its faces.
#include "class_key.hpp"
#include "core.hpp"

#include <CGAL/Interval_nt.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>
#ifdef EBCAGE_HAVE_TBB
#include <tbb/parallel_sort.h>
#endif

namespace ebcage {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}

DualGraph dual_graph_plain(const RegularComplex &c) {
  DualGraph g;
  const std::int64_t m = std::int64_t(c.tet_alpha.size());
  std::vector<std::int32_t> node_of(m, -1);
  for (std::int64_t i = 0; i < m; ++i)
    if (!c.tet_alpha[i]) { node_of[i] = std::int32_t(g.node_tet.size()); g.node_tet.push_back(std::int32_t(i)); }
  g.node_certified.assign(g.node_tet.size(), 1);
  for (std::int64_t i = 0; i < m; ++i) {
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
using I = CGAL::Interval_nt<false>;

// True when the orthogonal sphere of the tetrahedron provably has positive power for every
// point of the copies missing from the stack (z < zlo or z >= zhi, weight <= wmax): then the
// tetrahedron belongs to the regular triangulation of the infinite periodic point set.
bool certified(const double *xyz, const double *w, const std::int32_t *t, double zlo, double zhi,
               double wmax) {
  CGAL::Protect_FPU_rounding<true> guard;
  I p0[3] = {I(xyz[3 * t[0]]), I(xyz[3 * t[0] + 1]), I(xyz[3 * t[0] + 2])};
  I d[3][3], rhs[3];
  for (int i = 0; i < 3; ++i) {
    const double *p = &xyz[3 * t[i + 1]];
    for (int k = 0; k < 3; ++k) d[i][k] = I(p[k]) - p0[k];
    rhs[i] = (d[i][0] * d[i][0] + d[i][1] * d[i][1] + d[i][2] * d[i][2] - I(w[t[i + 1]]) + I(w[t[0]])) / I(2);
  }
  auto det3 = [](I a[3][3]) {
    return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
           a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
  };
  I D = det3(d);
  if (D.inf() <= 0 && D.sup() >= 0) return false;
  I c[3];
  for (int k = 0; k < 3; ++k) {
    I a[3][3];
    for (int i = 0; i < 3; ++i)
      for (int l = 0; l < 3; ++l) a[i][l] = (l == k) ? rhs[i] : d[i][l];
    c[k] = det3(a) / D;
  }
  I rho2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2] - I(w[t[0]]);
  I cz = p0[2] + c[2];
  I gap = CGAL::min(cz - I(zlo), I(zhi) - cz);
  if (gap.inf() <= 0) return false;
  return (gap * gap - rho2 - I(wmax)).inf() > 0;
}
}  // namespace

DualGraph dual_graph_periodic(const RegularComplex &c, const double *xyz, const double *w,
                              std::int64_t samples, int R, double height) {
  DualGraph g;
  const std::int64_t m = std::int64_t(c.tet_alpha.size());
  const double wmax = *std::max_element(w, w + c.n_points);
  const double zlo = -R * height * (1 - 1e-12), zhi = (R + 1) * height * (1 - 1e-12);

  auto key_of = [&](std::int64_t i, int &anchor) {
    return class_key(&c.tets[4 * i], samples, R, anchor);
  };
  std::unordered_map<ClassKey, std::int32_t, ClassKeyHash> central;
  std::vector<std::int32_t> node_of(m, -1);
  for (std::int64_t i = 0; i < m; ++i) {
    if (c.tet_alpha[i]) continue;
    int anchor;
    ClassKey k = key_of(i, anchor);
    if (anchor != 0) continue;
    node_of[i] = std::int32_t(g.node_tet.size());
    central.emplace(k, node_of[i]);
    g.node_tet.push_back(std::int32_t(i));
  }
  std::vector<std::int8_t> cert(m, -1);
  auto is_cert = [&](std::int32_t i) {
    if (cert[i] < 0) cert[i] = certified(xyz, w, &c.tets[4 * std::size_t(i)], zlo, zhi, wmax);
    return bool(cert[i]);
  };
  for (std::size_t n = 0; n < g.node_tet.size(); ++n) {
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
        auto it = central.find(key_of(nb, anchor));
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

Persistence void_persistence(const double *node_value, std::int64_t N, const std::int32_t *edge_node,
                             const std::int32_t *edge_other, const double *edge_value, std::int64_t E,
                             const double *candidate) {
  Persistence out;
  const std::int32_t OUT = std::int32_t(N);
  // backward run: increasing value, nodes before edges on ties
  std::vector<std::int32_t> order_n(N), order_e(E);
  std::iota(order_n.begin(), order_n.end(), 0);
  std::iota(order_e.begin(), order_e.end(), 0);
  std::vector<double> ev(E);
  for (std::int64_t e = 0; e < E; ++e) {
    double v = std::max(edge_value[e], node_value[edge_node[e]]);
    if (edge_other[e] >= 0) v = std::max(v, node_value[edge_other[e]]);
    ev[e] = v;
  }
  // ties broken by index: the same order as a stable sort, whatever the sorting algorithm
  auto by_node = [&](std::int32_t a, std::int32_t b) {
    return node_value[a] < node_value[b] || (node_value[a] == node_value[b] && a < b);
  };
  auto by_edge = [&](std::int32_t a, std::int32_t b) { return ev[a] < ev[b] || (ev[a] == ev[b] && a < b); };
#ifdef EBCAGE_HAVE_TBB
  tbb::parallel_sort(order_n.begin(), order_n.end(), by_node);
  tbb::parallel_sort(order_e.begin(), order_e.end(), by_edge);
#else
  std::sort(order_n.begin(), order_n.end(), by_node);
  std::sort(order_e.begin(), order_e.end(), by_edge);
#endif

  std::vector<std::int32_t> uf(N + 1), elder(N + 1), rank_(N + 1, 0), born(N + 1, -1);
  std::vector<std::int32_t> parent(N + 1, -1), best(N + 1, -1);
  std::vector<double> death_level(N + 1, kInf);
  std::vector<std::int32_t> deaths;  // chronological
  deaths.reserve(N);
  std::iota(uf.begin(), uf.end(), 0);
  std::iota(elder.begin(), elder.end(), 0);
  born[OUT] = -1;
  auto find = [&](std::int32_t x) {
    while (uf[x] != x) { uf[x] = uf[uf[x]]; x = uf[x]; }
    return x;
  };
  auto better = [&](std::int32_t a, std::int32_t b) {  // lower candidate value wins
    if (a < 0) return b;
    if (b < 0) return a;
    return candidate[b] < candidate[a] ? b : a;
  };
  std::int64_t in = 0, ie = 0, clock = 0;
  while (ie < E) {
    if (in < N && node_value[order_n[in]] <= ev[order_e[ie]]) {
      std::int32_t v = order_n[in++];
      born[v] = std::int32_t(clock++);
      if (std::isfinite(candidate[v])) best[v] = v;
      continue;
    }
    std::int32_t e = order_e[ie++];
    if (!std::isfinite(ev[e])) { ie = E; break; }  // walls that never open
    std::int32_t a = edge_node[e], b = edge_other[e] < 0 ? OUT : edge_other[e];
    std::int32_t ra = find(a), rb = find(b);
    if (ra == rb) continue;
    std::int32_t ea = elder[ra], eb = elder[rb];
    // elder rule: the component created later (larger birth clock) dies; OUT is oldest
    auto age = [&](std::int32_t x) { return x == OUT ? -1 : born[x]; };
    std::int32_t young = age(ea) > age(eb) ? ea : eb, old = young == ea ? eb : ea;
    parent[young] = old;
    death_level[young] = ev[e];
    deaths.push_back(young);
    if (ev[e] > node_value[young]) {
      out.birth.push_back(ev[e]);
      out.death.push_back(node_value[young]);
      out.node.push_back(young);
      out.edge.push_back(e);
      out.best.push_back(best[young]);
    }
    if (old != OUT) best[old] = better(best[old], best[young]);
    if (rank_[ra] < rank_[rb]) std::swap(ra, rb);
    uf[rb] = ra;
    if (rank_[ra] == rank_[rb]) ++rank_[ra];
    elder[ra] = old;
  }
  while (in < N) {  // nodes with no edge left to process
    std::int32_t v = order_n[in++];
    born[v] = std::int32_t(clock++);
    if (std::isfinite(candidate[v])) best[v] = v;
  }
  // components that never reach the outside are complete cages: born at +infinity
  for (std::int32_t v = 0; v < N; ++v) {
    if (parent[v] < 0) {
      out.birth.push_back(kInf);
      out.death.push_back(node_value[v]);
      out.node.push_back(v);
      out.edge.push_back(-1);
      out.best.push_back(best[v]);
    }
  }
  // escape level: parents die after their children, so walk the deaths backwards
  out.escape_level.assign(N, kInf);
  for (auto it = deaths.rbegin(); it != deaths.rend(); ++it) {
    std::int32_t v = *it, p = parent[v];
    out.escape_level[v] = (p == OUT) ? death_level[v] : out.escape_level[p];
  }
  return out;
}

}  // namespace ebcage
