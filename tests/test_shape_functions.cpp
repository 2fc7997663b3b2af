// Shape functions (shape_functions.hpp): interpolation conditions, partition of unity,
// exact reproduction of linear fields, h-derivatives against finite differences.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>

#include "ale/errors.hpp"
#include "ale/shape_functions.hpp"
#include "ale_test_util.hpp"

namespace {

constexpr double kA = 0.7, kB = 0.3, kH1 = 1.1, kH2 = 2.0;
constexpr double kC = kH2 - kH1;

// Material point of node i of the box [0,a] x [0,b] x [h1,h2].
ale::Vec3 NodeMaterial(int i) {
  const auto& s = ale_test::NodeSigns()[i];
  return {kA * (1 + s[0]) / 2, kB * (1 + s[1]) / 2, kH1 + kC * (1 + s[2]) / 2};
}

ale::MaterialPointShape Eval(const ale::Vec3& X, double h1 = kH1, double h2 = kH2) {
  return ale::EvaluateShape(kA, kB, h1, h2, X(0), X(1), X(2));
}

// Interior material points, deterministic.
std::vector<ale::Vec3> SamplePoints(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.05, 0.95);
  std::vector<ale::Vec3> p;
  for (int k = 0; k < n; ++k) p.emplace_back(kA * u(rng), kB * u(rng), kH1 + kC * u(rng));
  return p;
}

}  // namespace

TEST(ShapeFunctions, NodeOrderMatchesHeader) {
  for (int i = 0; i < 8; ++i) {
    const auto p = ale::NodeParametric(i);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(p[k], ale_test::NodeSigns()[i][k]) << "node " << i;
  }
  for (int A = 0; A < 32; ++A) EXPECT_EQ(ale::ShapeKind(A), A % 4);
}

TEST(ShapeFunctions, PositionFunctionsAreKroneckerDeltaWithZeroGradientAtNodes) {
  for (int i = 0; i < 8; ++i) {
    const auto sh = Eval(NodeMaterial(i));
    for (int j = 0; j < 8; ++j) {
      const int A = 4 * j;
      EXPECT_NEAR(sh.S(A), i == j ? 1.0 : 0.0, 1e-14) << "S_" << A << " at node " << i;
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(sh.D(A, k), 0.0, 1e-13) << "dS_" << A << "/dX" << k << " at node " << i;
    }
  }
}

TEST(ShapeFunctions, SlopeFunctionsVanishAtNodesWithUnitOwnDerivative) {
  for (int i = 0; i < 8; ++i) {
    const auto sh = Eval(NodeMaterial(i));
    for (int j = 0; j < 8; ++j) {
      for (int kind = 1; kind <= 3; ++kind) {
        const int A = 4 * j + kind;
        EXPECT_NEAR(sh.S(A), 0.0, 1e-14) << "S_" << A << " at node " << i;
        for (int m = 0; m < 3; ++m) {
          const double expected = (i == j && m == kind - 1) ? 1.0 : 0.0;
          EXPECT_NEAR(sh.D(A, m), expected, 1e-13) << "dS_" << A << "/dX" << m << " at node " << i;
        }
      }
    }
  }
}

TEST(ShapeFunctions, PositionFunctionsSumToOne) {
  for (const auto& X : SamplePoints(20, 11)) {
    const auto sh = Eval(X);
    double s = 0.0;
    ale::Vec3 g = ale::Vec3::Zero();
    for (int i = 0; i < 8; ++i) {
      s += sh.S(4 * i);
      g += sh.D.row(4 * i).transpose();
    }
    EXPECT_NEAR(s, 1.0, 1e-14);
    EXPECT_NEAR(g.norm(), 0.0, 1e-13);
  }
}

TEST(ShapeFunctions, ReproduceLinearFieldExactly) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ale::Mat3 G;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) G(i, j) = u(rng) + (i == j ? 2.0 : 0.0);
  const ale::Vec3 r0(u(rng), u(rng), u(rng));
  // material coordinate h is the third coordinate of X (element spans [h1, h2])
  const ale::Mat3x32 e = ale_test::AffineNodalVectors(kA, kB, kC, kH1, r0, G);
  for (const auto& X : SamplePoints(20, 12)) {
    const auto sh = Eval(X);
    const ale::Vec3 r = e * sh.S;
    const ale::Mat3 F = e * sh.D;
    EXPECT_LT((r - (r0 + G * X)).norm(), 1e-13);
    EXPECT_LT((F - G).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(ShapeFunctions, ParentBasisIsConsistentWithMaterialShape) {
  // S_A = σ_A n_A, D = (2/a, 2/b, 2/c) × parametric derivatives.
  for (const auto& X : SamplePoints(5, 13)) {
    const double xi = (2 * X(0) - kA) / kA, eta = (2 * X(1) - kB) / kB, zeta = (2 * X(2) - kH1 - kH2) / kC;
    const auto pb = ale::EvaluateParentBasis(xi, eta, zeta);
    const auto sh = Eval(X);
    for (int A = 0; A < 32; ++A) {
      const double sig = std::array<double, 4>{1.0, kA, kB, kC}[A % 4];
      EXPECT_NEAR(sh.S(A), sig * pb.n[A], 1e-14);
      EXPECT_NEAR(sh.D(A, 0), sig * pb.n_xi[A] * 2 / kA, 1e-12);
      EXPECT_NEAR(sh.D(A, 1), sig * pb.n_eta[A] * 2 / kB, 1e-12);
      EXPECT_NEAR(sh.D(A, 2), sig * pb.n_zeta[A] * 2 / kC, 1e-12);
    }
  }
}

TEST(ShapeFunctions, ParentBasisDerivativesMatchFiniteDifferences) {
  const double d = 1e-5;
  double worst = 0.0;
  for (const auto& X : SamplePoints(5, 14)) {
    const double xi = (2 * X(0) - kA) / kA, eta = (2 * X(1) - kB) / kB, zeta = (2 * X(2) - kH1 - kH2) / kC;
    const auto p = ale::EvaluateParentBasis(xi, eta, zeta);
    const auto pxp = ale::EvaluateParentBasis(xi + d, eta, zeta), pxm = ale::EvaluateParentBasis(xi - d, eta, zeta);
    const auto pep = ale::EvaluateParentBasis(xi, eta + d, zeta), pem = ale::EvaluateParentBasis(xi, eta - d, zeta);
    const auto pzp = ale::EvaluateParentBasis(xi, eta, zeta + d), pzm = ale::EvaluateParentBasis(xi, eta, zeta - d);
    for (int A = 0; A < 32; ++A) {
      auto chk = [&](double analytic, double fd, const char* what) {
        worst = std::max(worst, std::abs(analytic - fd));
        EXPECT_NEAR(analytic, fd, 1e-8) << what << " A = " << A;
      };
      chk(p.n_xi[A], (pxp.n[A] - pxm.n[A]) / (2 * d), "n_xi");
      chk(p.n_eta[A], (pep.n[A] - pem.n[A]) / (2 * d), "n_eta");
      chk(p.n_zeta[A], (pzp.n[A] - pzm.n[A]) / (2 * d), "n_zeta");
      chk(p.n_xi_zeta[A], (pzp.n_xi[A] - pzm.n_xi[A]) / (2 * d), "n_xi_zeta");
      chk(p.n_eta_zeta[A], (pzp.n_eta[A] - pzm.n_eta[A]) / (2 * d), "n_eta_zeta");
      chk(p.n_zeta_zeta[A], (pzp.n_zeta[A] - pzm.n_zeta[A]) / (2 * d), "n_zeta_zeta");
      chk(p.n_xi_xi[A], (pxp.n_xi[A] - pxm.n_xi[A]) / (2 * d), "n_xi_xi");
      chk(p.n_eta_eta[A], (pep.n_eta[A] - pem.n_eta[A]) / (2 * d), "n_eta_eta");
      chk(p.n_xi_eta[A], (pep.n_xi[A] - pem.n_xi[A]) / (2 * d), "n_xi_eta");
    }
  }
  RecordProperty("max_abs_fd_error", std::to_string(worst));
}

TEST(ShapeFunctions, HDerivativesMatchCentralFiniteDifferences) {
  const double d = 1e-5 * kC;
  double worst = 0.0;  // relative to the max abs entry of the analytic quantity
  auto rel = [&](double analytic, double fd, double scale, const std::string& what) {
    const double r = std::abs(analytic - fd) / scale;
    worst = std::max(worst, r);
    EXPECT_LT(r, 1e-7) << what << ": analytic " << analytic << " fd " << fd;
  };
  for (const auto& X : SamplePoints(6, 15)) {
    const auto sh = Eval(X);
    // perturbed in h1 (j = 0) and h2 (j = 1)
    const ale::MaterialPointShape p[2] = {Eval(X, kH1 + d, kH2), Eval(X, kH1, kH2 + d)};
    const ale::MaterialPointShape m[2] = {Eval(X, kH1 - d, kH2), Eval(X, kH1, kH2 - d)};
    for (int j = 0; j < 2; ++j) {
      const Eigen::Matrix<double, 32, 1> fdS = (p[j].S - m[j].S) / (2 * d);
      const double sS = std::max(sh.S_h[j].cwiseAbs().maxCoeff(), 1e-300);
      const Eigen::Matrix<double, 32, 3> fdD = (p[j].D - m[j].D) / (2 * d);
      const double sD = sh.D_h[j].cwiseAbs().maxCoeff();
      for (int A = 0; A < 32; ++A) {
        rel(sh.S_h[j](A), fdS(A), sS, "S_h" + std::to_string(j + 1) + "[" + std::to_string(A) + "]");
        for (int k = 0; k < 3; ++k)
          rel(sh.D_h[j](A, k), fdD(A, k), sD,
              "D_h" + std::to_string(j + 1) + "[" + std::to_string(A) + "," + std::to_string(k) + "]");
      }
      // second derivatives: difference S_h[i] in h_j
      for (int i = 0; i < 2; ++i) {
        const int pidx = ale::PairIndex(i, j);
        const Eigen::Matrix<double, 32, 1> fd = (p[j].S_h[i] - m[j].S_h[i]) / (2 * d);
        const double s = sh.S_hh[pidx].cwiseAbs().maxCoeff();
        for (int A = 0; A < 32; ++A)
          rel(sh.S_hh[pidx](A), fd(A), s,
              "S_h" + std::to_string(i + 1) + "h" + std::to_string(j + 1) + "[" + std::to_string(A) + "]");
      }
    }
  }
  RecordProperty("max_rel_fd_error", std::to_string(worst));
  std::cout << "[ShapeFunctions] h-derivatives: max relative FD error " << worst << "\n";
}

TEST(ShapeFunctions, HDerivativesAreNonTrivial) {
  // guards against a vacuous FD check (all-zero derivatives pass trivially)
  const auto sh = Eval(ale::Vec3(0.3 * kA, 0.6 * kB, kH1 + 0.4 * kC));
  for (int j = 0; j < 2; ++j) {
    EXPECT_GT(sh.S_h[j].cwiseAbs().maxCoeff(), 1e-3);
    EXPECT_GT(sh.D_h[j].cwiseAbs().maxCoeff(), 1e-3);
  }
  for (int p = 0; p < 3; ++p) EXPECT_GT(sh.S_hh[p].cwiseAbs().maxCoeff(), 1e-3);
}

TEST(ShapeFunctions, RejectBadGeometry) {
  EXPECT_THROW(ale::EvaluateShape(0.0, kB, kH1, kH2, 0.1, 0.1, 1.5), ale::InvalidArgument);
  EXPECT_THROW(ale::EvaluateShape(kA, -1.0, kH1, kH2, 0.1, 0.1, 1.5), ale::InvalidArgument);
  EXPECT_THROW(ale::EvaluateShape(kA, kB, 2.0, 2.0, 0.1, 0.1, 2.0), ale::InvalidArgument);
  EXPECT_THROW(ale::EvaluateShape(kA, kB, 2.0, 1.0, 0.1, 0.1, 1.5), ale::InvalidArgument);
}
