// Sharper triangle filtration value (notes section 5b): the minimum of a linear potential over
// the closed triangle minus the open balls of its three vertices, by exact candidate enumeration.
#include "core.hpp"
#include "kernel.hpp"

#include <array>
#include <cmath>
#include <limits>

namespace ebcage {

namespace {
struct Tri2 {
  double q[3][2];  // corners in the triangle's plane
  double r[3];     // ball radii (the balls are centred in the plane)
  double g[2];     // in-plane gradient of the potential
  double scale;
  double len[3];   // edge lengths, edge i from corner i to corner i + 1
};

// Permissive membership tests: a boundary point that rounding pushes slightly out must still
// count, because rejecting the true minimiser would overestimate the value (unsound).
inline bool in_triangle(const Tri2 &t, double x, double y) {
  double tol = 1e-9 * t.scale;
  for (int i = 0; i < 3; ++i) {
    const double *a = t.q[i], *b = t.q[(i + 1) % 3];
    double ex = b[0] - a[0], ey = b[1] - a[1];
    // triangle is counter-clockwise: inside is left of every edge
    if ((ex * (y - a[1]) - ey * (x - a[0])) < -tol * t.len[i]) return false;
  }
  return true;
}
inline bool outside_disk(const Tri2 &t, int k, double x, double y) {
  double dx = x - t.q[k][0], dy = y - t.q[k][1];
  double rr = t.r[k] * (1 - 1e-9);
  return dx * dx + dy * dy >= rr * rr;
}
inline bool valid(const Tri2 &t, double x, double y, int skip_a, int skip_b) {
  for (int k = 0; k < 3; ++k)
    if (k != skip_a && k != skip_b && !outside_disk(t, k, x, y)) return false;
  return in_triangle(t, x, y);
}

double min_over_region(const Tri2 &t) {
  double best = kInf;
  auto consider = [&](double x, double y, int sa, int sb) {
    const double v = t.g[0] * x + t.g[1] * y;
    if (v < best && valid(t, x, y, sa, sb)) best = v;  // only a lower value can matter
  };
  // edge / circle intersections
  for (int i = 0; i < 3; ++i) {
    const double *a = t.q[i], *b = t.q[(i + 1) % 3];
    double ex = b[0] - a[0], ey = b[1] - a[1], ee = ex * ex + ey * ey;
    if (ee == 0) continue;
    for (int k = 0; k < 3; ++k) {
      double fx = a[0] - t.q[k][0], fy = a[1] - t.q[k][1];
      double bq = 2 * (fx * ex + fy * ey), cq = fx * fx + fy * fy - t.r[k] * t.r[k];
      double disc = bq * bq - 4 * ee * cq;
      if (disc < 0) {
        if (disc < -1e-12 * bq * bq) continue;
        disc = 0;
      }
      double sq = std::sqrt(disc);
      for (double s : {(-bq - sq) / (2 * ee), (-bq + sq) / (2 * ee)}) {
        if (s < -1e-9 || s > 1 + 1e-9) continue;  // the circle meets the edge's line off the edge
        s = std::min(1.0, std::max(0.0, s));
        consider(a[0] + s * ex, a[1] + s * ey, k, -1);
      }
    }
  }
  // circle / circle intersections
  for (int i = 0; i < 3; ++i) {
    int j = (i + 1) % 3;
    double dx = t.q[j][0] - t.q[i][0], dy = t.q[j][1] - t.q[i][1], d = std::hypot(dx, dy);
    if (d == 0 || d > t.r[i] + t.r[j] || d < std::fabs(t.r[i] - t.r[j])) continue;
    double a = (t.r[i] * t.r[i] - t.r[j] * t.r[j] + d * d) / (2 * d);
    double h = std::sqrt(std::max(0.0, t.r[i] * t.r[i] - a * a));
    double mx = t.q[i][0] + a * dx / d, my = t.q[i][1] + a * dy / d;
    consider(mx - h * dy / d, my + h * dx / d, i, j);
    consider(mx + h * dy / d, my - h * dx / d, i, j);
  }
  // lowest point of each circle
  double gn = std::hypot(t.g[0], t.g[1]);
  if (gn > 0) {
    for (int k = 0; k < 3; ++k)
      consider(t.q[k][0] - t.r[k] * t.g[0] / gn, t.q[k][1] - t.r[k] * t.g[1] / gn, k, -1);
  }
  return best;
}

// The triangle of face row i (its first three vertices), sorted so that both sides of a face
// compute bit-identical values.
std::array<std::int32_t, 3> sorted_face(const std::int32_t *faces, std::int64_t i) {
  std::array<std::int32_t, 3> f = {faces[4 * i], faces[4 * i + 1], faces[4 * i + 2]};
  std::sort(f.begin(), f.end());
  return f;
}

double triangle_value(const double *p0, const double *p1, const double *p2, double r0, double r1,
                      double r2, double gx, double gy) {
  const double P0 = gx * p0[0] + gy * p0[1], P1 = gx * p1[0] + gy * p1[1],
               P2 = gx * p2[0] + gy * p2[1];
  const double vmin = std::min(P0, std::min(P1, P2));
  double e1[3], u[3], e2[3];
  for (int d = 0; d < 3; ++d) { e1[d] = p1[d] - p0[d]; u[d] = p2[d] - p0[d]; }
  double l1 = std::sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
  if (l1 == 0) return vmin;
  for (double &x : e1) x /= l1;
  double ux = u[0] * e1[0] + u[1] * e1[1] + u[2] * e1[2];
  for (int d = 0; d < 3; ++d) e2[d] = u[d] - ux * e1[d];
  double l2 = std::sqrt(e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2]);
  double scale = std::max(l1, std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]));
  if (l2 <= 1e-12 * scale) return vmin;  // degenerate triangle: the vertex minimum is sound
  for (double &x : e2) x /= l2;
  Tri2 t;
  t.q[0][0] = 0; t.q[0][1] = 0;
  t.q[1][0] = l1; t.q[1][1] = 0;
  t.q[2][0] = ux; t.q[2][1] = l2;
  t.r[0] = r0; t.r[1] = r1; t.r[2] = r2;
  t.g[0] = gx * e1[0] + gy * e1[1];
  t.g[1] = gx * e2[0] + gy * e2[1];
  t.scale = scale;
  for (int i = 0; i < 3; ++i)
    t.len[i] = std::hypot(t.q[(i + 1) % 3][0] - t.q[i][0], t.q[(i + 1) % 3][1] - t.q[i][1]);
  double m = min_over_region(t);
  if (m == kInf) return kInf;  // the three balls cover the triangle
  // back off by a rounding margin; the true minimum is never below the vertex minimum
  double gmag = std::hypot(gx, gy);
  return std::max(P0 + m - 1e-9 * gmag * scale, vmin);
}
}  // namespace

void triangle_values_sharp(const double *xyz, const double *radius, double gx, double gy,
                           const std::int32_t *faces, std::int64_t m, double *out, int threads) {
  parallel_for(m, threads, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t i = b; i < e; ++i) {
      const std::array<std::int32_t, 3> f = sorted_face(faces, i);
      out[i] = triangle_value(&xyz[3 * f[0]], &xyz[3 * f[1]], &xyz[3 * f[2]], radius[f[0]], radius[f[1]],
                              radius[f[2]], gx, gy);
    }
  });
}

// ---------------------------------------------------------------------------------------------
// Cone refinement.  Around a lifted sample c with penetration-depth margin d, every pose with
// |dt| + rho |dtheta| < d is in collision (notes section 3).  In lifted coordinates that set is
// the double cone |p_xy - c_xy| + |p_z - c_z| / lambda < d, which is convex and contains the
// inscribed ball of radius d / sqrt(1 + 1/lambda^2).  A sub-triangle whose three corners lie in
// one cone lies in it.  Best-first subdivision of the face (children ordered by the minimum of P
// over their corners, a lower bound of P on them since P is linear) pops the lowest lower bound
// first; the first uncovered sub-triangle at the finest level therefore bounds from below P over
// every uncovered point of the face, hence over every collision-free one.
namespace {
struct Cone { double c[3], d; };

inline bool in_cone(const Cone &k, const double *p, double inv_lam) {
  double dx = p[0] - k.c[0], dy = p[1] - k.c[1];
  return std::sqrt(dx * dx + dy * dy) + std::fabs(p[2] - k.c[2]) * inv_lam < k.d;
}

struct SubTri { double lb; int level; double v[3][3]; };
struct SubTriCmp { bool operator()(const SubTri &a, const SubTri &b) const { return a.lb > b.lb; } };

double cone_bound(const double *p0, const double *p1, const double *p2, const Cone *cones, int nc,
                  double inv_lam, double gx, double gy, int max_level, std::vector<SubTri> &heap) {
  auto P = [&](const double *v) { return gx * v[0] + gy * v[1]; };
  auto make = [&](const double *a, const double *b, const double *c, int level) {
    SubTri s;
    for (int d = 0; d < 3; ++d) { s.v[0][d] = a[d]; s.v[1][d] = b[d]; s.v[2][d] = c[d]; }
    s.lb = std::min(P(a), std::min(P(b), P(c)));
    s.level = level;
    return s;
  };
  heap.clear();
  heap.push_back(make(p0, p1, p2, 0));
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), SubTriCmp());
    SubTri s = heap.back();
    heap.pop_back();
    bool covered = false;
    for (int k = 0; k < nc && !covered; ++k)
      covered = in_cone(cones[k], s.v[0], inv_lam) && in_cone(cones[k], s.v[1], inv_lam) &&
                in_cone(cones[k], s.v[2], inv_lam);
    if (covered) continue;
    if (s.level >= max_level) return s.lb;
    double m[3][3];
    for (int e = 0; e < 3; ++e)
      for (int d = 0; d < 3; ++d) m[e][d] = 0.5 * (s.v[e][d] + s.v[(e + 1) % 3][d]);
    const SubTri kids[4] = {make(s.v[0], m[0], m[2], s.level + 1), make(m[0], s.v[1], m[1], s.level + 1),
                            make(m[2], m[1], s.v[2], s.level + 1), make(m[0], m[1], m[2], s.level + 1)};
    for (const SubTri &k : kids) {
      heap.push_back(k);
      std::push_heap(heap.begin(), heap.end(), SubTriCmp());
    }
  }
  return kInf;
}
}  // namespace

void triangle_values_cone(const double *xyz, const double *reach, double lam, double gx, double gy,
                          const std::int32_t *faces, std::int64_t m, int max_level, double *out,
                          int threads) {
  const double inv_lam = 1.0 / lam, shrink = 1.0 / std::sqrt(1.0 + 1.0 / (lam * lam));
  parallel_for(m, threads, [&](std::int64_t b, std::int64_t e) {
    std::vector<SubTri> heap;
    for (std::int64_t i = b; i < e; ++i) {
      Cone cones[4];  // the face's three vertices and the opposite vertex of its tetrahedron
      for (int k = 0; k < 4; ++k) {
        std::int32_t p = faces[4 * i + k];
        for (int d = 0; d < 3; ++d) cones[k].c[d] = xyz[3 * p + d];
        cones[k].d = reach[p];
      }
      const std::array<std::int32_t, 3> f = sorted_face(faces, i);
      const double *a = &xyz[3 * f[0]], *bb = &xyz[3 * f[1]], *c = &xyz[3 * f[2]];
      double v = triangle_value(a, bb, c, reach[f[0]] * shrink, reach[f[1]] * shrink, reach[f[2]] * shrink,
                                gx, gy);
      if (v < kInf) {
        double scale = 0;
        for (int d = 0; d < 3; ++d)
          scale = std::max(scale, std::max(std::fabs(a[d] - bb[d]), std::fabs(a[d] - c[d])));
        double w = cone_bound(a, bb, c, cones, 4, inv_lam, gx, gy, max_level, heap);
        if (w < kInf) w -= 1e-9 * std::hypot(gx, gy) * scale;
        v = std::max(v, w);
      }
      out[i] = v;
    }
  });
}

}  // namespace ebcage
