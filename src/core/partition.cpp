// Convex decomposition of simple polygons with CGAL Partition_2.
#include "core.hpp"
#include "kernel.hpp"

#include <CGAL/Partition_traits_2.h>
#include <CGAL/partition_2.h>

#include <list>
#include <stdexcept>

namespace ebcage {

using Traits = CGAL::Partition_traits_2<K>;
using Polygon = Traits::Polygon_2;

std::vector<std::vector<double>> convex_partition(const double *xy, std::int64_t n,
                                                  const std::string &method) {
  Polygon poly;
  for (std::int64_t i = 0; i < n; ++i) poly.push_back(Traits::Point_2(xy[2 * i], xy[2 * i + 1]));
  if (!poly.is_simple()) throw std::invalid_argument("polygon is not simple");
  if (poly.orientation() != CGAL::COUNTERCLOCKWISE) poly.reverse_orientation();
  std::list<Polygon> parts;
  if (poly.is_convex()) {
    parts.push_back(poly);
  } else if (method == "optimal") {
    CGAL::optimal_convex_partition_2(poly.vertices_begin(), poly.vertices_end(),
                                     std::back_inserter(parts));
  } else if (method == "greene") {
    CGAL::greene_approx_convex_partition_2(poly.vertices_begin(), poly.vertices_end(),
                                           std::back_inserter(parts));
  } else if (method == "hertel-mehlhorn") {
    CGAL::approx_convex_partition_2(poly.vertices_begin(), poly.vertices_end(),
                                    std::back_inserter(parts));
  } else {
    throw std::invalid_argument("unknown partition method: " + method);
  }
  std::vector<std::vector<double>> out;
  for (const Polygon &p : parts) {
    std::vector<double> v;
    for (auto it = p.vertices_begin(); it != p.vertices_end(); ++it) {
      v.push_back(it->x());
      v.push_back(it->y());
    }
    out.push_back(std::move(v));
  }
  return out;
}

}  // namespace ebcage
