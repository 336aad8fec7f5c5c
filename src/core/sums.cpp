// Minkowski sums of convex pieces, batched over groups (the slabs of the exact slices): per
// group, the convex hull of {b_i - a_j} for each of its point clouds a and each piece b, with
// the sums that lie inside a larger one of their group dropped.
#include "core.hpp"
#include "kernel.hpp"

#include <CGAL/convex_hull_2.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace ebcage {

namespace {

struct Sum {
  std::int64_t cloud;        // the point cloud it comes from
  std::int64_t begin, end;   // vertex range in the group's buffer
  double area, x0, y0, x1, y1;
};

struct GroupSums {
  std::vector<double> xy;
  std::vector<double> slack;   // per vertex k of a sum: -cull_tol times the length of its edge k -> k + 1
  std::vector<Sum> sums;
  std::vector<std::int64_t> kept;
};

// Every vertex of sum s lies inside convex counter-clockwise t or within `tol` of it (`slack`:
// t's edges' -tol * length, computed once per sum rather than once per test).
bool inside(const std::vector<double> &xy, const std::vector<double> &slacks, const Sum &s, const Sum &t,
            double tol) {
  if (s.x0 < t.x0 - tol || s.y0 < t.y0 - tol || s.x1 > t.x1 + tol || s.y1 > t.y1 + tol) return false;
  const std::int64_t n = t.end - t.begin;
  for (std::int64_t k = 0; k < n; ++k) {
    const double *p = &xy[2 * (t.begin + k)], *q = &xy[2 * (t.begin + (k + 1) % n)];
    const double ex = q[0] - p[0], ey = q[1] - p[1], slack = slacks[t.begin + k];
    for (std::int64_t i = s.begin; i < s.end; ++i)
      if (ex * (xy[2 * i + 1] - p[1]) - ey * (xy[2 * i] - p[0]) < slack) return false;
  }
  return true;
}

// The sums of one group, and which of them are kept (largest first; one inside a kept sum is dropped).
void group_sums(const std::vector<std::int64_t> &clouds, const double *a_xy, const std::int64_t *a_off,
                const PieceSet &b, double cull_tol, GroupSums &out) {
  std::vector<K::Point_2> cloud, hull;
  for (std::int64_t a : clouds) {
    for (std::int64_t g = 0; g < b.pieces(); ++g) {
      cloud.clear();
      for (std::int64_t i = b.off[g]; i < b.off[g + 1]; ++i)
        for (std::int64_t j = a_off[a]; j < a_off[a + 1]; ++j)
          cloud.emplace_back(b.xy[2 * i] - a_xy[2 * j], b.xy[2 * i + 1] - a_xy[2 * j + 1]);
      hull.clear();
      // exact orientation tests: the hull's vertices are points of the cloud, counter-clockwise
      CGAL::ch_graham_andrew(cloud.begin(), cloud.end(), std::back_inserter(hull));
      if (hull.size() < 3) continue;   // no interior: no obstacle to miss
      Sum s{a, std::int64_t(out.xy.size() / 2), 0, 0, kInf, kInf, -kInf, -kInf};
      for (std::size_t k = 0; k < hull.size(); ++k) {
        const double x = hull[k].x(), y = hull[k].y();
        const K::Point_2 &n = hull[(k + 1) % hull.size()];
        s.area += 0.5 * (x * n.y() - n.x() * y);
        s.x0 = std::min(s.x0, x); s.y0 = std::min(s.y0, y); s.x1 = std::max(s.x1, x); s.y1 = std::max(s.y1, y);
        out.xy.push_back(x);
        out.xy.push_back(y);
      }
      s.end = std::int64_t(out.xy.size() / 2);
      out.sums.push_back(s);
    }
  }
  const std::int64_t n = std::int64_t(out.sums.size());
  std::vector<std::int64_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  if (cull_tol < 0 || n < 2) {
    out.kept = order;
    return;
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](std::int64_t i, std::int64_t j) { return out.sums[i].area > out.sums[j].area; });
  out.slack.resize(out.xy.size() / 2);
  for (const Sum &t : out.sums) {
    const std::int64_t m = t.end - t.begin;
    for (std::int64_t k = 0; k < m; ++k) {
      const double *p = &out.xy[2 * (t.begin + k)], *q = &out.xy[2 * (t.begin + (k + 1) % m)];
      out.slack[t.begin + k] = -cull_tol * std::hypot(q[0] - p[0], q[1] - p[1]);
    }
  }
  // a grid of the kept sums' boxes: a sum inside a kept one has its first vertex in that one's cells
  double X0 = kInf, Y0 = kInf, X1 = -kInf, Y1 = -kInf, mean = 0;
  for (const Sum &s : out.sums) {
    X0 = std::min(X0, s.x0); Y0 = std::min(Y0, s.y0); X1 = std::max(X1, s.x1); Y1 = std::max(Y1, s.y1);
    mean += std::max(s.x1 - s.x0, s.y1 - s.y0) / double(n);
  }
  const double cell = std::max({mean, (X1 - X0) / 128.0, (Y1 - Y0) / 128.0, 1e-300});
  const std::int64_t nx = std::min<std::int64_t>(128, std::int64_t((X1 - X0) / cell) + 1);
  const std::int64_t ny = std::min<std::int64_t>(128, std::int64_t((Y1 - Y0) / cell) + 1);
  auto at = [&](double v, double o, std::int64_t m) {
    return std::clamp<std::int64_t>(std::int64_t(std::floor((v - o) / cell)), 0, m - 1);
  };
  std::vector<std::vector<std::int64_t>> grid(nx * ny);
  for (std::int64_t i : order) {
    const Sum &s = out.sums[i];
    const double *v = &out.xy[2 * s.begin];
    bool dropped = false;
    for (std::int64_t t : grid[at(v[1], Y0, ny) * nx + at(v[0], X0, nx)])
      if (inside(out.xy, out.slack, s, out.sums[t], cull_tol)) { dropped = true; break; }
    if (dropped) continue;
    out.kept.push_back(i);
    for (std::int64_t r = at(s.y0 - cull_tol, Y0, ny); r <= at(s.y1 + cull_tol, Y0, ny); ++r)
      for (std::int64_t c = at(s.x0 - cull_tol, X0, nx); c <= at(s.x1 + cull_tol, X0, nx); ++c)
        grid[r * nx + c].push_back(i);
  }
}

}  // namespace

ConvexSums convex_sums(const double *a_xy, const std::int64_t *a_off, std::int64_t na, const std::int64_t *a_group,
                       std::int64_t groups, const PieceSet &b, double cull_tol, int threads) {
  std::vector<std::vector<std::int64_t>> members(groups);
  for (std::int64_t a = 0; a < na; ++a) members[a_group[a]].push_back(a);
  std::vector<GroupSums> per(groups);
  parallel_for(groups, threads, [&](std::int64_t lo, std::int64_t hi) {
    for (std::int64_t k = lo; k < hi; ++k) group_sums(members[k], a_xy, a_off, b, cull_tol, per[k]);
  }, 1, 1);
  ConvexSums out;
  out.offsets.push_back(0);
  for (std::int64_t k = 0; k < groups; ++k) {
    const GroupSums &g = per[k];
    out.culled += std::int64_t(g.sums.size() - g.kept.size());
    for (std::int64_t i : g.kept) {
      const Sum &s = g.sums[i];
      out.xy.insert(out.xy.end(), g.xy.begin() + 2 * s.begin, g.xy.begin() + 2 * s.end);
      out.offsets.push_back(std::int64_t(out.xy.size() / 2));
      out.group.push_back(k);
      out.cloud.push_back(s.cloud);
    }
  }
  return out;
}

}  // namespace ebcage
