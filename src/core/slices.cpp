// The free slices of the exact slices: per slab, the box minus the union of its Minkowski sums,
// by Boost.Polygon's integer scanline on a grid finer than the slices' margin, each sum shrunk
// first by more than the grid's rounding (see core.hpp), or exactly by CGAL's Polygon_set_2.
#include "core.hpp"

#include <boost/polygon/polygon.hpp>
// exact intersection points (GMP rationals) before they are floored to the grid, as Boost.Polygon documents
#include <boost/polygon/gmp_override.hpp>

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_set_2.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ebcage {

namespace {

namespace gtl = boost::polygon;
using IPoint = gtl::point_data<int>;
using IPolygon = gtl::polygon_data<int>;
using IHoled = gtl::polygon_with_holes_data<int>;
using ISet = gtl::polygon_set_data<int>;

using EK = CGAL::Exact_predicates_exact_constructions_kernel;
using EPolygon = CGAL::Polygon_2<EK>;
using EHoled = CGAL::Polygon_with_holes_2<EK>;
using ESet = CGAL::Polygon_set_2<EK>;

struct Grid {
  double x0, y0, x1, y1, unit;
  std::int64_t nx, ny;   // the box is [0, nx] x [0, ny]
  double x(std::int64_t i) const { return i <= 0 ? x0 : i >= nx ? x1 : x0 + double(i) * unit; }
  double y(std::int64_t j) const { return j <= 0 ? y0 : j >= ny ? y1 : y0 + double(j) * unit; }
};

// Convex counter-clockwise polygon `p` (2 per vertex) clipped by the half-plane
// a x + b y >= c, into `out`.
void clip(const std::vector<double> &p, double a, double b, double c, std::vector<double> &out) {
  out.clear();
  const std::size_t n = p.size() / 2;
  for (std::size_t k = 0; k < n; ++k) {
    const double px = p[2 * k], py = p[2 * k + 1];
    const double qx = p[2 * ((k + 1) % n)], qy = p[2 * ((k + 1) % n) + 1];
    const double sp = a * px + b * py - c, sq = a * qx + b * qy - c;
    if (sp >= 0) { out.push_back(px); out.push_back(py); }
    if ((sp >= 0) != (sq >= 0)) {
      const double t = sp / (sp - sq);
      out.push_back(px + t * (qx - px));
      out.push_back(py + t * (qy - py));
    }
  }
}

// Sum `v` (n counter-clockwise vertices) shrunk by `d` (grid coordinates, doubles) and kept
// `d` inside the box, rounded to the grid; false when nothing with interior is left.
bool shrunk(const double *v, std::int64_t n, const Grid &g, double d, std::vector<double> &a,
            std::vector<double> &b, std::vector<IPoint> &out) {
  a.resize(2 * n);
  for (std::int64_t k = 0; k < n; ++k) {
    a[2 * k] = (v[2 * k] - g.x0) / g.unit;
    a[2 * k + 1] = (v[2 * k + 1] - g.y0) / g.unit;
  }
  const std::vector<double> src = a;
  for (std::int64_t k = 0; k < n && a.size() >= 6; ++k) {
    const double px = src[2 * k], py = src[2 * k + 1];
    const double ex = src[2 * ((k + 1) % n)] - px, ey = src[2 * ((k + 1) % n) + 1] - py;
    const double len = std::hypot(ex, ey);
    if (!(len > 0)) continue;
    // inward normal (-ey, ex) / len of a counter-clockwise edge: n . (x - p) >= d
    const double na = -ey / len, nb = ex / len;
    clip(a, na, nb, na * px + nb * py + d, b);
    a.swap(b);
  }
  const double box[4][3] = {{1, 0, d}, {0, 1, d}, {-1, 0, d - double(g.nx)}, {0, -1, d - double(g.ny)}};
  for (const auto &h : box) {
    if (a.size() < 6) break;
    clip(a, h[0], h[1], h[2], b);
    a.swap(b);
  }
  out.clear();
  for (std::size_t k = 0; k + 1 < a.size(); k += 2) {
    IPoint q(int(std::llround(a[k])), int(std::llround(a[k + 1])));
    if (out.empty() || !(q == out.back())) out.push_back(q);
  }
  while (out.size() > 1 && out.front() == out.back()) out.pop_back();
  if (out.size() < 3) return false;
  double area2 = 0;
  for (std::size_t k = 0; k < out.size(); ++k) {
    const IPoint &p = out[k], &q = out[(k + 1) % out.size()];
    area2 += double(p.x()) * q.y() - double(q.x()) * p.y();
  }
  return area2 > 0;   // counter-clockwise with interior
}

void emit_ring(FreeSlices &out, const Grid &g, const IPolygon &ring) {
  for (auto it = ring.begin(); it != ring.end(); ++it) {
    out.xy.push_back(g.x(it->x()));
    out.xy.push_back(g.y(it->y()));
  }
  out.ring_offsets.push_back(std::int64_t(out.xy.size() / 2));
}

struct Slice {
  std::vector<IHoled> boost;
  std::vector<EHoled> cgal;
  std::int64_t sums = 0, culled = 0, vanished = 0;
};

void slice_boost(const std::vector<double> &xy, const std::vector<std::int64_t> &off, const Grid &g, double d,
                 Slice &out) {
  ISet obstacles;
  std::vector<double> a, b;
  std::vector<IPoint> pts;
  for (std::size_t s = 0; s + 1 < off.size(); ++s) {
    if (!shrunk(&xy[2 * off[s]], off[s + 1] - off[s], g, d, a, b, pts)) {
      ++out.vanished;
      continue;
    }
    obstacles.insert(IPolygon(pts.begin(), pts.end()));
    ++out.sums;
  }
  using namespace gtl::operators;
  ISet free;
  free.insert(gtl::rectangle_data<int>(0, 0, int(g.nx), int(g.ny)));
  free -= obstacles;
  free.get(out.boost);
}

void slice_cgal(const std::vector<double> &xy, const std::vector<std::int64_t> &off, const double *lo,
                const double *hi, Slice &out) {
  std::vector<EPolygon> polys;
  for (std::size_t s = 0; s + 1 < off.size(); ++s) {
    EPolygon p;
    for (std::int64_t i = off[s]; i < off[s + 1]; ++i) p.push_back(EK::Point_2(xy[2 * i], xy[2 * i + 1]));
    polys.push_back(std::move(p));
  }
  out.sums = std::int64_t(polys.size());
  EPolygon box;
  box.push_back(EK::Point_2(lo[0], lo[1]));
  box.push_back(EK::Point_2(hi[0], lo[1]));
  box.push_back(EK::Point_2(hi[0], hi[1]));
  box.push_back(EK::Point_2(lo[0], hi[1]));
  ESet free(box);
  if (!polys.empty()) {
    ESet obstacles;
    obstacles.join(polys.begin(), polys.end());
    free.difference(obstacles);
  }
  free.polygons_with_holes(std::back_inserter(out.cgal));
}

}  // namespace

FreeSlices free_slices(const double *a_xy, const std::int64_t *a_off, std::int64_t na, const std::int64_t *a_group,
                       std::int64_t groups, const PieceSet &b, double cull_tol, const double *box_lo,
                       const double *box_hi, int grid_bits, double shrink, const std::string &method, int threads) {
  const bool cgal = method == "cgal";
  if (!cgal && method != "boost") throw std::invalid_argument("method must be 'boost' or 'cgal'");
  if (grid_bits < 8 || grid_bits > 30) throw std::invalid_argument("grid_bits must be in [8, 30]");
  Grid g{box_lo[0], box_lo[1], box_hi[0], box_hi[1], 0, 0, 0};
  const double size = std::max(box_hi[0] - box_lo[0], box_hi[1] - box_lo[1]);
  if (!(size > 0)) throw std::invalid_argument("the box must have a positive size");
  g.unit = std::ldexp(size, -grid_bits);
  g.nx = std::int64_t(std::ceil((box_hi[0] - box_lo[0]) / g.unit));
  g.ny = std::int64_t(std::ceil((box_hi[1] - box_lo[1]) / g.unit));
  std::vector<std::vector<std::int64_t>> members(groups);
  for (std::int64_t a = 0; a < na; ++a) members[a_group[a]].push_back(a);
  std::vector<Slice> per(groups);
  // the lazy exact kernel's shared numbers are not for threads: CGAL's unions run on this one
  parallel_for(groups, cgal ? 1 : threads, [&](std::int64_t lo, std::int64_t hi) {
    std::vector<double> xy;
    std::vector<std::int64_t> off;
    for (std::int64_t k = lo; k < hi; ++k) {
      kept_sums(members[k], a_xy, a_off, b, cull_tol, xy, off, per[k].culled);
      if (cgal) slice_cgal(xy, off, box_lo, box_hi, per[k]);
      else slice_boost(xy, off, g, shrink, per[k]);
    }
  }, 1, 1);
  FreeSlices out;
  out.unit = cgal ? 0.0 : g.unit;
  out.ring_offsets.push_back(0);
  for (std::int64_t k = 0; k < groups; ++k) {
    Slice &s = per[k];
    out.sums += s.sums;
    out.culled += s.culled;
    out.vanished += s.vanished;
    for (const IHoled &p : s.boost) {
      const std::int64_t id = std::int64_t(out.polygon_group.size());
      out.polygon_group.push_back(k);
      emit_ring(out, g, IPolygon(p.begin(), p.end()));
      out.ring_polygon.push_back(id);
      for (auto h = p.begin_holes(); h != p.end_holes(); ++h) {
        emit_ring(out, g, IPolygon(h->begin(), h->end()));
        out.ring_polygon.push_back(id);
      }
    }
    for (const EHoled &p : s.cgal) {
      const std::int64_t id = std::int64_t(out.polygon_group.size());
      out.polygon_group.push_back(k);
      auto ring = [&](const EPolygon &r) {
        for (auto v = r.vertices_begin(); v != r.vertices_end(); ++v) {
          out.xy.push_back(CGAL::to_double(v->x()));
          out.xy.push_back(CGAL::to_double(v->y()));
        }
        out.ring_offsets.push_back(std::int64_t(out.xy.size() / 2));
        out.ring_polygon.push_back(id);
      };
      ring(p.outer_boundary());
      for (auto h = p.holes_begin(); h != p.holes_end(); ++h) ring(*h);
    }
    s = Slice();
  }
  return out;
}

}  // namespace ebcage
