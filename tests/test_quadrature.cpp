// Gauss–Legendre rules (quadrature.hpp): exactness degree 2n−1, weights, failure at 2n.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "ale/errors.hpp"
#include "ale/quadrature.hpp"
#include "ale_test_util.hpp"

namespace {

double Integrate(const ale::GaussRule1D& r, int k) {
  double s = 0.0;
  for (size_t i = 0; i < r.points.size(); ++i) s += r.weights[i] * std::pow(r.points[i], k);
  return s;
}
double ExactMonomial(int k) { return (k % 2 == 1) ? 0.0 : 2.0 / (k + 1.0); }

constexpr double kEps = std::numeric_limits<double>::epsilon();

// Round-off of an n-point rule applied to |f| ≤ 1 (weights positive, summing to 2): n roundings
// of a running sum ≤ 2, each ≤ ε, plus the weights' and the powers' own errors (≤ ε/2 relative
// each, ≤ 2ε together): ≤ (n + 2) ε; bound twice that. Measured at most 3 ε (AVX2 and SSE2),
// while the former fixed bounds (4e-15 = 18 ε for the weights, 2e-15 = 9 ε for the monomials)
// were below this worst case for the larger n.
double RuleRoundOff(int n) { return 2.0 * (n + 2) * kEps; }

}  // namespace

TEST(GaussLegendre, HasNPointsInsideOpenIntervalAscending) {
  for (int n = ale::kMinQuadrature; n <= ale::kMaxQuadrature; ++n) {
    const auto& r = ale::GaussLegendre(n);
    ASSERT_EQ(static_cast<int>(r.points.size()), n);
    ASSERT_EQ(static_cast<int>(r.weights.size()), n);
    for (int i = 0; i < n; ++i) {
      EXPECT_GT(r.points[i], -1.0);
      EXPECT_LT(r.points[i], 1.0);
      EXPECT_GT(r.weights[i], 0.0);
      if (i > 0) {
        EXPECT_LT(r.points[i - 1], r.points[i]);
      }
    }
  }
}

TEST(GaussLegendre, WeightsSumToTwo) {
  for (int n = ale::kMinQuadrature; n <= ale::kMaxQuadrature; ++n) {
    double s = 0.0;
    for (double w : ale::GaussLegendre(n).weights) s += w;
    EXPECT_NEAR(s, 2.0, RuleRoundOff(n)) << "n = " << n;
  }
}

TEST(GaussLegendre, IntegratesMonomialsUpToDegree2nMinus1Exactly) {
  for (int n = ale::kMinQuadrature; n <= ale::kMaxQuadrature; ++n) {
    const auto& r = ale::GaussLegendre(n);
    for (int k = 0; k <= 2 * n - 1; ++k) {
      EXPECT_NEAR(Integrate(r, k), ExactMonomial(k), RuleRoundOff(n)) << "n = " << n << ", degree " << k;
    }
  }
}

TEST(GaussLegendre, FailsAtDegree2n) {
  for (int n = ale::kMinQuadrature; n <= ale::kMaxQuadrature; ++n) {
    const auto& r = ale::GaussLegendre(n);
    const double err = std::abs(Integrate(r, 2 * n) - ExactMonomial(2 * n));
    // Error of the n-point rule for x^(2n): 2^(2n+1) (n!)^4 / ((2n+1) ((2n)!)^2) > 1e-7 for n <= 10.
    EXPECT_GT(err, 1e-8) << "n = " << n;
  }
}

TEST(GaussLegendre, ErrorAtDegree2nMatchesTheoreticalRemainder) {
  // ∫x^(2n) − G_n[x^(2n)] = (2n)! · 2^(2n+1) (n!)^4 / ((2n+1) ((2n)!)^3)
  for (int n = ale::kMinQuadrature; n <= ale::kMaxQuadrature; ++n) {
    const auto& r = ale::GaussLegendre(n);
    const double err = ExactMonomial(2 * n) - Integrate(r, 2 * n);
    const double lnf = std::lgamma(n + 1.0), ln2f = std::lgamma(2.0 * n + 1.0);
    const double expected = std::exp((2 * n + 1) * std::log(2.0) + 4 * lnf - std::log(2.0 * n + 1.0) - 2 * ln2f);
    EXPECT_NEAR(err / expected, 1.0, 1e-9) << "n = " << n;
  }
}

TEST(GaussLegendre, AgreesWithGolubWelschRule) {
  // The reference is Eigen's symmetric eigensolver on the Jacobi matrix (‖J‖ < 1), compiled for
  // the machine's instruction set: backward stable, so its nodes are off by O(n ε) and its
  // weights (2 v0², first eigenvector components) by O(n ε / gap). Measured up to 9 ε (nodes,
  // n = 9, SSE2) and 6.5 ε (weights, n = 10), 7 ε and 4.5 ε with AVX2; the bound was 1e-14 = 45 ε
  // for every n. Now 20 n ε (80 ε at n = 4, 200 ε = 4.4e-14 at n = 10): still 1e-9 below any
  // wrong node or weight.
  for (int n = ale::kMinQuadrature; n <= ale::kMaxQuadrature; ++n) {
    const auto& r = ale::GaussLegendre(n);
    const ale_test::Rule g = ale_test::IndependentGauss(n);
    const double tol = 20.0 * n * kEps;
    for (int i = 0; i < n; ++i) {
      EXPECT_NEAR(r.points[i], g.x[i], tol) << "n = " << n << " i = " << i;
      EXPECT_NEAR(r.weights[i], g.w[i], tol) << "n = " << n << " i = " << i;
    }
  }
}

TEST(GaussLegendre, RejectsOutOfRangeCount) {
  EXPECT_THROW(ale::GaussLegendre(0), ale::InvalidArgument);
  EXPECT_THROW(ale::GaussLegendre(11), ale::InvalidArgument);
}
