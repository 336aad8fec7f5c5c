// Certificate that a tetrahedron of the finite stack of copies belongs to the regular
// triangulation of the infinite periodic point set (notes section 5), by interval arithmetic.
#include "core.hpp"

#include <CGAL/Interval_nt.h>

namespace ebcage {

namespace {
using I = CGAL::Interval_nt<false>;

I det3(I a[3][3]) {
  return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
         a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
         a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
}
}  // namespace

// True when the orthogonal sphere of the tetrahedron provably has positive power for every
// point of the copies missing from the stack (z < zlo or z >= zhi, weight <= wmax): then the
// tetrahedron belongs to the regular triangulation of the infinite periodic point set.
bool certified_periodic(const double *xyz, const double *w, const std::int32_t *t, double zlo,
                        double zhi, double wmax) {
  CGAL::Protect_FPU_rounding<true> guard;
  I p0[3] = {I(xyz[3 * t[0]]), I(xyz[3 * t[0] + 1]), I(xyz[3 * t[0] + 2])};
  I d[3][3], rhs[3];
  for (int i = 0; i < 3; ++i) {
    const double *p = &xyz[3 * t[i + 1]];
    for (int k = 0; k < 3; ++k) d[i][k] = I(p[k]) - p0[k];
    rhs[i] = (d[i][0] * d[i][0] + d[i][1] * d[i][1] + d[i][2] * d[i][2] - I(w[t[i + 1]]) + I(w[t[0]])) / I(2);
  }
  I D = det3(d);
  if (D.inf() <= 0 && D.sup() >= 0) return false;
  I c[3];
  for (int k = 0; k < 3; ++k) {
    I a[3][3];
    for (int i = 0; i < 3; ++i)
      for (int l = 0; l < 3; ++l) a[i][l] = (l == k) ? rhs[i] : d[i][l];
    c[k] = det3(a) / D;
  }
  I rho2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2] - I(w[t[0]]);
  I cz = p0[2] + c[2];
  I gap = CGAL::min(cz - I(zlo), I(zhi) - cz);
  if (gap.inf() <= 0) return false;
  return (gap * gap - rho2 - I(wmax)).inf() > 0;
}

}  // namespace ebcage
