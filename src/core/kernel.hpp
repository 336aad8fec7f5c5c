// The CGAL kernel of the core and the constants its files share.
#pragma once
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <limits>

namespace ebcage {

// Exact predicates on double coordinates: every combinatorial decision (orientation, power
// tests) is exact, constructions are rounded.
using K = CGAL::Exact_predicates_inexact_constructions_kernel;

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace ebcage
