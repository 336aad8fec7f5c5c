// H2 persistence of the decreasing filtration by duality (notes section 4): union-find on the
// dual graph, elder rule, per-void best candidate and per-node escape levels.
#include "core.hpp"
#include "kernel.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace ebcage {

namespace {
// Indices 0..n-1 ordered by (value, index), a total order, so the result is that of any correct
// sort.  Runs of 2^18 are sorted in parallel, then merged pairwise, with interruption points
// between the pieces of work.
std::vector<std::int32_t> order_by_value(const double *value, std::int64_t n) {
  struct Item { double v; std::int32_t i; };
  auto less = [](const Item &a, const Item &b) { return a.v < b.v || (a.v == b.v && a.i < b.i); };
  std::vector<Item> a(n), b(n);
  for (std::int64_t i = 0; i < n; ++i) a[i] = {value[i], std::int32_t(i)};
  constexpr std::int64_t run = std::int64_t(1) << 18;
  parallel_for((n + run - 1) / run, 0, [&](std::int64_t r0, std::int64_t r1) {
    for (std::int64_t r = r0; r < r1; ++r)
      std::sort(a.begin() + r * run, a.begin() + std::min(n, (r + 1) * run), less);
  }, 1, 1);
  for (std::int64_t width = run; width < n; width *= 2) {
    parallel_for((n + 2 * width - 1) / (2 * width), 0, [&](std::int64_t p0, std::int64_t p1) {
      for (std::int64_t p = p0; p < p1; ++p) {
        std::int64_t lo = 2 * width * p, mid = std::min(n, lo + width), hi = std::min(n, lo + 2 * width);
        std::merge(a.begin() + lo, a.begin() + mid, a.begin() + mid, a.begin() + hi, b.begin() + lo, less);
      }
    }, 1, 1);
    a.swap(b);
  }
  std::vector<std::int32_t> out(n);
  for (std::int64_t i = 0; i < n; ++i) out[i] = a[i].i;
  return out;
}
}  // namespace

Persistence void_persistence(const double *node_value, std::int64_t N, const std::int32_t *edge_node,
                             const std::int32_t *edge_other, const double *edge_value, std::int64_t E,
                             const double *candidate) {
  Persistence out;
  const std::int32_t OUT = std::int32_t(N);
  // backward run: increasing value, nodes before edges on ties
  std::vector<double> ev(E);
  for (std::int64_t e = 0; e < E; ++e) {
    double v = std::max(edge_value[e], node_value[edge_node[e]]);
    if (edge_other[e] >= 0) v = std::max(v, node_value[edge_other[e]]);
    ev[e] = v;
  }
  // ties broken by index: the same order as a stable sort, whatever the sorting algorithm
  std::vector<std::int32_t> order_n = order_by_value(node_value, N), order_e = order_by_value(ev.data(), E);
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
  std::int64_t in = 0, ie = 0, clock = 0, steps = 0;
  while (ie < E) {
    if ((++steps & 65535) == 0) interruption_point();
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
