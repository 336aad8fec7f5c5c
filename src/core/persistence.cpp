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

// Whether `order` (n indices) lists 0..n-1 by (value, index), strictly increasing: then it is
// the order order_by_value gives (a permutation, since the pairs are distinct).
bool is_value_order(const double *value, const std::int32_t *order, std::int64_t n) {
  for (std::int64_t k = 0; k < n; ++k) {
    std::int32_t i = order[k];
    if (i < 0 || i >= n) return false;
    if (k == 0) continue;
    std::int32_t h = order[k - 1];
    if (!(value[h] < value[i] || (value[h] == value[i] && h < i))) return false;
  }
  return true;
}

std::vector<std::int32_t> given_or_sorted(const double *value, const std::int32_t *order, std::int64_t n) {
  if (order != nullptr && is_value_order(value, order, n)) return std::vector<std::int32_t>(order, order + n);
  return order_by_value(value, n);
}

// The level at which each edge opens in the backward run: its triangle's value, raised to the
// values of the nodes it joins (an edge never opens before its nodes exist).
std::vector<double> edge_levels(const double *node_value, const std::int32_t *edge_node,
                                const std::int32_t *edge_other, const double *edge_value, std::int64_t E) {
  std::vector<double> level(E);
  for (std::int64_t e = 0; e < E; ++e) {
    double v = std::max(edge_value[e], node_value[edge_node[e]]);
    if (edge_other[e] >= 0) v = std::max(v, node_value[edge_other[e]]);
    level[e] = v;
  }
  return level;
}

// Union-find with path halving and union by rank.
class UnionFind {
 public:
  explicit UnionFind(std::int64_t n) : up_(n), rank_(n, 0) { std::iota(up_.begin(), up_.end(), 0); }

  std::int32_t find(std::int32_t x) {
    while (up_[x] != x) { up_[x] = up_[up_[x]]; x = up_[x]; }
    return x;
  }

  // Joins the components of the roots ra != rb; returns the root of the union.
  std::int32_t join(std::int32_t ra, std::int32_t rb) {
    if (rank_[ra] < rank_[rb]) std::swap(ra, rb);
    up_[rb] = ra;
    if (rank_[ra] == rank_[rb]) ++rank_[ra];
    return ra;
  }

 private:
  std::vector<std::int32_t> up_, rank_;
};

// The backward run over nodes 0..N-1 and the outside (node N, the oldest component): nodes
// enter, edges merge components, and by the elder rule the younger component dies, giving a
// persistence pair when it dies above its own value.
class VoidSweep {
 public:
  VoidSweep(const double *node_value, std::int64_t N, const double *candidate)
      : node_value_(node_value), candidate_(candidate), outside_(std::int32_t(N)), components_(N + 1),
        elder_(N + 1), born_(N + 1, -1), parent_(N + 1, -1), best_(N + 1, -1), death_level_(N + 1, kInf) {
    std::iota(elder_.begin(), elder_.end(), 0);
    deaths_.reserve(N);
  }

  std::int32_t outside() const { return outside_; }

  // Node v enters: born now, its own best candidate if its centroid is collision-free.
  void enter(std::int32_t v) {
    born_[v] = std::int32_t(clock_++);
    if (std::isfinite(candidate_[v])) best_[v] = v;
  }

  // Edge e opens at `level` between nodes a and b (b may be the outside).
  void open(std::int32_t e, std::int32_t a, std::int32_t b, double level, Persistence &out) {
    std::int32_t ra = components_.find(a), rb = components_.find(b);
    if (ra == rb) return;
    std::int32_t ea = elder_[ra], eb = elder_[rb];
    std::int32_t young = age(ea) > age(eb) ? ea : eb, old = young == ea ? eb : ea;
    parent_[young] = old;
    death_level_[young] = level;
    deaths_.push_back(young);
    if (level > node_value_[young]) record(out, level, young, e);
    if (old != outside_) best_[old] = better(best_[old], best_[young]);
    elder_[components_.join(ra, rb)] = old;
  }

  // Components that never reach the outside are complete cages: born at +infinity.
  void add_complete_cages(Persistence &out) const {
    for (std::int32_t v = 0; v < outside_; ++v)
      if (parent_[v] < 0) record(out, kInf, v, -1);
  }

  // The level at which each node joins the outside: parents die after their children, so
  // walk the deaths backwards.
  std::vector<double> escape_levels() const {
    std::vector<double> level(outside_, kInf);
    for (auto it = deaths_.rbegin(); it != deaths_.rend(); ++it) {
      std::int32_t v = *it, p = parent_[v];
      level[v] = (p == outside_) ? death_level_[v] : level[p];
    }
    return level;
  }
  const std::vector<std::int32_t> &parents() const { return parent_; }
  const std::vector<double> &merge_levels() const { return death_level_; }

 private:
  // elder rule: the component created later (larger birth clock) dies; the outside is oldest
  std::int32_t age(std::int32_t x) const { return x == outside_ ? -1 : born_[x]; }

  std::int32_t better(std::int32_t a, std::int32_t b) const {  // lower candidate value wins
    if (a < 0) return b;
    if (b < 0) return a;
    return candidate_[b] < candidate_[a] ? b : a;
  }

  void record(Persistence &out, double birth, std::int32_t v, std::int32_t e) const {
    out.birth.push_back(birth);
    out.death.push_back(node_value_[v]);
    out.node.push_back(v);
    out.edge.push_back(e);
    out.best.push_back(best_[v]);
  }

  const double *node_value_, *candidate_;
  std::int32_t outside_;
  UnionFind components_;
  std::vector<std::int32_t> elder_;  // per union-find root: the oldest node of its component
  std::vector<std::int32_t> born_, parent_, best_;
  std::vector<double> death_level_;
  std::vector<std::int32_t> deaths_;  // chronological
  std::int64_t clock_ = 0;
};
}  // namespace

Persistence void_persistence(const double *node_value, std::int64_t N, const std::int32_t *edge_node,
                             const std::int32_t *edge_other, const double *edge_value, std::int64_t E,
                             const double *candidate, const std::int32_t *order_nodes,
                             const std::int32_t *order_edges) {
  Persistence out;
  std::vector<double> level = edge_levels(node_value, edge_node, edge_other, edge_value, E);
  // backward run: increasing value, nodes before edges on ties; ties broken by index: the same
  // order as a stable sort, whatever the sorting algorithm
  std::vector<std::int32_t> order_n = given_or_sorted(node_value, order_nodes, N),
                            order_e = given_or_sorted(level.data(), order_edges, E);
  VoidSweep sweep(node_value, N, candidate);
  std::int64_t in = 0, ie = 0, steps = 0;
  while (ie < E) {
    if ((++steps & 65535) == 0) interruption_point();
    if (in < N && node_value[order_n[in]] <= level[order_e[ie]]) {
      sweep.enter(order_n[in++]);
      continue;
    }
    std::int32_t e = order_e[ie++];
    if (!std::isfinite(level[e])) break;  // walls that never open
    sweep.open(e, edge_node[e], edge_other[e] < 0 ? sweep.outside() : edge_other[e], level[e], out);
  }
  while (in < N) sweep.enter(order_n[in++]);  // nodes with no edge left to process
  sweep.add_complete_cages(out);
  out.escape_level = sweep.escape_levels();
  out.parent.assign(sweep.parents().begin(), sweep.parents().begin() + N);
  out.merge_level.assign(sweep.merge_levels().begin(), sweep.merge_levels().begin() + N);
  return out;
}

}  // namespace ebcage
