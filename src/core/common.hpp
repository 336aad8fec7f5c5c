// Shared helpers of the ebcage core: threading and packed convex pieces.
#pragma once
#include "interrupt.hpp"

#include <algorithm>
#include <cmath>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace ebcage {

// Runs fn(begin, end) over [0, n) in contiguous chunks (of at least `min_per_thread` indices)
// on up to `threads` threads, each chunk in blocks of at most `block` indices with an interruption point between blocks.  Results
// must be written per index so that the outcome never depends on the thread count.  The
// calling thread waits, running its stop check; an exception of a worker (Interrupted
// included) is rethrown here once every worker has finished.
template <class Fn>
void parallel_for(std::int64_t n, int threads, Fn fn, std::int64_t block = 1024,
                  std::int64_t min_per_thread = 256) {
  auto run = [&fn, block](std::int64_t b, std::int64_t e) {
    for (std::int64_t s = b; s < e; s += block) {
      interruption_point();
      fn(s, std::min(e, s + block));
    }
  };
  if (threads <= 0) threads = std::max(1u, std::thread::hardware_concurrency());
  std::int64_t chunks = std::min<std::int64_t>(threads, std::max<std::int64_t>(1, n / min_per_thread));
  if (chunks <= 1) {
    run(std::int64_t(0), n);
    interruption_point();
    return;
  }
  StopToken *token = current_stop.token;
  std::mutex m;
  std::condition_variable done;
  std::int64_t running = chunks;
  std::exception_ptr error;
  std::vector<std::thread> pool;
  for (std::int64_t c = 0; c < chunks; ++c) {
    std::int64_t b = n * c / chunks, e = n * (c + 1) / chunks;
    pool.emplace_back([=, &run, &m, &done, &running, &error] {
      StopScope scope(token, false);
      std::exception_ptr mine;
      try {
        run(b, e);
      } catch (...) {
        mine = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(m);
      if (mine && !error) error = mine;
      --running;
      done.notify_one();
    });
  }
  {
    std::unique_lock<std::mutex> lock(m);
    while (running > 0) {
      done.wait_for(lock, std::chrono::milliseconds(20));
      if (token && current_stop.owner) {
        lock.unlock();
        token->check_if_due();
        lock.lock();
      }
    }
  }
  for (auto &t : pool) t.join();
  if (error) std::rethrow_exception(error);
  interruption_point();
}

// A set of convex polygons (counter-clockwise) stored as one vertex array with offsets.
struct PieceSet {
  std::vector<double> xy;           // 2 * total vertices
  std::vector<std::int64_t> off;    // pieces + 1 offsets into vertices
  std::vector<double> cx, cy, rad;  // bounding circle of each piece
  double extent = 0;                // largest |coordinate| of a vertex (scale of rounding errors)
  // A uniform grid over the pieces' bounding boxes (broad phase): the pieces whose box meets
  // cell c are cell_items[cell_start[c] .. cell_start[c + 1]).
  double grid_x0 = 0, grid_y0 = 0, cell = 1;
  std::int64_t grid_nx = 0, grid_ny = 0;
  std::vector<std::int64_t> cell_start, cell_items;
  std::vector<double> box;          // each piece's bounding box (x0, y0, x1, y1)

  PieceSet(const double *v, std::int64_t nv, const std::int64_t *o, std::int64_t np1);
  void build_grid();
  std::int64_t pieces() const { return std::int64_t(off.size()) - 1; }
  // Calls fn(piece) once for each piece whose bounding box may meet the box [x0, x1] x [y0, y1]
  // (a superset of those that do); `seen` and `stamp` are the caller's scratch space.
  template <class Fn>
  void near_box(double x0, double y0, double x1, double y1, std::vector<std::int64_t> &seen,
                std::int64_t &stamp, Fn fn) const;
};

template <class Fn>
void PieceSet::near_box(double x0, double y0, double x1, double y1, std::vector<std::int64_t> &seen,
                        std::int64_t &stamp, Fn fn) const {
  if (grid_nx == 0) return;
  if (!(std::isfinite(x0) && std::isfinite(y0) && std::isfinite(x1) && std::isfinite(y1))) {
    for (std::int64_t g = 0; g < pieces(); ++g) fn(g);   // no cell to look in: every piece
    return;
  }
  auto col = [&](double x, std::int64_t n, double o) {
    double c = std::floor((x - o) / cell);
    return std::int64_t(std::clamp(c, -1.0, double(n)));
  };
  std::int64_t i0 = std::max<std::int64_t>(0, col(x0, grid_nx, grid_x0)), i1 = std::min(grid_nx - 1, col(x1, grid_nx, grid_x0));
  std::int64_t j0 = std::max<std::int64_t>(0, col(y0, grid_ny, grid_y0)), j1 = std::min(grid_ny - 1, col(y1, grid_ny, grid_y0));
  if (i0 > i1 || j0 > j1) return;
  if ((i1 - i0 + 1) * (j1 - j0 + 1) > pieces()) {   // more cells than pieces: the pieces' boxes
    for (std::int64_t g = 0; g < pieces(); ++g)
      if (box[4 * g] <= x1 && x0 <= box[4 * g + 2] && box[4 * g + 1] <= y1 && y0 <= box[4 * g + 3]) fn(g);
    return;
  }
  if (seen.size() != off.size()) seen.assign(off.size(), 0);
  ++stamp;
  for (std::int64_t j = j0; j <= j1; ++j)
    for (std::int64_t i = i0; i <= i1; ++i) {
      std::int64_t c = j * grid_nx + i;
      for (std::int64_t k = cell_start[c]; k < cell_start[c + 1]; ++k) {
        std::int64_t g = cell_items[k];
        if (seen[g] == stamp) continue;
        seen[g] = stamp;
        fn(g);
      }
    }
}

// Exact translational penetration depth of two convex CCW polygons (separating axis theorem).
// Zero when the interiors are disjoint (separated or touching).
double convex_depth(const double *a, int na, const double *b, int nb);

// Max over piece pairs of the convex depth, object placed at pose (x, y, theta) about its
// reference point (object pieces are given relative to that point).
double pose_depth(const PieceSet &obj, const PieceSet &grip, double x, double y, double th,
                  std::vector<double> &buf);

// 1 where some piece pair overlaps (pose_depth > 0), else 0; stops at the first overlap.
double pose_overlap(const PieceSet &obj, const PieceSet &grip, double x, double y, double th,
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
