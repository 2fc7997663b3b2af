#include "ale/quadrature.hpp"

#include <array>
#include <cmath>
#include <mutex>

#include "ale/errors.hpp"

namespace ale {
namespace {

// Gauss–Legendre nodes by Newton's method on P_n (Golub–Welsch would do as well; Newton from
// the Chebyshev guess converges to round-off in a few iterations for n <= 10).
GaussRule1D MakeRule(int n) {
  GaussRule1D r;
  r.points.resize(n);
  r.weights.resize(n);
  for (int i = 0; i < n; ++i) {
    double x = std::cos(M_PI * (i + 0.75) / (n + 0.5));
    double dp = 0.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      const double pn = (n == 0) ? 1.0 : (n == 1 ? x : p1);
      const double pnm1 = (n == 1) ? 1.0 : p0;
      dp = n * (x * pn - pnm1) / (x * x - 1.0);
      const double dx = pn / dp;
      x -= dx;
      if (std::abs(dx) < 1e-16) break;
    }
    // recompute derivative at the converged node for the weight
    double p0 = 1.0, p1 = x;
    for (int k = 2; k <= n; ++k) {
      const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
      p0 = p1;
      p1 = p2;
    }
    const double pn = (n == 1) ? x : p1;
    const double pnm1 = (n == 1) ? 1.0 : p0;
    dp = n * (x * pn - pnm1) / (x * x - 1.0);
    r.points[n - 1 - i] = x;  // ascending order
    r.weights[n - 1 - i] = 2.0 / ((1.0 - x * x) * dp * dp);
  }
  if (n % 2 == 1) r.points[n / 2] = 0.0;
  return r;
}

}  // namespace

const GaussRule1D& GaussLegendre(int n) {
  ThrowIfNot(n >= kMinQuadrature && n <= kMaxQuadrature, "ale::GaussLegendre", "points", n,
             "must be between 1 and 10");
  static std::array<GaussRule1D, kMaxQuadrature + 1> rules;
  static std::once_flag once;
  std::call_once(once, [] {
    for (int k = kMinQuadrature; k <= kMaxQuadrature; ++k) rules[k] = MakeRule(k);
  });
  return rules[n];
}

}  // namespace ale
