// Regular triangulation (CGAL) of the lifted weighted samples and its alpha = 0 complex.
#include "core.hpp"
#include "kernel.hpp"

#include <CGAL/Regular_triangulation_3.h>
#include <CGAL/Regular_triangulation_cell_base_3.h>
#include <CGAL/Regular_triangulation_vertex_base_3.h>
#include <CGAL/Spatial_sort_traits_adapter_3.h>
#include <CGAL/property_map.h>
#include <CGAL/spatial_sort.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <array>
#include <chrono>
#ifdef EBCAGE_HAVE_TBB
#include <tbb/parallel_sort.h>
#include <tbb/task_group.h>
#endif
#include <condition_variable>
#include <mutex>
#include <thread>
#include <utility>

namespace ebcage {

namespace {
using Vb = CGAL::Triangulation_vertex_base_with_info_3<std::int32_t, K,
                                                        CGAL::Regular_triangulation_vertex_base_3<K>>;
using Cb = CGAL::Triangulation_cell_base_with_info_3<std::int32_t, K,
                                                      CGAL::Regular_triangulation_cell_base_3<K>>;
#ifdef EBCAGE_HAVE_TBB
using Tag = CGAL::Parallel_tag;
#else
using Tag = CGAL::Sequential_tag;
#endif
using Tds = CGAL::Triangulation_data_structure_3<Vb, Cb, Tag>;
using Rt = CGAL::Regular_triangulation_3<K, Tds>;
using WP = K::Weighted_point_3;
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Reorders the points along CGAL's spatial sort of their positions.
void spatially_sort(std::vector<std::pair<WP, std::int32_t>> &pts) {
  std::vector<K::Point_3> bare(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) bare[i] = pts[i].first.point();
  std::vector<std::size_t> order(pts.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  using Traits = CGAL::Spatial_sort_traits_adapter_3<K, decltype(CGAL::make_property_map(bare))>;
  CGAL::spatial_sort(order.begin(), order.end(), Traits(CGAL::make_property_map(bare)));
  std::vector<std::pair<WP, std::int32_t>> sorted;
  sorted.reserve(pts.size());
  for (std::size_t i : order) sorted.push_back(pts[i]);
  pts.swap(sorted);
}

// Sequential insertion in the given order, each point located from the last one's cell (what
// CGAL's range insertion does after sorting), with an interruption point every 1024 points.
void insert_sorted(Rt &rt, const std::vector<std::pair<WP, std::int32_t>> &pts) {
  Rt::Cell_handle hint;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if ((i & 1023) == 0) interruption_point();
    Rt::Locate_type lt;
    int li, lj;
    Rt::Cell_handle c = rt.locate(pts[i].first, lt, li, lj, hint);
    Rt::Vertex_handle v = rt.insert(pts[i].first, lt, c, li, lj);
    if (v != Rt::Vertex_handle()) {
      v->info() = pts[i].second;
      hint = v->cell();
    } else {
      hint = c;  // a hidden point changes nothing
    }
  }
}

#ifdef EBCAGE_HAVE_TBB
// CGAL's parallel insertion run by a helper thread (which takes the calling thread's place in
// TBB) while the calling thread runs its stop check; a stop cancels the TBB work (the chunks
// under way finish) and the interruption point after the insertion throws.
void insert_parallel(Rt &rt, std::vector<std::pair<WP, std::int32_t>> &pts) {
  if (!current_stop.token || !current_stop.owner) {
    rt.insert(pts.begin(), pts.end());
    return;
  }
  StopToken &token = *current_stop.token;
  tbb::task_group_context ctx;
  std::mutex m;
  std::condition_variable cv;
  bool done = false;
  std::exception_ptr error;
  std::thread helper([&] {
    try {
      tbb::task_group group(ctx);
      group.run_and_wait([&] { rt.insert(pts.begin(), pts.end()); });
    } catch (...) {
      error = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(m);
    done = true;
    cv.notify_one();
  });
  {
    std::unique_lock<std::mutex> lock(m);
    while (!done) {
      cv.wait_for(lock, std::chrono::milliseconds(20));
      lock.unlock();
      token.check_if_due();
      if (token.stopped()) ctx.cancel_group_execution();
      lock.lock();
    }
  }
  helper.join();
  if (error) std::rethrow_exception(error);
}
#endif
}  // namespace

struct RegularComplex::Impl {
  Rt rt;
#ifdef EBCAGE_HAVE_TBB
  std::unique_ptr<Rt::Lock_data_structure> lock;
#endif
};

namespace {
// Cell containing the point, chosen independently of the walk's start: a point strictly inside
// a cell has one; on a shared face, edge or vertex the finite incident cell of lowest index
// wins.  -1 outside the convex hull.  `hint` is updated to the located cell.
std::int32_t locate_canonical(const Rt &rt, double x, double y, double z, Rt::Cell_handle &hint) {
  Rt::Locate_type lt;
  int li, lj;
  Rt::Cell_handle c = rt.locate(WP(K::Point_3(x, y, z), 0.0), lt, li, lj, hint);
  hint = c;
  if (lt == Rt::OUTSIDE_CONVEX_HULL || lt == Rt::OUTSIDE_AFFINE_HULL) return -1;
  std::int32_t best = -1;
  auto take = [&](Rt::Cell_handle d) {
    if (!rt.is_infinite(d) && (best < 0 || d->info() < best)) best = d->info();
  };
  if (lt == Rt::CELL) {
    take(c);
  } else if (lt == Rt::FACET) {
    take(c);
    take(c->neighbor(li));
  } else if (lt == Rt::EDGE) {
    Rt::Cell_circulator it = rt.incident_cells(c, li, lj), end = it;
    do { take(it); } while (++it != end);
  } else {  // VERTEX
    std::vector<Rt::Cell_handle> around;
    rt.incident_cells_threadsafe(c->vertex(li), std::back_inserter(around));
    for (Rt::Cell_handle d : around) take(d);
  }
  return best;
}
}  // namespace

std::int64_t RegularComplex::locate(double x, double y, double z) const {
  Rt::Cell_handle hint;
  return locate_canonical(impl->rt, x, y, z, hint);
}

void RegularComplex::locate_many(const double *xyz, std::int64_t n, int threads, std::int32_t *out) const {
  // Concurrent walks only read the triangulation; the answer does not depend on the hint.
  parallel_for(n, threads, [&](std::int64_t b, std::int64_t e) {
    Rt::Cell_handle hint;
    for (std::int64_t i = b; i < e; ++i)
      out[i] = locate_canonical(impl->rt, xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2], hint);
  });
}

namespace {
// Inserts the weighted points (index = info) into rt: in parallel with TBB unless threads == 1.
void triangulate(RegularComplex::Impl &impl, const double *xyz, const double *w, std::int64_t n,
                 int threads) {
  Rt &rt = impl.rt;
  std::vector<std::pair<WP, std::int32_t>> pts;
  pts.reserve(n);
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (std::int64_t i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], xyz[3 * i + d]);
      hi[d] = std::max(hi[d], xyz[3 * i + d]);
    }
    pts.emplace_back(WP(K::Point_3(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]), w[i]), std::int32_t(i));
  }
#ifdef EBCAGE_HAVE_TBB
  if (threads != 1 && n > 1000) {
    CGAL::Bbox_3 box(lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
    impl.lock = std::make_unique<Rt::Lock_data_structure>(box, 50);
    rt.set_lock_data_structure(impl.lock.get());
  }
#endif
  // Sequentially, an interruption point every 1024 points; in parallel, a stop request cancels
  // the TBB work.  The regular triangulation of a point set does not depend on the insertion
  // order (CGAL perturbs degeneracies symbolically) and the numbering below is canonical.
#ifdef EBCAGE_HAVE_TBB
  if (rt.is_parallel()) {
    insert_parallel(rt, pts);
  } else
#endif
  {
    spatially_sort(pts);
    insert_sorted(rt, pts);
  }
  interruption_point();
  rt.set_lock_data_structure(nullptr);
}

// Canonical numbering (cells sorted by their sorted vertex indices, vertices sorted within a
// cell) so that the output never depends on insertion order or thread count.  Sets each finite
// cell's info to its number and fills out.tets, out.neighbors, the cell of each number and the
// CGAL vertex slot of each of our vertices.
void number_cells(Rt &rt, int threads, RegularComplex &out, std::vector<Rt::Cell_handle> &cells,
                  std::vector<int> &slot) {
  std::vector<Rt::Cell_handle> finite;
  finite.reserve(rt.number_of_finite_cells());
  for (auto c = rt.all_cells_begin(); c != rt.all_cells_end(); ++c) {
    c->info() = -1;
    if (!rt.is_infinite(c)) finite.push_back(c);
  }
  std::vector<std::pair<std::array<std::int32_t, 4>, Rt::Cell_handle>> order(finite.size());
  parallel_for(std::int64_t(finite.size()), threads, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t i = b; i < e; ++i) {
      std::array<std::int32_t, 4> q;
      for (int j = 0; j < 4; ++j) q[j] = finite[i]->vertex(j)->info();
      std::sort(q.begin(), q.end());
      order[i] = {q, finite[i]};
    }
  });
  std::vector<Rt::Cell_handle>().swap(finite);
  auto by_vertices = [](const auto &a, const auto &b) { return a.first < b.first; };
#ifdef EBCAGE_HAVE_TBB
  if (threads != 1) tbb::parallel_sort(order.begin(), order.end(), by_vertices);
  else
#endif
    std::sort(order.begin(), order.end(), by_vertices);
  interruption_point();
  const std::int64_t m = std::int64_t(order.size());
  parallel_for(m, threads, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t i = b; i < e; ++i) order[i].second->info() = std::int32_t(i);
  });
  out.tets.resize(4 * std::size_t(m));
  out.neighbors.resize(4 * std::size_t(m));
  cells.resize(m);
  slot.resize(4 * std::size_t(m));
  parallel_for(m, threads, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t i = b; i < e; ++i) {
      Rt::Cell_handle c = order[i].second;
      cells[i] = c;
      for (int j = 0; j < 4; ++j) {
        int k = 0;
        while (c->vertex(k)->info() != order[i].first[j]) ++k;
        slot[4 * i + j] = k;
        out.tets[4 * i + j] = order[i].first[j];
        out.neighbors[4 * i + j] = c->neighbor(k)->info();
      }
    }
  });
}

// Two vertex balls clearly apart (a wide floating-point margin): then no orthogonal sphere of
// radius^2 <= 0 exists for a simplex containing both, which settles the exact predicate's
// answer (LARGER) without evaluating it.
struct BallsApart {
  const double *xyz, *w;
  bool operator()(std::int32_t u, std::int32_t v) const {
    const double *a = &xyz[3 * std::size_t(u)], *b = &xyz[3 * std::size_t(v)];
    double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    double rr = std::sqrt(w[u]) + std::sqrt(w[v]);
    return dx * dx + dy * dy + dz * dz > rr * rr * (1 + 1e-6) + 1e-300;
  }
};

// A tetrahedron is in the alpha = 0 complex iff its orthogonal sphere has radius^2 <= 0.
void classify_tets(const Rt &rt, const std::vector<Rt::Cell_handle> &cells, BallsApart apart, int threads,
                   RegularComplex &out) {
  const auto radius_cmp = rt.geom_traits().compare_weighted_squared_radius_3_object();
  const std::int64_t m = std::int64_t(cells.size());
  out.tet_alpha.assign(m, 0);
  parallel_for(m, threads, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t i = b; i < e; ++i) {
      const std::int32_t *t = &out.tets[4 * i];
      if (apart(t[0], t[1]) || apart(t[0], t[2]) || apart(t[0], t[3]) || apart(t[1], t[2]) ||
          apart(t[1], t[3]) || apart(t[2], t[3]))
        continue;
      const Rt::Cell_handle c = cells[i];
      out.tet_alpha[i] = radius_cmp(c->vertex(0)->point(), c->vertex(1)->point(),
                                    c->vertex(2)->point(), c->vertex(3)->point(), 0.0) != CGAL::LARGER;
    }
  });
}

// A triangle is in it iff a coface is, or its smallest orthogonal sphere has radius^2 <= 0
// and no coface's opposite vertex lies inside that sphere (it is not attached).
void classify_faces(const Rt &rt, const std::vector<Rt::Cell_handle> &cells, const std::vector<int> &slot,
                    BallsApart apart, int threads, RegularComplex &out) {
  const auto radius_cmp = rt.geom_traits().compare_weighted_squared_radius_3_object();
  const auto side = rt.geom_traits().power_side_of_bounded_power_sphere_3_object();
  const std::int64_t m = std::int64_t(cells.size());
  out.face_alpha.assign(4 * std::size_t(m), 0);
  parallel_for(m, threads, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t i = b; i < e; ++i) {
      const Rt::Cell_handle c = cells[i];
      for (int j = 0; j < 4; ++j) {
        std::int32_t nb = out.neighbors[4 * i + j];
        if (nb >= 0 && nb < i) continue;  // classified from the other side
        bool in = out.tet_alpha[i] || (nb >= 0 && out.tet_alpha[nb]);
        if (!in) {
          const int k = slot[4 * i + j];
          const WP &p = c->vertex((k + 1) & 3)->point(), &q = c->vertex((k + 2) & 3)->point(),
                   &r = c->vertex((k + 3) & 3)->point();
          const std::int32_t u = c->vertex((k + 1) & 3)->info(), v = c->vertex((k + 2) & 3)->info(),
                             x = c->vertex((k + 3) & 3)->info();
          if (!apart(u, v) && !apart(u, x) && !apart(v, x) && radius_cmp(p, q, r, 0.0) != CGAL::LARGER) {
            bool attached = side(p, q, r, c->vertex(k)->point()) == CGAL::ON_BOUNDED_SIDE;
            if (!attached && nb >= 0) {
              const Rt::Cell_handle d = cells[nb];
              const WP &o = d->vertex(d->index(c))->point();
              attached = side(p, q, r, o) == CGAL::ON_BOUNDED_SIDE;
            }
            in = !attached;
          }
        }
        out.face_alpha[4 * i + j] = in;
        if (nb >= 0) {  // the same face seen from the neighbour
          int k = 0;
          while (out.neighbors[4 * std::size_t(nb) + k] != i) ++k;
          out.face_alpha[4 * std::size_t(nb) + k] = in;
        }
      }
    }
  });
}
}  // namespace

RegularComplex build_regular_complex(const double *xyz, const double *w, std::int64_t n, int threads) {
  RegularComplex out;
  out.n_points = n;
  out.impl = std::make_shared<RegularComplex::Impl>();
  auto t0 = Clock::now();
  triangulate(*out.impl, xyz, w, n, threads);
  out.n_vertices = out.impl->rt.number_of_vertices();
  out.seconds_triangulation = since(t0);

  auto t1 = Clock::now();
  std::vector<Rt::Cell_handle> cells;
  std::vector<int> slot;  // CGAL vertex slot of our vertex j
  number_cells(out.impl->rt, threads, out, cells, slot);
  const BallsApart apart{xyz, w};
  classify_tets(out.impl->rt, cells, apart, threads, out);
  classify_faces(out.impl->rt, cells, slot, apart, threads, out);
  out.seconds_alpha = since(t1);
  return out;
}

}  // namespace ebcage
