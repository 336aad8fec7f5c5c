// Geometry kernels: convex penetration depth by the separating axis theorem and the
// Euclidean clearance between placed convex pieces.
#include "common.hpp"

#include <cmath>
#include <limits>

namespace ebcage {

static constexpr double kHuge = std::numeric_limits<double>::max();

PieceSet::PieceSet(const double *v, std::int64_t nv, const std::int64_t *o, std::int64_t np1)
    : xy(v, v + 2 * nv), off(o, o + np1) {
  for (std::int64_t p = 0; p + 1 < np1; ++p) {
    double sx = 0, sy = 0;
    std::int64_t b = off[p], e = off[p + 1];
    for (std::int64_t i = b; i < e; ++i) { sx += xy[2 * i]; sy += xy[2 * i + 1]; }
    sx /= double(e - b); sy /= double(e - b);
    double r = 0;
    for (std::int64_t i = b; i < e; ++i)
      r = std::max(r, std::hypot(xy[2 * i] - sx, xy[2 * i + 1] - sy));
    cx.push_back(sx); cy.push_back(sy); rad.push_back(r * (1 + 1e-12));
  }
  for (double c : xy) extent = std::max(extent, std::fabs(c));
  build_grid();
}

// The grid of the broad phase: cells about as large as the pieces' boxes on average (at most
// 256 a side); each piece is listed in every cell its bounding box meets.
void PieceSet::build_grid() {
  const std::int64_t n = pieces();
  if (n <= 0) return;
  box.assign(4 * n, 0.0);
  double X0 = kHuge, Y0 = kHuge, X1 = -kHuge, Y1 = -kHuge, sum = 0;
  for (std::int64_t p = 0; p < n; ++p) {
    double x0 = kHuge, y0 = kHuge, x1 = -kHuge, y1 = -kHuge;
    for (std::int64_t i = off[p]; i < off[p + 1]; ++i) {
      x0 = std::min(x0, xy[2 * i]); x1 = std::max(x1, xy[2 * i]);
      y0 = std::min(y0, xy[2 * i + 1]); y1 = std::max(y1, xy[2 * i + 1]);
    }
    box[4 * p] = x0; box[4 * p + 1] = y0; box[4 * p + 2] = x1; box[4 * p + 3] = y1;
    X0 = std::min(X0, x0); Y0 = std::min(Y0, y0); X1 = std::max(X1, x1); Y1 = std::max(Y1, y1);
    sum += std::max(x1 - x0, y1 - y0);
  }
  if (!(X1 >= X0 && Y1 >= Y0)) return;
  const double span = std::max({X1 - X0, Y1 - Y0, 1e-300});
  cell = std::max(sum / double(n), span / 256.0);
  grid_x0 = X0; grid_y0 = Y0;
  grid_nx = std::min<std::int64_t>(256, std::int64_t((X1 - X0) / cell) + 1);
  grid_ny = std::min<std::int64_t>(256, std::int64_t((Y1 - Y0) / cell) + 1);
  auto cells_of = [&](std::int64_t p, std::int64_t &i0, std::int64_t &i1, std::int64_t &j0, std::int64_t &j1) {
    i0 = std::clamp<std::int64_t>(std::int64_t(std::floor((box[4 * p] - X0) / cell)), 0, grid_nx - 1);
    i1 = std::clamp<std::int64_t>(std::int64_t(std::floor((box[4 * p + 2] - X0) / cell)), 0, grid_nx - 1);
    j0 = std::clamp<std::int64_t>(std::int64_t(std::floor((box[4 * p + 1] - Y0) / cell)), 0, grid_ny - 1);
    j1 = std::clamp<std::int64_t>(std::int64_t(std::floor((box[4 * p + 3] - Y0) / cell)), 0, grid_ny - 1);
  };
  cell_start.assign(grid_nx * grid_ny + 1, 0);
  std::int64_t i0, i1, j0, j1;
  for (std::int64_t p = 0; p < n; ++p) {
    cells_of(p, i0, i1, j0, j1);
    for (std::int64_t j = j0; j <= j1; ++j)
      for (std::int64_t i = i0; i <= i1; ++i) ++cell_start[j * grid_nx + i + 1];
  }
  for (std::size_t c = 1; c < cell_start.size(); ++c) cell_start[c] += cell_start[c - 1];
  cell_items.resize(cell_start.back());
  std::vector<std::int64_t> fill(cell_start.begin(), cell_start.end() - 1);
  for (std::int64_t p = 0; p < n; ++p) {
    cells_of(p, i0, i1, j0, j1);
    for (std::int64_t j = j0; j <= j1; ++j)
      for (std::int64_t i = i0; i <= i1; ++i) cell_items[fill[j * grid_nx + i]++] = p;
  }
}

// Minimum over the outward edge normals n of `a` of max_a(n) - min_b(n); <= 0 means separated.
static double one_sided_depth(const double *a, int na, const double *b, int nb) {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < na; ++i) {
    int j = (i + 1 == na) ? 0 : i + 1;
    double ex = a[2 * j] - a[2 * i], ey = a[2 * j + 1] - a[2 * i + 1];
    double len = std::hypot(ex, ey);
    if (len == 0) continue;
    double nx = ey / len, ny = -ex / len;  // outward for counter-clockwise order
    double amax = nx * a[2 * i] + ny * a[2 * i + 1];
    double bmin = std::numeric_limits<double>::infinity();
    for (int k = 0; k < nb; ++k) bmin = std::min(bmin, nx * b[2 * k] + ny * b[2 * k + 1]);
    double d = amax - bmin;
    if (d <= 0) return 0.0;
    best = std::min(best, d);
  }
  return best;
}

double convex_depth(const double *a, int na, const double *b, int nb) {
  double da = one_sided_depth(a, na, b, nb);
  if (da <= 0) return 0.0;
  double db = one_sided_depth(b, nb, a, na);
  if (db <= 0) return 0.0;
  return std::min(da, db);
}

// Vertices of object piece p rotated by (c, s) = (cos, sin) and translated by (x, y), into buf.
static void place_piece(const PieceSet &obj, std::int64_t p, double c, double s, double x, double y,
                        std::vector<double> &buf) {
  std::int64_t b = obj.off[p], n = obj.off[p + 1] - b;
  buf.resize(2 * n);
  for (std::int64_t i = 0; i < n; ++i) {
    double vx = obj.xy[2 * (b + i)], vy = obj.xy[2 * (b + i) + 1];
    buf[2 * i] = c * vx - s * vy + x;
    buf[2 * i + 1] = s * vx + c * vy + y;
  }
}

// Max (or, with `first`, any positive) convex depth over the piece pairs whose bounding
// circles meet; the gripper's grid gives the candidates of each placed object piece (pieces
// whose boxes are apart cannot overlap, so the result is the same as over all pairs).
static double placed_depth(const PieceSet &obj, const PieceSet &grip, double x, double y, double th,
                           std::vector<double> &buf, bool first) {
  const double c = std::cos(th), s = std::sin(th);
  double depth = 0;
  thread_local std::vector<std::int64_t> seen;
  thread_local std::int64_t stamp = 0;
  if (seen.size() != grip.off.size()) { seen.assign(grip.off.size(), 0); stamp = 0; }
  for (std::int64_t p = 0; p < obj.pieces(); ++p) {
    double pcx = c * obj.cx[p] - s * obj.cy[p] + x, pcy = s * obj.cx[p] + c * obj.cy[p] + y;
    const double rp = obj.rad[p];
    bool transformed = false;
    const std::int64_t n = obj.off[p + 1] - obj.off[p];
    grip.near_box(pcx - rp, pcy - rp, pcx + rp, pcy + rp, seen, stamp, [&](std::int64_t g) {
      if (first && depth > 0) return;
      double dx = pcx - grip.cx[g], dy = pcy - grip.cy[g], rr = rp + grip.rad[g];
      if (dx * dx + dy * dy >= rr * rr) return;  // bounding circles apart: no overlap
      if (!transformed) {
        place_piece(obj, p, c, s, x, y, buf);
        transformed = true;
      }
      std::int64_t gb = grip.off[g];
      double d = convex_depth(buf.data(), int(n), &grip.xy[2 * gb], int(grip.off[g + 1] - gb));
      depth = std::max(depth, d);
    });
    if (first && depth > 0) break;
  }
  return depth;
}

double pose_depth(const PieceSet &obj, const PieceSet &grip, double x, double y, double th,
                  std::vector<double> &buf) {
  return placed_depth(obj, grip, x, y, th, buf, false);
}

double pose_overlap(const PieceSet &obj, const PieceSet &grip, double x, double y, double th,
                    std::vector<double> &buf) {
  return placed_depth(obj, grip, x, y, th, buf, true) > 0 ? 1.0 : 0.0;
}

// Squared distance from point (px, py) to the segment from (ax, ay) to (bx, by).
static double point_segment_dist2(double px, double py, double ax, double ay, double bx, double by) {
  double ex = bx - ax, ey = by - ay, wx = px - ax, wy = py - ay;
  double ee = ex * ex + ey * ey;
  double t = ee > 0 ? std::clamp((wx * ex + wy * ey) / ee, 0.0, 1.0) : 0.0;
  double dx = wx - t * ex, dy = wy - t * ey;
  return dx * dx + dy * dy;
}

// Min over the vertices of `a` and the edges of `b` of the squared vertex-to-edge distance.
static double vertex_edge_dist2(const double *a, int na, const double *b, int nb, double best) {
  for (int k = 0; k < na; ++k) {
    const double px = a[2 * k], py = a[2 * k + 1];
    for (int i = 0; i < nb; ++i) {
      int j = (i + 1 == nb) ? 0 : i + 1;
      best = std::min(best, point_segment_dist2(px, py, b[2 * i], b[2 * i + 1], b[2 * j], b[2 * j + 1]));
    }
  }
  return best;
}

double convex_distance(const double *a, int na, const double *b, int nb) {
  // Interiors overlapping: distance 0.  Otherwise the two closed convex sets are disjoint or
  // touch, and a closest pair of points always has a vertex of one polygon at one end.
  if (convex_depth(a, na, b, nb) > 0) return 0.0;
  double best = vertex_edge_dist2(a, na, b, nb, std::numeric_limits<double>::infinity());
  best = vertex_edge_dist2(b, nb, a, na, best);
  return std::sqrt(best);
}

double pose_clearance(const PieceSet &obj, const PieceSet &grip, double x, double y, double th,
                      std::vector<double> &buf) {
  const double c = std::cos(th), s = std::sin(th);
  double best = std::numeric_limits<double>::infinity();
  for (std::int64_t p = 0; p < obj.pieces() && best > 0; ++p) {
    double pcx = c * obj.cx[p] - s * obj.cy[p] + x, pcy = s * obj.cx[p] + c * obj.cy[p] + y;
    bool transformed = false;
    const std::int64_t n = obj.off[p + 1] - obj.off[p];
    for (std::int64_t g = 0; g < grip.pieces() && best > 0; ++g) {
      // bounding circles: the pair's distance is at least the gap between them
      double gap = std::hypot(pcx - grip.cx[g], pcy - grip.cy[g]) - (obj.rad[p] + grip.rad[g]);
      if (gap >= best) continue;
      if (!transformed) {
        place_piece(obj, p, c, s, x, y, buf);
        transformed = true;
      }
      std::int64_t gb = grip.off[g];
      best = std::min(best, convex_distance(buf.data(), int(n), &grip.xy[2 * gb], int(grip.off[g + 1] - gb)));
    }
  }
  // rounding of the placement and of the distances is far below this relative margin
  const double margin = 1e-12 * (std::fabs(x) + std::fabs(y) + obj.extent + grip.extent);
  return std::max(0.0, best - margin);
}

}  // namespace ebcage
