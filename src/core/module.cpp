// nanobind bindings of the ebcage core: numpy arrays in, numpy arrays out.
#include "class_key.hpp"
#include "core.hpp"

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <stdexcept>

namespace nb = nanobind;
using namespace nb::literals;
using namespace ebcage;

namespace {
template <class T>
using In = nb::ndarray<const T, nb::c_contig, nb::device::cpu>;

// Hands a vector to numpy without copying.
template <class T>
nb::ndarray<nb::numpy, T> to_numpy(std::vector<T> &&v, std::vector<std::size_t> shape) {
  auto *heap = new std::vector<T>(std::move(v));
  nb::capsule owner(heap, [](void *p) noexcept { delete static_cast<std::vector<T> *>(p); });
  return nb::ndarray<nb::numpy, T>(heap->data(), shape.size(), shape.data(), owner);
}
// A read-only numpy view of a vector owned by a bound object (kept alive by reference_internal).
template <class T>
nb::ndarray<nb::numpy, const T> view(const std::vector<T> &v, std::vector<std::size_t> shape) {
  return nb::ndarray<nb::numpy, const T>(v.data(), shape.size(), shape.data(), nb::handle());
}

void require(bool ok, const char *msg) {
  if (!ok) throw std::invalid_argument(msg);
}

PieceSet pieces(const In<double> &xy, const In<std::int64_t> &off) {
  require(xy.ndim() == 2 && xy.shape(1) == 2, "piece vertices must have shape (n, 2)");
  require(off.ndim() == 1 && off.shape(0) >= 2, "piece offsets must have at least 2 entries");
  return PieceSet(xy.data(), std::int64_t(xy.shape(0)), off.data(), std::int64_t(off.shape(0)));
}
// Checks face rows (m, 4) of point indices; returns m.
std::int64_t face_rows(const In<std::int32_t> &faces, const In<double> &xyz) {
  require(faces.ndim() == 2 && faces.shape(1) == 4, "faces must have shape (m, 4): triangle and opposite vertex");
  require(xyz.ndim() == 2 && xyz.shape(1) == 3, "points must have shape (n, 3)");
  std::int64_t mm = std::int64_t(faces.shape(0)), np = std::int64_t(xyz.shape(0));
  const std::int32_t *t = faces.data();
  for (std::int64_t i = 0; i < 4 * mm; ++i) require(t[i] >= 0 && t[i] < np, "face vertex index out of range");
  return mm;
}

// Evaluates a per-pose kernel (depth, clearance) over all poses on the worker threads.
template <class Kernel>
nb::ndarray<nb::numpy, double> per_pose(const In<double> &obj_xy, const In<std::int64_t> &obj_off,
                                        const In<double> &grip_xy, const In<std::int64_t> &grip_off,
                                        const In<double> &poses, int threads, Kernel kernel) {
  require(poses.ndim() == 2 && poses.shape(1) == 3, "poses must have shape (n, 3)");
  PieceSet obj = pieces(obj_xy, obj_off), grip = pieces(grip_xy, grip_off);
  std::int64_t n = std::int64_t(poses.shape(0));
  std::vector<double> out(n);
  const double *q = poses.data();
  {
    nb::gil_scoped_release release;
    parallel_for(n, threads, [&](std::int64_t b, std::int64_t e) {
      std::vector<double> buf;
      for (std::int64_t i = b; i < e; ++i) out[i] = kernel(obj, grip, q[3 * i], q[3 * i + 1], q[3 * i + 2], buf);
    });
  }
  return to_numpy(std::move(out), {std::size_t(n)});
}
}  // namespace

NB_MODULE(_core, m) {
  m.doc() = "Compiled core of ebcage (C++17, CGAL).";
#ifdef EBCAGE_HAVE_TBB
  m.attr("HAVE_TBB") = true;
#else
  m.attr("HAVE_TBB") = false;
#endif

  m.def("convex_partition", [](In<double> xy, const std::string &method) {
    require(xy.ndim() == 2 && xy.shape(1) == 2, "polygon must have shape (n, 2)");
    std::vector<std::vector<double>> parts;
    {
      nb::gil_scoped_release release;
      parts = convex_partition(xy.data(), std::int64_t(xy.shape(0)), method);
    }
    nb::list out;
    for (auto &p : parts) {
      std::size_t k = p.size() / 2;
      out.append(to_numpy(std::move(p), {k, 2}));
    }
    return out;
  }, "polygon"_a, "method"_a = "optimal",
  "Convex pieces (counter-clockwise) of a simple polygon with CGAL Partition_2.");

  m.def("penetration_depth", [](In<double> obj_xy, In<std::int64_t> obj_off, In<double> grip_xy,
                                In<std::int64_t> grip_off, In<double> poses, int threads) {
    return per_pose(obj_xy, obj_off, grip_xy, grip_off, poses, threads, pose_depth);
  }, "object_vertices"_a, "object_offsets"_a, "gripper_vertices"_a, "gripper_offsets"_a,
  "poses"_a, "threads"_a = 0,
  "Max over convex piece pairs of the exact translational penetration depth, per pose.");

  m.def("clearance", [](In<double> obj_xy, In<std::int64_t> obj_off, In<double> grip_xy,
                        In<std::int64_t> grip_off, In<double> poses, int threads) {
    return per_pose(obj_xy, obj_off, grip_xy, grip_off, poses, threads, pose_clearance);
  }, "object_vertices"_a, "object_offsets"_a, "gripper_vertices"_a, "gripper_offsets"_a,
  "poses"_a, "threads"_a = 0,
  "Min over convex piece pairs of the Euclidean distance (0 if overlapping or touching), per pose;\n"
  "never larger than the true distance (a relative margin of 1e-12 is subtracted).");

  m.def("convex_depth", [](In<double> a, In<double> b) {
    require(a.ndim() == 2 && a.shape(1) == 2 && b.ndim() == 2 && b.shape(1) == 2,
            "polygons must have shape (n, 2)");
    return convex_depth(a.data(), int(a.shape(0)), b.data(), int(b.shape(0)));
  }, "a"_a, "b"_a, "Exact penetration depth of two convex counter-clockwise polygons.");

  nb::class_<RegularComplex>(m, "RegularComplex")
      .def_ro("n_points", &RegularComplex::n_points)
      .def_ro("n_vertices", &RegularComplex::n_vertices)
      .def_ro("seconds_triangulation", &RegularComplex::seconds_triangulation)
      .def_ro("seconds_alpha", &RegularComplex::seconds_alpha)
      .def_prop_ro("tets", [](const RegularComplex &c) { return view(c.tets, {c.tets.size() / 4, 4}); },
                   nb::rv_policy::reference_internal)
      .def_prop_ro("neighbors", [](const RegularComplex &c) { return view(c.neighbors, {c.neighbors.size() / 4, 4}); },
                   nb::rv_policy::reference_internal)
      .def_prop_ro("tet_in_alpha", [](const RegularComplex &c) { return view(c.tet_alpha, {c.tet_alpha.size()}); },
                   nb::rv_policy::reference_internal)
      .def_prop_ro("face_in_alpha", [](const RegularComplex &c) { return view(c.face_alpha, {c.face_alpha.size() / 4, 4}); },
                   nb::rv_policy::reference_internal)
      .def("locate", &RegularComplex::locate, "x"_a, "y"_a, "z"_a,
           "Index of the finite cell containing the point (-1 outside the convex hull); on a shared\n"
           "face, edge or vertex the incident finite cell of lowest index.")
      .def("locate_many", [](const RegularComplex &c, In<double> xyz, int threads) {
        require(xyz.ndim() == 2 && xyz.shape(1) == 3, "points must have shape (n, 3)");
        std::int64_t n = std::int64_t(xyz.shape(0));
        std::vector<std::int32_t> out(n);
        {
          nb::gil_scoped_release release;
          c.locate_many(xyz.data(), n, threads, out.data());
        }
        return to_numpy(std::move(out), {std::size_t(n)});
      }, "points"_a, "threads"_a = 0,
      "locate() of each row of points (n, 3), in parallel; int32 cell indices, -1 outside.")
      .def("dual_graph_plain", [](const RegularComplex &c) {
        DualGraph g;
        {
          nb::gil_scoped_release release;
          g = dual_graph_plain(c);
        }
        std::size_t nn = g.node_tet.size(), ne = g.edge_node.size();
        return nb::make_tuple(to_numpy(std::move(g.node_tet), {nn}), to_numpy(std::move(g.edge_node), {ne}),
                              to_numpy(std::move(g.edge_face), {ne}), to_numpy(std::move(g.edge_other), {ne}),
                              0, 0, to_numpy(std::move(g.node_certified), {nn}));
      })
      .def("dual_graph_periodic", [](const RegularComplex &c, In<double> xyz, In<double> w,
                                     std::int64_t samples, int R, double height) {
        require(std::int64_t(xyz.shape(0)) == c.n_points && std::int64_t(w.shape(0)) == c.n_points,
                "points do not match the complex");
        require(samples > 0 && c.n_points == samples * (2 * R + 1), "points are not 2R+1 copies of the samples");
        DualGraph g;
        {
          nb::gil_scoped_release release;
          g = dual_graph_periodic(c, xyz.data(), w.data(), samples, R, height);
        }
        std::size_t nn = g.node_tet.size(), ne = g.edge_node.size();
        return nb::make_tuple(to_numpy(std::move(g.node_tet), {nn}), to_numpy(std::move(g.edge_node), {ne}),
                              to_numpy(std::move(g.edge_face), {ne}), to_numpy(std::move(g.edge_other), {ne}),
                              g.missing_translates, g.uncertified, to_numpy(std::move(g.node_certified), {nn}));
      }, "points"_a, "weights"_a, "samples"_a, "copies"_a, "height"_a);

  m.def("class_keys", [](In<std::int32_t> tets, std::int64_t samples, int copies) {
    require(tets.ndim() == 2 && tets.shape(1) == 4, "tetrahedra must have shape (m, 4)");
    require(samples > 0 && copies >= 0, "need samples > 0 and copies >= 0");
    std::int64_t mm = std::int64_t(tets.shape(0)), np = samples * (2 * std::int64_t(copies) + 1);
    const std::int32_t *t = tets.data();
    for (std::int64_t i = 0; i < 4 * mm; ++i) require(t[i] >= 0 && t[i] < np, "vertex index out of range");
    std::vector<std::int64_t> out(4 * mm);
    {
      nb::gil_scoped_release release;
      for (std::int64_t i = 0; i < mm; ++i) {
        int anchor;
        ClassKey k = class_key(&t[4 * i], samples, copies, anchor);
        std::copy(k.begin(), k.end(), &out[4 * i]);
      }
    }
    return to_numpy(std::move(out), {std::size_t(mm), 4});
  }, "tets"_a, "samples"_a, "copies"_a,
  "Translation-class keys (m, 4) of tetrahedra of the periodic stack (points copy-major,\n"
  "`samples` per copy, copies -R..R): equal rows iff one tetrahedron is a translate of the other.\n"
  "The same key as dual_graph_periodic's.");

  m.def("regular_complex", [](In<double> xyz, In<double> w, int threads) {
    require(xyz.ndim() == 2 && xyz.shape(1) == 3, "points must have shape (n, 3)");
    require(w.ndim() == 1 && w.shape(0) == xyz.shape(0), "weights must have shape (n,)");
    require(xyz.shape(0) >= 5, "need at least 5 weighted points for a 3-D triangulation");
    nb::gil_scoped_release release;
    return build_regular_complex(xyz.data(), w.data(), std::int64_t(xyz.shape(0)), threads);
  }, "points"_a, "weights"_a, "threads"_a = 0,
  "Regular triangulation of weighted points (weights = squared radii) and its alpha = 0 complex.");

  m.def("triangle_values_sharp", [](In<double> xyz, In<double> radius, double gx, double gy,
                                    In<std::int32_t> faces, int threads) {
    std::int64_t mm = face_rows(faces, xyz);
    std::vector<double> out(mm);
    {
      nb::gil_scoped_release release;
      triangle_values_sharp(xyz.data(), radius.data(), gx, gy, faces.data(), mm, out.data(), threads);
    }
    return to_numpy(std::move(out), {std::size_t(mm)});
  }, "points"_a, "radii"_a, "gx"_a, "gy"_a, "faces"_a, "threads"_a = 0,
  "Minimum of gx*x + gy*y over each triangle (rows a, b, c, opposite d) minus its vertex balls;\n"
  "inf where the balls cover it.");

  m.def("triangle_values_cone", [](In<double> xyz, In<double> reach, double lam, double gx, double gy,
                                   In<std::int32_t> faces, int max_level, int threads) {
    require(lam > 0 && max_level >= 0 && max_level <= 12, "need lam > 0 and 0 <= max_level <= 12");
    std::int64_t mm = face_rows(faces, xyz);
    std::vector<double> out(mm);
    {
      nb::gil_scoped_release release;
      triangle_values_cone(xyz.data(), reach.data(), lam, gx, gy, faces.data(), mm, max_level, out.data(),
                           threads);
    }
    return to_numpy(std::move(out), {std::size_t(mm)});
  }, "points"_a, "reach"_a, "lam"_a, "gx"_a, "gy"_a, "faces"_a, "max_level"_a = 6, "threads"_a = 0,
  "Sharper triangle values raised by the double-cone collision regions of the four vertices.");

  m.def("void_persistence", [](In<double> node_value, In<std::int32_t> edge_node, In<std::int32_t> edge_other,
                               In<double> edge_value, In<double> candidate) {
    std::int64_t N = std::int64_t(node_value.shape(0)), E = std::int64_t(edge_node.shape(0));
    require(std::int64_t(candidate.shape(0)) == N, "candidate must have one value per node");
    require(std::int64_t(edge_other.shape(0)) == E && std::int64_t(edge_value.shape(0)) == E,
            "edge arrays differ in length");
    for (std::int64_t e = 0; e < E; ++e)
      require(edge_node.data()[e] >= 0 && edge_node.data()[e] < N && edge_other.data()[e] < N,
              "edge endpoint out of range");
    Persistence p;
    {
      nb::gil_scoped_release release;
      p = void_persistence(node_value.data(), N, edge_node.data(), edge_other.data(), edge_value.data(), E,
                           candidate.data());
    }
    std::size_t k = p.birth.size();
    return nb::make_tuple(to_numpy(std::move(p.birth), {k}), to_numpy(std::move(p.death), {k}),
                          to_numpy(std::move(p.node), {k}), to_numpy(std::move(p.edge), {k}),
                          to_numpy(std::move(p.best), {k}),
                          to_numpy(std::move(p.escape_level), {std::size_t(N)}));
  }, "node_value"_a, "edge_node"_a, "edge_other"_a, "edge_value"_a, "candidate"_a,
  "H2 pairs (birth, death, dying node, merging edge, best candidate node) and per-node escape levels.");
}
