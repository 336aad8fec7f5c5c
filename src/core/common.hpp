// Shared helpers of the ebcage core: threading and packed convex pieces.
#pragma once
#include "interrupt.hpp"

#include <algorithm>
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
