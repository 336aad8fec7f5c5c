// Canonical key of the translation class of a tetrahedron in the periodic stack (notes 5).
// One definition, used by the periodic dual graph and exposed to Python for node lookup.
#pragma once
#include <algorithm>
#include <array>
#include <cstdint>
#include <utility>

namespace ebcage {

using ClassKey = std::array<std::int64_t, 4>;

// Points are ordered copy-major (`samples` per copy, copies -R..R).  A vertex is coded
// (sample, copy - anchor copy), where the anchor is the copy of the vertex with the smallest
// (sample, copy); the key is the sorted codes.  Two tetrahedra have the same key iff one is a
// translate of the other; `anchor` is 0 for the class representative in the middle copy.
inline ClassKey class_key(const std::int32_t *tet, std::int64_t samples, int R, int &anchor) {
  const std::int64_t span = 4 * R + 3;  // relative copies lie in [-2R-1, 2R+1]
  std::array<std::pair<std::int64_t, std::int64_t>, 4> v;
  for (int j = 0; j < 4; ++j) v[j] = {tet[j] % samples, tet[j] / samples - R};
  std::sort(v.begin(), v.end());
  anchor = int(v[0].second);
  ClassKey k;
  for (int j = 0; j < 4; ++j) k[j] = v[j].first * span + (v[j].second - anchor + 2 * R + 1);
  std::sort(k.begin(), k.end());
  return k;
}

struct ClassKeyHash {
  std::size_t operator()(const ClassKey &k) const {
    std::size_t h = 1469598103934665603ull;
    for (auto x : k) h = (h ^ std::size_t(x)) * 1099511628211ull;
    return h;
  }
};

}  // namespace ebcage
