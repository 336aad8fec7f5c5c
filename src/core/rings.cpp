// Exact overlap of a placed polygon with holes and a set of polygons with holes, from their
// boundaries: a many-vertex part's convex tiling is made of long slivers, each meeting most of the
// gripper, while its edges are short and meet few gripper edges.
//
// Two polygons' interiors meet if two boundary edges cross properly (a transversal crossing at
// interior points of both: the polygons' interiors are half-planes near it, and two transversal
// half-planes meet).  If no closed boundary edges meet at all, the boundaries are disjoint and
// the interiors meet exactly when a vertex of one polygon's outer ring is inside the other.  Any
// other contact (a vertex on an edge, collinear edges) is left undecided for the convex tilings'
// separating-axis test.  Every decision is an exact orientation test on the placed (rounded)
// coordinates, which are computed as the tilings' placement computes them.
#include "core.hpp"
#include "kernel.hpp"

#include <algorithm>
#include <cmath>

namespace ebcage {
namespace {

constexpr std::int64_t kChain = 8;   // edges of the part per bounding circle

using Point = K::Point_2;

int orient(double ax, double ay, double bx, double by, double cx, double cy) {
  return int(CGAL::orientation(Point(ax, ay), Point(bx, by), Point(cx, cy)));
}

// 1: the closed segments pq and rs cross properly; 0: they do not meet; -1: they touch.
int segments_meet(const double *p, const double *q, const double *r, const double *s) {
  if (std::max(p[0], q[0]) < std::min(r[0], s[0]) || std::max(r[0], s[0]) < std::min(p[0], q[0]) ||
      std::max(p[1], q[1]) < std::min(r[1], s[1]) || std::max(r[1], s[1]) < std::min(p[1], q[1]))
    return 0;
  const int o1 = orient(p[0], p[1], q[0], q[1], r[0], r[1]), o2 = orient(p[0], p[1], q[0], q[1], s[0], s[1]);
  if (o1 != 0 && o1 == o2) return 0;
  const int o3 = orient(r[0], r[1], s[0], s[1], p[0], p[1]), o4 = orient(r[0], r[1], s[0], s[1], q[0], q[1]);
  if (o3 != 0 && o3 == o4) return 0;
  if (o1 != 0 && o2 != 0 && o3 != 0 && o4 != 0) return 1;   // opposite signs on both: proper
  return -1;   // an end on the other segment (collinear ones meet: their boxes overlap)
}

// Crossing parity of the ray from (x, y) towards +x over rings [r0, r1) of `ring_off` in `xy`:
// 1 inside, 0 outside, -1 on an edge (exact).
int point_in(double x, double y, const double *xy, const std::int64_t *ring_off, std::int64_t r0,
             std::int64_t r1) {
  bool inside = false;
  for (std::int64_t r = r0; r < r1; ++r) {
    const std::int64_t b = ring_off[r], e = ring_off[r + 1];
    for (std::int64_t i = b; i < e; ++i) {
      const std::int64_t j = (i + 1 == e) ? b : i + 1;
      const double ax = xy[2 * i], ay = xy[2 * i + 1], bx = xy[2 * j], by = xy[2 * j + 1];
      if ((ay > y) == (by > y)) {
        if (ay == y && by == y && std::min(ax, bx) <= x && x <= std::max(ax, bx)) return -1;
        continue;
      }
      const int o = orient(ax, ay, bx, by, x, y);
      if (o == 0) return -1;
      if ((by > ay) == (o > 0)) inside = !inside;   // the edge passes to the right of the point
    }
  }
  return inside ? 1 : 0;
}

}  // namespace

// Every edge of the rings as a two-vertex piece: the pieces' grid is the edges' broad phase.
static PieceSet ring_edges(const double *xy, const std::int64_t *ring_off, std::int64_t nr1) {
  std::vector<double> seg;
  std::vector<std::int64_t> off{0};
  for (std::int64_t r = 0; r + 1 < nr1; ++r)
    for (std::int64_t i = ring_off[r]; i < ring_off[r + 1]; ++i) {
      const std::int64_t j = (i + 1 == ring_off[r + 1]) ? ring_off[r] : i + 1;
      seg.insert(seg.end(), {xy[2 * i], xy[2 * i + 1], xy[2 * j], xy[2 * j + 1]});
      off.push_back(off.back() + 2);
    }
  return PieceSet(seg.data(), std::int64_t(seg.size() / 2), off.data(), std::int64_t(off.size()));
}

RingSet::RingSet(const double *v, std::int64_t nv, const std::int64_t *ro, std::int64_t nr1,
                 const std::int64_t *po, std::int64_t np1)
    : xy(v, v + 2 * nv), ring_off(ro, ro + nr1), poly_off(po, po + np1), edges(ring_edges(v, ro, nr1)) {
  double extent = 0;
  for (double t : xy) extent = std::max(extent, std::fabs(t));
  for (std::int64_t r = 0; r + 1 < nr1; ++r) {
    const std::int64_t b = ring_off[r], e = ring_off[r + 1];
    for (std::int64_t i = b; i < e; i += kChain) {
      const std::int64_t len = std::min<std::int64_t>(kChain, e - i);
      double sx = 0, sy = 0;   // the chain's edges lie in the hull of vertices i .. i + len
      for (std::int64_t k = 0; k <= len; ++k) {
        const std::int64_t m = (i + k >= e) ? b + (i + k - e) : i + k;
        sx += xy[2 * m]; sy += xy[2 * m + 1];
      }
      sx /= double(len + 1); sy /= double(len + 1);
      double rad = 0;
      for (std::int64_t k = 0; k <= len; ++k) {
        const std::int64_t m = (i + k >= e) ? b + (i + k - e) : i + k;
        rad = std::max(rad, std::hypot(xy[2 * m] - sx, xy[2 * m + 1] - sy));
      }
      chain_ring.push_back(r); chain_start.push_back(i); chain_len.push_back(len);
      chain_cx.push_back(sx); chain_cy.push_back(sy);
      chain_r.push_back(rad * (1 + 1e-9) + 1e-12 * extent);   // covers the placement's rounding
    }
  }
  for (std::int64_t p = 0; p + 1 < np1; ++p) {
    double x0 = kInf, y0 = kInf, x1 = -kInf, y1 = -kInf;
    for (std::int64_t i = ring_off[poly_off[p]]; i < ring_off[poly_off[p] + 1]; ++i) {
      x0 = std::min(x0, xy[2 * i]); x1 = std::max(x1, xy[2 * i]);
      y0 = std::min(y0, xy[2 * i + 1]); y1 = std::max(y1, xy[2 * i + 1]);
    }
    box.insert(box.end(), {x0, y0, x1, y1});
  }
}

int rings_overlap(const RingSet &part, const RingSet &grip, double x, double y, double th,
                  std::vector<double> &buf) {
  const double c = std::cos(th), s = std::sin(th);
  const std::int64_t nv = std::int64_t(part.xy.size() / 2);
  buf.resize(2 * nv);
  double x0 = kInf, y0 = kInf, x1 = -kInf, y1 = -kInf;
  for (std::int64_t i = 0; i < nv; ++i) {   // as the tilings are placed (geometry.cpp)
    const double vx = part.xy[2 * i], vy = part.xy[2 * i + 1];
    buf[2 * i] = c * vx - s * vy + x;
    buf[2 * i + 1] = s * vx + c * vy + y;
    x0 = std::min(x0, buf[2 * i]); x1 = std::max(x1, buf[2 * i]);
    y0 = std::min(y0, buf[2 * i + 1]); y1 = std::max(y1, buf[2 * i + 1]);
  }
  // the part's edges chain by chain (a bounding circle each, placed): one grid query a chain,
  // starting at the chain that decided the last pose (neighbouring poses collide alike)
  thread_local std::vector<std::int64_t> seen, near;
  thread_local std::int64_t stamp = 0, hint = 0;
  if (seen.size() != grip.edges.off.size()) { seen.assign(grip.edges.off.size(), 0); stamp = 0; }
  bool touch = false, cross = false;
  const std::int64_t chains = std::int64_t(part.chain_start.size());
  if (hint >= chains) hint = 0;
  for (std::int64_t k = 0; k < chains && !cross; ++k) {
    const std::int64_t ch = (hint + k) % chains;
    const double ccx = c * part.chain_cx[ch] - s * part.chain_cy[ch] + x;
    const double ccy = s * part.chain_cx[ch] + c * part.chain_cy[ch] + y, r = part.chain_r[ch];
    near.clear();
    grip.edges.near_box(ccx - r, ccy - r, ccx + r, ccy + r, seen, stamp, [&](std::int64_t g) { near.push_back(g); });
    if (near.empty()) continue;
    const std::int64_t ring = part.chain_ring[ch], b = part.ring_off[ring], e = part.ring_off[ring + 1];
    for (std::int64_t i = part.chain_start[ch]; i < part.chain_start[ch] + part.chain_len[ch] && !cross; ++i) {
      const std::int64_t j = (i + 1 == e) ? b : i + 1;
      const double *p = &buf[2 * i], *q = &buf[2 * j];
      for (std::int64_t g : near) {
        const int m = segments_meet(p, q, &grip.edges.xy[4 * g], &grip.edges.xy[4 * g + 2]);
        if (m == 1) { cross = true; hint = ch; break; }
        touch = touch || m == -1;
      }
    }
  }
  if (cross) return 1;
  if (touch) return -1;
  // disjoint boundaries: nested or apart
  const std::int64_t rings = std::int64_t(part.ring_off.size()) - 1;
  const std::int64_t polys = std::int64_t(grip.poly_off.size()) - 1;
  for (std::int64_t g = 0; g < polys; ++g) {
    const double *bx = &grip.box[4 * g];
    if (buf[0] >= bx[0] && buf[0] <= bx[2] && buf[1] >= bx[1] && buf[1] <= bx[3]) {
      const int in = point_in(buf[0], buf[1], grip.xy.data(), grip.ring_off.data(), grip.poly_off[g],
                              grip.poly_off[g + 1]);
      if (in != 0) return in;
    }
    const double *w = &grip.xy[2 * grip.ring_off[grip.poly_off[g]]];
    if (w[0] >= x0 && w[0] <= x1 && w[1] >= y0 && w[1] <= y1) {
      const int in = point_in(w[0], w[1], buf.data(), part.ring_off.data(), 0, rings);
      if (in != 0) return in;
    }
  }
  return 0;
}

}  // namespace ebcage
