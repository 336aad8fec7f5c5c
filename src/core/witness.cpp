// Candidate collision-free points inside tetrahedra whose centroid collides (the witnesses of
// issue 12): per tetrahedron its orthocentre, the barycentres weighted by 1/r and 1/r^2, and
// the centroid pushed towards each face, kept strictly inside; those inside a vertex ball are
// NaN, the rest sorted by potential.  Mirrors ebcage.lifting.witness_points' definition.
#include "core.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ebcage {

namespace {
constexpr int kCandidates = 7;

// Barycentric coordinates of the orthocentre (equal power to the four weighted vertices), or
// the centroid's when the tetrahedron is degenerate.
void orthocentre(const double v[4][3], const double r[4], double lam[4]) {
  double d[3][3], rhs[3];
  for (int i = 0; i < 3; ++i) {
    double s = 0;
    for (int c = 0; c < 3; ++c) {
      d[i][c] = v[i + 1][c] - v[0][c];
      s += d[i][c] * d[i][c];
    }
    rhs[i] = 0.5 * (s - r[i + 1] * r[i + 1] + r[0] * r[0]);
  }
  double cof[3][3];  // cofactors: inverse(d) = transpose(cof) / det
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      cof[i][j] = d[i1][j1] * d[i2][j2] - d[i1][j2] * d[i2][j1];
    }
  double det = d[0][0] * cof[0][0] + d[0][1] * cof[0][1] + d[0][2] * cof[0][2];
  if (!(std::abs(det) > 1e-300)) {
    std::fill(lam, lam + 4, 0.25);
    return;
  }
  double rel[3], mu[3];  // d rel = rhs (rel = c - p0), then rel = d^T mu
  for (int i = 0; i < 3; ++i) rel[i] = (cof[0][i] * rhs[0] + cof[1][i] * rhs[1] + cof[2][i] * rhs[2]) / det;
  for (int i = 0; i < 3; ++i) mu[i] = (cof[i][0] * rel[0] + cof[i][1] * rel[1] + cof[i][2] * rel[2]) / det;
  lam[0] = 1.0 - mu[0] - mu[1] - mu[2];
  for (int i = 0; i < 3; ++i) lam[i + 1] = mu[i];
}

// Non-finite weights become 0.25; every weight is then kept >= 1e-3 through two normalisations.
void normalise(double lam[4]) {
  for (int k = 0; k < 4; ++k)
    if (!std::isfinite(lam[k])) lam[k] = 0.25;
  for (int pass = 0; pass < 2; ++pass) {
    double s = 0;
    for (int k = 0; k < 4; ++k) s += (lam[k] = std::max(lam[k], 1e-3));
    for (int k = 0; k < 4; ++k) lam[k] /= s;
  }
}
}  // namespace

void witness_candidates(const double *xyz, const double *radius, const std::int32_t *tets, std::int64_t m,
                        double gx, double gy, double *out, int threads) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  parallel_for(m, threads, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t t = b; t < e; ++t) {
      double v[4][3], r[4], bary[kCandidates][4];
      for (int k = 0; k < 4; ++k) {
        std::int32_t p = tets[4 * t + k];
        for (int c = 0; c < 3; ++c) v[k][c] = xyz[3 * p + c];
        r[k] = radius[p];
      }
      orthocentre(v, r, bary[0]);
      for (int k = 0; k < 4; ++k) {
        double inv = 1.0 / std::max(r[k], 1e-300);
        bary[1][k] = inv;
        bary[2][k] = inv * inv;
      }
      for (int j = 0; j < 4; ++j)  // the centroid pushed towards face j (away from vertex j)
        for (int k = 0; k < 4; ++k) bary[3 + j][k] = k == j ? 0.1 : 0.3;
      double cand[kCandidates][3], pot[kCandidates];
      for (int c = 0; c < kCandidates; ++c) {
        normalise(bary[c]);
        bool inside_ball = false;
        for (int a = 0; a < 3; ++a) {
          cand[c][a] = 0;
          for (int k = 0; k < 4; ++k) cand[c][a] += bary[c][k] * v[k][a];
        }
        for (int k = 0; k < 4 && !inside_ball; ++k) {
          double dx = cand[c][0] - v[k][0], dy = cand[c][1] - v[k][1], dz = cand[c][2] - v[k][2];
          inside_ball = dx * dx + dy * dy + dz * dz <= r[k] * r[k];
        }
        pot[c] = inside_ball ? std::numeric_limits<double>::infinity() : gx * cand[c][0] + gy * cand[c][1];
        if (inside_ball) cand[c][0] = cand[c][1] = cand[c][2] = nan;
      }
      int order[kCandidates];
      for (int c = 0; c < kCandidates; ++c) order[c] = c;
      std::stable_sort(order, order + kCandidates, [&](int a, int b2) { return pot[a] < pot[b2]; });
      double *row = out + std::int64_t(3 * kCandidates) * t;
      for (int c = 0; c < kCandidates; ++c)
        for (int a = 0; a < 3; ++a) row[3 * c + a] = cand[order[c]][a];
    }
  });
}

}  // namespace ebcage
