// Shared helpers of the ebcage core: threading and packed convex pieces.
#pragma once
#include <algorithm>
#include <cstdint>
#include <thread>
#include <vector>

namespace ebcage {

// Runs fn(begin, end) over [0, n) in contiguous chunks on up to `threads` threads.
// Results must be written per index so that the outcome never depends on the thread count.
template <class Fn>
void parallel_for(std::int64_t n, int threads, Fn fn) {
  if (threads <= 0) threads = std::max(1u, std::thread::hardware_concurrency());
  std::int64_t chunks = std::min<std::int64_t>(threads, std::max<std::int64_t>(1, n / 256));
  if (chunks <= 1) { fn(std::int64_t(0), n); return; }
  std::vector<std::thread> pool;
  for (std::int64_t c = 0; c < chunks; ++c) {
    std::int64_t b = n * c / chunks, e = n * (c + 1) / chunks;
    pool.emplace_back([=, &fn] { fn(b, e); });
  }
  for (auto &t : pool) t.join();
}

// A set of convex polygons (counter-clockwise) stored as one vertex array with offsets.
struct PieceSet {
  std::vector<double> xy;           // 2 * total vertices
  std::vector<std::int64_t> off;    // pieces + 1 offsets into vertices
  std::vector<double> cx, cy, rad;  // bounding circle of each piece
  double extent = 0;                // largest |coordinate| of a vertex (scale of rounding errors)

  PieceSet(const double *v, std::int64_t nv, const std::int64_t *o, std::int64_t np1);
  std::int64_t pieces() const { return std::int64_t(off.size()) - 1; }
};

// Exact translational penetration depth of two convex CCW polygons (separating axis theorem).
// Zero when the interiors are disjoint (separated or touching).
double convex_depth(const double *a, int na, const double *b, int nb);

// Max over piece pairs of the convex depth, object placed at pose (x, y, theta) about its
// reference point (object pieces are given relative to that point).
double pose_depth(const PieceSet &obj, const PieceSet &grip, double x, double y, double th,
                  std::vector<double> &buf);

// Euclidean distance between two convex CCW polygons: 0 when they overlap or touch, else
// the minimum over vertex-to-edge distances in both directions (exact up to rounding).
double convex_distance(const double *a, int na, const double *b, int nb);

// Min over piece pairs of the convex distance, object placed at pose (x, y, theta), minus a
// relative margin of 1e-12 * (|x| + |y| + object extent + gripper extent) so that the value
// never exceeds the true distance; clamped at 0.
double pose_clearance(const PieceSet &obj, const PieceSet &grip, double x, double y, double th,
                      std::vector<double> &buf);

}  // namespace ebcage
