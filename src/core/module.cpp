// nanobind bindings of the ebcage core: numpy arrays in, numpy arrays out.
#include "class_key.hpp"
#include "core.hpp"

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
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

// Python's thread ident of the main thread, the only one whose signal handlers run.
unsigned long main_thread_ident = 0;

// Runs the pending signal handlers (with the GIL); true when one raised, e.g. KeyboardInterrupt.
bool python_signal_raised() {
  nb::gil_scoped_acquire acquire;
  return PyErr_CheckSignals() != 0;
}

// Runs work() without the GIL.  On the main thread it stops on Ctrl-C: the signal handlers run
// every 0.1 s inside long loops, and the exception one raises is raised here.
template <class Work>
void without_gil(Work &&work) {
  const bool main = PyThread_get_thread_ident() == main_thread_ident;
  StopToken token(main ? &python_signal_raised : nullptr, 0.1);
  try {
    nb::gil_scoped_release release;
    StopScope scope(&token, true);
    work();
  } catch (const Interrupted &) {
    if (!PyErr_Occurred()) PyErr_SetNone(PyExc_KeyboardInterrupt);
    throw nb::python_error();
  }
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
  without_gil([&] {
    parallel_for(n, threads, [&](std::int64_t b, std::int64_t e) {
      std::vector<double> buf;
      for (std::int64_t i = b; i < e; ++i) out[i] = kernel(obj, grip, q[3 * i], q[3 * i + 1], q[3 * i + 2], buf);
    });
  });
  return to_numpy(std::move(out), {std::size_t(n)});
}
}  // namespace

NB_MODULE(_core, m) {
  m.doc() = "Compiled core of ebcage (C++17, CGAL).";
  main_thread_ident = nb::cast<unsigned long>(nb::module_::import_("threading").attr("main_thread")().attr("ident"));
#ifdef EBCAGE_HAVE_TBB
  m.attr("HAVE_TBB") = true;
#else
  m.attr("HAVE_TBB") = false;
#endif

  m.def("convex_partition", [](In<double> xy, const std::string &method) {
    require(xy.ndim() == 2 && xy.shape(1) == 2, "polygon must have shape (n, 2)");
    std::vector<std::vector<double>> parts;
    without_gil([&] {
      parts = convex_partition(xy.data(), std::int64_t(xy.shape(0)), method);
    });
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

  m.def("overlapping", [](In<double> obj_xy, In<std::int64_t> obj_off, In<double> grip_xy,
                          In<std::int64_t> grip_off, In<double> poses, int threads) {
    auto depth = per_pose(obj_xy, obj_off, grip_xy, grip_off, poses, threads, pose_overlap);
    std::vector<std::uint8_t> out(depth.shape(0));
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = depth.data()[i] > 0;
    return to_numpy(std::move(out), {out.size()});
  }, "object_vertices"_a, "object_offsets"_a, "gripper_vertices"_a, "gripper_offsets"_a,
  "poses"_a, "threads"_a = 0,
  "1 where some convex piece pair overlaps (penetration_depth > 0: interiors meet), else 0, per\n"
  "pose (uint8); stops at the first overlapping pair.");

  m.def("rings_overlap", [](In<double> obj_xy, In<std::int64_t> obj_rings, In<double> grip_xy,
                            In<std::int64_t> grip_rings, In<std::int64_t> grip_polygons, In<double> poses,
                            int threads) {
    require(obj_xy.ndim() == 2 && obj_xy.shape(1) == 2 && grip_xy.ndim() == 2 && grip_xy.shape(1) == 2,
            "ring vertices must have shape (n, 2)");
    require(poses.ndim() == 2 && poses.shape(1) == 3, "poses must have shape (n, 3)");
    auto offsets_ok = [](const In<std::int64_t> &off, std::int64_t last) {
      const std::int64_t n = std::int64_t(off.shape(0));
      if (off.ndim() != 1 || n < 2 || off.data()[0] != 0 || off.data()[n - 1] != last) return false;
      for (std::int64_t i = 1; i < n; ++i)
        if (off.data()[i] < off.data()[i - 1] + 1) return false;
      return true;
    };
    const std::int64_t obj_n = std::int64_t(obj_rings.shape(0)), grip_n = std::int64_t(grip_rings.shape(0));
    require(offsets_ok(obj_rings, std::int64_t(obj_xy.shape(0))) && offsets_ok(grip_rings, std::int64_t(grip_xy.shape(0))),
            "ring offsets must rise from 0 to the vertex count");
    require(offsets_ok(grip_polygons, grip_n - 1), "polygon offsets must rise from 0 to the ring count");
    const std::int64_t one[2] = {0, obj_n - 1};
    RingSet part(obj_xy.data(), std::int64_t(obj_xy.shape(0)), obj_rings.data(), obj_n, one, 2);
    RingSet grip(grip_xy.data(), std::int64_t(grip_xy.shape(0)), grip_rings.data(), grip_n, grip_polygons.data(),
                 std::int64_t(grip_polygons.shape(0)));
    const std::int64_t n = std::int64_t(poses.shape(0));
    std::vector<std::int8_t> out(n);
    const double *q = poses.data();
    without_gil([&] {
      parallel_for(n, threads, [&](std::int64_t b, std::int64_t e) {
        std::vector<double> buf;
        for (std::int64_t i = b; i < e; ++i)
          out[i] = std::int8_t(rings_overlap(part, grip, q[3 * i], q[3 * i + 1], q[3 * i + 2], buf));
      });
    });
    return to_numpy(std::move(out), {std::size_t(n)});
  }, "object_vertices"_a, "object_rings"_a, "gripper_vertices"_a, "gripper_rings"_a, "gripper_polygons"_a,
  "poses"_a, "threads"_a = 0,
  "Whether the part (one polygon: its outer ring, then its holes) placed at each pose and the\n"
  "gripper polygons (rings grouped by gripper_polygons, outer ring first) have interiors that\n"
  "meet, decided exactly from the boundaries (int8): 1 they do (edges cross properly, or one lies\n"
  "inside the other), 0 they do not, -1 the boundaries touch (undecided: ask the convex tilings).");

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

  nb::class_<ConvexSums>(m, "ConvexSums",
      "Minkowski sums of convex pieces per group (read-only views of the core's arrays).\n\n"
      "vertices : float64 (v, 2), counter-clockwise vertices of each kept sum, group by group\n"
      "offsets : int64 (sums + 1,), sum i is vertices[offsets[i]:offsets[i + 1]]\n"
      "group : int64 (sums,), the group (slab) of each sum\n"
      "cloud : int64 (sums,), the point cloud of each sum\n"
      "culled : int, sums dropped as lying inside a larger one of their group")
      .def_prop_ro("vertices", [](const ConvexSums &c) { return view(c.xy, {c.xy.size() / 2, 2}); },
                   nb::rv_policy::reference_internal, "float64 (v, 2): vertices of the kept sums")
      .def_prop_ro("offsets", [](const ConvexSums &c) { return view(c.offsets, {c.offsets.size()}); },
                   nb::rv_policy::reference_internal, "int64 (sums + 1,): where each sum's vertices start")
      .def_prop_ro("group", [](const ConvexSums &c) { return view(c.group, {c.group.size()}); },
                   nb::rv_policy::reference_internal, "int64 (sums,): group of each sum")
      .def_prop_ro("cloud", [](const ConvexSums &c) { return view(c.cloud, {c.cloud.size()}); },
                   nb::rv_policy::reference_internal, "int64 (sums,): point cloud of each sum")
      .def_ro("culled", &ConvexSums::culled, "sums dropped as lying inside a larger one");

  m.def("convex_sums", [](In<double> cloud_xy, In<std::int64_t> cloud_off, In<std::int64_t> cloud_group,
                          std::int64_t groups, In<double> piece_xy, In<std::int64_t> piece_off, double cull_tol,
                          int threads) {
    require(cloud_xy.ndim() == 2 && cloud_xy.shape(1) == 2, "cloud vertices must have shape (n, 2)");
    require(cloud_off.ndim() == 1 && cloud_off.shape(0) >= 1, "cloud offsets must have at least 1 entry");
    const std::int64_t na = std::int64_t(cloud_off.shape(0)) - 1, nv = std::int64_t(cloud_xy.shape(0));
    require(cloud_group.ndim() == 1 && std::int64_t(cloud_group.shape(0)) == na, "need one group per cloud");
    require(groups >= 0, "groups must be >= 0");
    const std::int64_t *o = cloud_off.data(), *g = cloud_group.data();
    require(o[0] == 0 && o[na] == nv, "cloud offsets must run from 0 to the vertex count");
    for (std::int64_t a = 0; a < na; ++a) {
      require(o[a] <= o[a + 1], "cloud offsets must not decrease");
      require(g[a] >= 0 && g[a] < groups, "cloud group out of range");
    }
    PieceSet b = pieces(piece_xy, piece_off);
    ConvexSums out;
    without_gil([&] { out = convex_sums(cloud_xy.data(), o, na, g, groups, b, cull_tol, threads); });
    return out;
  }, "cloud_vertices"_a, "cloud_offsets"_a, "cloud_group"_a, "groups"_a, "piece_vertices"_a, "piece_offsets"_a,
  "cull_tol"_a = -1.0, "threads"_a = 0,
  "Per group and per pair (point cloud a of that group, convex piece b), the convex hull of\n"
  "{b_i - a_j} (exact orientation tests; its vertices are the rounded differences), sums without\n"
  "interior left out; with cull_tol >= 0 a sum lying within cull_tol of a larger kept sum of its\n"
  "group is dropped.  A ConvexSums.");

  nb::class_<DualGraph>(m, "DualGraph",
      "Dual graph of the complement of the alpha complex (read-only views of the core's arrays).\n\n"
      "node_tet : int32 (nodes,), the tetrahedron of each node\n"
      "edge_node, edge_face : int32 (edges,), each edge is face edge_face (opposite vertex j) of\n"
      "    the tetrahedron of node edge_node\n"
      "edge_other : int32 (edges,), the node across that face, -1 for the outside\n"
      "node_certified : uint8 (nodes,), 1 where the node's tetrahedron is certified to belong to\n"
      "    the triangulation of the infinite periodic stack (always 1 in the plain graph)\n"
      "missing_translates, uncertified : int, neighbours joined to the outside because their\n"
      "    translate is missing or not certified; nodes not certified\n"
      "periodic : bool, whether this is the periodic quotient")
      .def_prop_ro("node_tet", [](const DualGraph &g) { return view(g.node_tet, {g.node_tet.size()}); },
                   nb::rv_policy::reference_internal, "int32 (nodes,): tetrahedron of each node")
      .def_prop_ro("edge_node", [](const DualGraph &g) { return view(g.edge_node, {g.edge_node.size()}); },
                   nb::rv_policy::reference_internal, "int32 (edges,): node of each edge")
      .def_prop_ro("edge_face", [](const DualGraph &g) { return view(g.edge_face, {g.edge_face.size()}); },
                   nb::rv_policy::reference_internal, "int32 (edges,): face j of that node's tetrahedron")
      .def_prop_ro("edge_other", [](const DualGraph &g) { return view(g.edge_other, {g.edge_other.size()}); },
                   nb::rv_policy::reference_internal, "int32 (edges,): node across the face, -1: outside")
      .def_prop_ro("node_certified", [](const DualGraph &g) { return view(g.node_certified, {g.node_certified.size()}); },
                   nb::rv_policy::reference_internal, "uint8 (nodes,): 1 where certified periodic")
      .def_ro("missing_translates", &DualGraph::missing_translates,
              "neighbours joined to the outside for want of their translate")
      .def_ro("uncertified", &DualGraph::uncertified, "nodes not certified")
      .def_ro("periodic", &DualGraph::periodic, "whether this is the periodic quotient");

  nb::class_<Persistence>(m, "Persistence",
      "H2 persistence of the decreasing filtration (read-only views of the core's arrays).\n\n"
      "birth, death : float64 (pairs,), value of the closing triangle (+inf: complete cage) and of\n"
      "    the tetrahedron that fills the void\n"
      "node : int32 (pairs,), the dying node; edge : int32 (pairs,), the closing edge (-1: complete)\n"
      "best : int32 (pairs,), node of the void with the lowest candidate value (-1: none)\n"
      "escape_level : float64 (nodes,), level at which each node joins the outside\n"
      "parent, merge_level : the merge forest per node (the older node its component died into, N\n"
      "    for the outside, -1 for none, and the level of that merge)")
      .def_prop_ro("birth", [](const Persistence &p) { return view(p.birth, {p.birth.size()}); },
                   nb::rv_policy::reference_internal, "float64 (pairs,): value of the closing triangle")
      .def_prop_ro("death", [](const Persistence &p) { return view(p.death, {p.death.size()}); },
                   nb::rv_policy::reference_internal, "float64 (pairs,): value of the filling tetrahedron")
      .def_prop_ro("node", [](const Persistence &p) { return view(p.node, {p.node.size()}); },
                   nb::rv_policy::reference_internal, "int32 (pairs,): the dying node")
      .def_prop_ro("edge", [](const Persistence &p) { return view(p.edge, {p.edge.size()}); },
                   nb::rv_policy::reference_internal, "int32 (pairs,): the closing edge, -1 for complete cages")
      .def_prop_ro("best", [](const Persistence &p) { return view(p.best, {p.best.size()}); },
                   nb::rv_policy::reference_internal, "int32 (pairs,): best candidate node, -1: none")
      .def_prop_ro("escape_level", [](const Persistence &p) { return view(p.escape_level, {p.escape_level.size()}); },
                   nb::rv_policy::reference_internal, "float64 (nodes,): level at which a node joins the outside")
      .def_prop_ro("parent", [](const Persistence &p) { return view(p.parent, {p.parent.size()}); },
                   nb::rv_policy::reference_internal,
                   "int32 (nodes,): the older node each node's component died into (nodes: the outside, -1: none)")
      .def_prop_ro("merge_level", [](const Persistence &p) { return view(p.merge_level, {p.merge_level.size()}); },
                   nb::rv_policy::reference_internal, "float64 (nodes,): the level of that merge (inf: none)");

  nb::class_<RegularComplex>(m, "RegularComplex",
      "Regular triangulation of weighted points and its alpha = 0 complex, canonically numbered\n"
      "(read-only views of the core's arrays; the CGAL triangulation is kept for point location).\n\n"
      "tets : int32 (m, 4), sorted point indices of each finite tetrahedron, rows sorted\n"
      "neighbors : int32 (m, 4), tetrahedron across the face opposite vertex j, -1: infinite\n"
      "tet_in_alpha : uint8 (m,), tetrahedron in the alpha = 0 complex\n"
      "face_in_alpha : uint8 (m, 4), face opposite vertex j in the alpha = 0 complex\n"
      "n_points, n_vertices : int, points given and vertices kept (the others are hidden)\n"
      "seconds_triangulation, seconds_alpha : float, time of the two stages")
      .def_ro("n_points", &RegularComplex::n_points, "points given")
      .def_ro("n_vertices", &RegularComplex::n_vertices, "vertices of the triangulation (others are hidden)")
      .def_ro("seconds_triangulation", &RegularComplex::seconds_triangulation, "time of the insertion")
      .def_ro("seconds_alpha", &RegularComplex::seconds_alpha, "time of the numbering and classification")
      .def_prop_ro("tets", [](const RegularComplex &c) { return view(c.tets, {c.tets.size() / 4, 4}); },
                   nb::rv_policy::reference_internal, "int32 (m, 4): point indices of each tetrahedron")
      .def_prop_ro("neighbors", [](const RegularComplex &c) { return view(c.neighbors, {c.neighbors.size() / 4, 4}); },
                   nb::rv_policy::reference_internal, "int32 (m, 4): tetrahedron across face j, -1: infinite")
      .def_prop_ro("tet_in_alpha", [](const RegularComplex &c) { return view(c.tet_alpha, {c.tet_alpha.size()}); },
                   nb::rv_policy::reference_internal, "uint8 (m,): tetrahedron in the alpha = 0 complex")
      .def_prop_ro("face_in_alpha", [](const RegularComplex &c) { return view(c.face_alpha, {c.face_alpha.size() / 4, 4}); },
                   nb::rv_policy::reference_internal, "uint8 (m, 4): face opposite vertex j in the complex")
      .def("locate", &RegularComplex::locate, "x"_a, "y"_a, "z"_a,
           "Index of the finite cell containing the point (-1 outside the convex hull); on a shared\n"
           "face, edge or vertex the incident finite cell of lowest index.")
      .def("locate_many", [](const RegularComplex &c, In<double> xyz, int threads) {
        require(xyz.ndim() == 2 && xyz.shape(1) == 3, "points must have shape (n, 3)");
        std::int64_t n = std::int64_t(xyz.shape(0));
        std::vector<std::int32_t> out(n);
        without_gil([&] {
          c.locate_many(xyz.data(), n, threads, out.data());
        });
        return to_numpy(std::move(out), {std::size_t(n)});
      }, "points"_a, "threads"_a = 0,
      "locate() of each row of points (n, 3), in parallel; int32 cell indices, -1 outside.")
      .def("dual_graph_plain", [](const RegularComplex &c) {
        DualGraph g;
        without_gil([&] { g = dual_graph_plain(c); });
        return g;
      }, "Dual graph of the complement of the alpha complex: one node per tetrahedron outside it.")
      .def("dual_graph_periodic", [](const RegularComplex &c, In<double> xyz, In<double> w,
                                     std::int64_t samples, int R, double height) {
        require(std::int64_t(xyz.shape(0)) == c.n_points && std::int64_t(w.shape(0)) == c.n_points,
                "points do not match the complex");
        require(samples > 0 && c.n_points == samples * (2 * R + 1), "points are not 2R+1 copies of the samples");
        DualGraph g;
        without_gil([&] { g = dual_graph_periodic(c, xyz.data(), w.data(), samples, R, height); });
        return g;
      }, "points"_a, "weights"_a, "samples"_a, "copies"_a, "height"_a,
      "Dual graph of the periodic quotient: one node per translation class of tetrahedra outside the\n"
      "alpha complex (its representative in the middle copy).");
;

  m.def("class_keys", [](In<std::int32_t> tets, std::int64_t samples, int copies) {
    require(tets.ndim() == 2 && tets.shape(1) == 4, "tetrahedra must have shape (m, 4)");
    require(samples > 0 && copies >= 0, "need samples > 0 and copies >= 0");
    std::int64_t mm = std::int64_t(tets.shape(0)), np = samples * (2 * std::int64_t(copies) + 1);
    const std::int32_t *t = tets.data();
    for (std::int64_t i = 0; i < 4 * mm; ++i) require(t[i] >= 0 && t[i] < np, "vertex index out of range");
    std::vector<std::int64_t> out(4 * mm);
    without_gil([&] {
      for (std::int64_t i = 0; i < mm; ++i) {
        int anchor;
        ClassKey k = class_key(&t[4 * i], samples, copies, anchor);
        std::copy(k.begin(), k.end(), &out[4 * i]);
      }
    });
    return to_numpy(std::move(out), {std::size_t(mm), 4});
  }, "tets"_a, "samples"_a, "copies"_a,
  "Translation-class keys (m, 4) of tetrahedra of the periodic stack (points copy-major,\n"
  "`samples` per copy, copies -R..R): equal rows iff one tetrahedron is a translate of the other.\n"
  "The same key as dual_graph_periodic's.");

  m.def("regular_complex", [](In<double> xyz, In<double> w, int threads) {
    require(xyz.ndim() == 2 && xyz.shape(1) == 3, "points must have shape (n, 3)");
    require(w.ndim() == 1 && w.shape(0) == xyz.shape(0), "weights must have shape (n,)");
    require(xyz.shape(0) >= 5, "need at least 5 weighted points for a 3-D triangulation");
    RegularComplex c;
    without_gil([&] { c = build_regular_complex(xyz.data(), w.data(), std::int64_t(xyz.shape(0)), threads); });
    return c;
  }, "points"_a, "weights"_a, "threads"_a = 0,
  "Regular triangulation of weighted points (weights = squared radii) and its alpha = 0 complex.");

  m.def("triangle_values_sharp", [](In<double> xyz, In<double> radius, double gx, double gy,
                                    In<std::int32_t> faces, int threads) {
    std::int64_t mm = face_rows(faces, xyz);
    std::vector<double> out(mm);
    without_gil([&] {
      triangle_values_sharp(xyz.data(), radius.data(), gx, gy, faces.data(), mm, out.data(), threads);
    });
    return to_numpy(std::move(out), {std::size_t(mm)});
  }, "points"_a, "radii"_a, "gx"_a, "gy"_a, "faces"_a, "threads"_a = 0,
  "Minimum of gx*x + gy*y over each triangle (rows a, b, c, opposite d) minus its vertex balls;\n"
  "inf where the balls cover it.");

  m.def("triangle_values_cone", [](In<double> xyz, In<double> reach, double lam, double gx, double gy,
                                   In<std::int32_t> faces, int max_level, int threads) {
    require(lam > 0 && max_level >= 0 && max_level <= 12, "need lam > 0 and 0 <= max_level <= 12");
    std::int64_t mm = face_rows(faces, xyz);
    std::vector<double> out(mm);
    without_gil([&] {
      triangle_values_cone(xyz.data(), reach.data(), lam, gx, gy, faces.data(), mm, max_level, out.data(),
                           threads);
    });
    return to_numpy(std::move(out), {std::size_t(mm)});
  }, "points"_a, "reach"_a, "lam"_a, "gx"_a, "gy"_a, "faces"_a, "max_level"_a = 6, "threads"_a = 0,
  "Sharper triangle values raised by the double-cone collision regions of the four vertices.");

  m.def("witness_candidates", [](In<double> xyz, In<double> radius, In<std::int32_t> tets, double gx, double gy,
                                 int threads) {
    require(xyz.ndim() == 2 && xyz.shape(1) == 3, "points must have shape (n, 3)");
    require(radius.ndim() == 1 && radius.shape(0) == xyz.shape(0), "radii must have one value per point");
    require(tets.ndim() == 2 && tets.shape(1) == 4, "tetrahedra must have shape (m, 4)");
    std::int64_t mm = std::int64_t(tets.shape(0)), np = std::int64_t(xyz.shape(0));
    for (std::int64_t i = 0; i < 4 * mm; ++i)
      require(tets.data()[i] >= 0 && tets.data()[i] < np, "tetrahedron vertex index out of range");
    std::vector<double> out(std::size_t(mm) * 21);
    without_gil([&] { witness_candidates(xyz.data(), radius.data(), tets.data(), mm, gx, gy, out.data(), threads); });
    return to_numpy(std::move(out), {std::size_t(mm), 7, 3});
  }, "points"_a, "radii"_a, "tets"_a, "gx"_a, "gy"_a, "threads"_a = 0,
  "Candidate free points inside each tetrahedron (m, 7, 3): orthocentre, 1/r and 1/r^2 barycentres,\n"
  "the centroid pushed towards each face; NaN inside a vertex ball, the rest first by potential.");

  m.def("void_persistence", [](In<double> node_value, In<std::int32_t> edge_node, In<std::int32_t> edge_other,
                               In<double> edge_value, In<double> candidate, std::optional<In<std::int32_t>> order_nodes,
                               std::optional<In<std::int32_t>> order_edges) {
    std::int64_t N = std::int64_t(node_value.shape(0)), E = std::int64_t(edge_node.shape(0));
    require(std::int64_t(candidate.shape(0)) == N, "candidate must have one value per node");
    require(!order_nodes || (order_nodes->ndim() == 1 && std::int64_t(order_nodes->shape(0)) == N),
            "order_nodes must have one index per node");
    require(!order_edges || (order_edges->ndim() == 1 && std::int64_t(order_edges->shape(0)) == E),
            "order_edges must have one index per edge");
    require(std::int64_t(edge_other.shape(0)) == E && std::int64_t(edge_value.shape(0)) == E,
            "edge arrays differ in length");
    for (std::int64_t e = 0; e < E; ++e)
      require(edge_node.data()[e] >= 0 && edge_node.data()[e] < N && edge_other.data()[e] < N,
              "edge endpoint out of range");
    Persistence p;
    without_gil([&] {
      p = void_persistence(node_value.data(), N, edge_node.data(), edge_other.data(), edge_value.data(), E,
                           candidate.data(), order_nodes ? order_nodes->data() : nullptr,
                           order_edges ? order_edges->data() : nullptr);
    });
    return p;
  }, "node_value"_a, "edge_node"_a, "edge_other"_a, "edge_value"_a, "candidate"_a,
  "order_nodes"_a = nb::none(), "order_edges"_a = nb::none(),
  "H2 pairs (birth, death, dying node, merging edge, best candidate node) and per-node escape levels,\n"
  "as a Persistence.  order_nodes / order_edges: the nodes by (value, index) and the edges by\n"
  "(opening level, index), kept by a caller that runs the same graph with other candidates (an\n"
  "order that is not exactly that is ignored and the sort runs).");
}
