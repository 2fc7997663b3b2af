// ALE path of SolidElement (element.hpp, 98 coordinates [q_e; h1; h2]): elastic force and its
// full Jacobian, variable mass matrix and its derivative, additional inertial force, inertia
// tables, gravity, energies, and reduction to the conventional element when ḣ = 0.
// References are finite differences or independent quadratures (own Gauss rule, EvaluateShape).
#include <gtest/gtest.h>

#include <functional>
#include <iostream>
#include <memory>
#include <random>

#include "ale/element.hpp"
#include "ale/shape_functions.hpp"
#include "ale_test_util.hpp"

namespace {

using ale::Mat32;
using ale::Mat3x32;
using ale::Mat96;
using ale::Mat98;
using ale::Vec3;
using ale::Vec96;
using ale::Vec98;
using ale_test::MaxAbs;
using ale_test::RelDiff;

constexpr double kA = 0.2, kB = 0.1, kH1 = 0.3, kH2 = 1.0;
constexpr double kC = kH2 - kH1;
const ale::Material kMat{2.0e9, 0.3, 7800.0};
const Vec3 kG(0.3, -1.2, -9.81);

std::unique_ptr<Mat98> NewMat98() { return std::make_unique<Mat98>(Mat98::Zero()); }

ale::SolidElement MakeElement(int quadrature = 4) {
  ale::ElementOptions o;
  o.quadrature = quadrature;
  o.elastic_path = ale::ElasticPath::kQuadrature;
  return ale::SolidElement(kA, kB, kMat, o);
}

// Box [0,a] x [0,b] x [h1,h2] with r = X, slopes = I, plus ~5% random perturbation.
Vec98 RandomState(unsigned seed, double h1 = kH1, double h2 = kH2) {
  std::mt19937 rng(seed);
  Mat3x32 e = ale_test::BoxNodalVectors(kA, kB, h2 - h1, h1);
  ale_test::Perturb(&e, 0.05, kA, &rng);
  Vec98 q;
  q.head<96>() = Eigen::Map<const Vec96>(e.data());
  q(ale::kH1) = h1;
  q(ale::kH2) = h2;
  return q;
}

Vec98 RandomVelocity(unsigned seed, double h1dot, double h2dot) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Vec98 v;
  for (int j = 0; j < 96; ++j) v(j) = ((j / 3) % 4 == 0 ? 0.5 : 0.2) * u(rng);
  v(ale::kH1) = h1dot;
  v(ale::kH2) = h2dot;
  return v;
}

double C(const Vec98& q) { return q(ale::kH2) - q(ale::kH1); }

// Central-difference Jacobian of a 98 -> 98 map.
std::unique_ptr<Mat98> FdJacobian(const std::function<Vec98(const Vec98&)>& fun, const Vec98& x,
                                  double step = 1e-6) {
  auto J = NewMat98();
  for (int j = 0; j < 98; ++j) {
    Vec98 xp = x, xm = x;
    xp(j) += step;
    xm(j) -= step;
    J->col(j) = (fun(xp) - fun(xm)) / (2 * step);
  }
  return J;
}

// Central-difference gradient of a scalar.
Vec98 FdGradient(const std::function<double(const Vec98&)>& fun, const Vec98& x, double step = 1e-6) {
  Vec98 g;
  for (int j = 0; j < 98; ++j) {
    Vec98 xp = x, xm = x;
    xp(j) += step;
    xm(j) -= step;
    g(j) = (fun(xp) - fun(xm)) / (2 * step);
  }
  return g;
}

// ---- independent quadrature over the element's current material domain ----
struct Point {
  ale::MaterialPointShape sh;
  double w;  // Gauss weight x abc/8
};
std::vector<Point> Points(const Vec98& q, int n = 4) {
  const double h1 = q(ale::kH1), h2 = q(ale::kH2), c = h2 - h1;
  const ale_test::Rule g = ale_test::IndependentGauss(n);
  std::vector<Point> pts;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        pts.push_back({ale::EvaluateShape(kA, kB, h1, h2, kA * (1 + g.x[i]) / 2, kB * (1 + g.x[j]) / 2,
                                          h1 + c * (1 + g.x[k]) / 2),
                       g.w[i] * g.w[j] * g.w[k] * kA * kB * c / 8});
  return pts;
}
// Points on the face h = h_face (2-D rule), weight x ab/4.
std::vector<Point> FacePoints(const Vec98& q, double h_face, int n) {
  const ale_test::Rule g = ale_test::IndependentGauss(n);
  std::vector<Point> pts;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      pts.push_back({ale::EvaluateShape(kA, kB, q(ale::kH1), q(ale::kH2), kA * (1 + g.x[i]) / 2,
                                        kB * (1 + g.x[j]) / 2, h_face),
                     g.w[i] * g.w[j] * kA * kB / 4});
  return pts;
}

// N = [S ⊗ I3, e S_h1, e S_h2] (3 x 98), notes §4.
Eigen::Matrix<double, 3, 98> NMatrix(const ale::MaterialPointShape& sh, const Mat3x32& e) {
  Eigen::Matrix<double, 3, 98> N = Eigen::Matrix<double, 3, 98>::Zero();
  for (int A = 0; A < 32; ++A) N.block<3, 3>(0, 3 * A) = sh.S(A) * ale::Mat3::Identity();
  N.col(ale::kH1) = e * sh.S_h[0];
  N.col(ale::kH2) = e * sh.S_h[1];
  return N;
}

std::unique_ptr<Mat98> IndependentMass(const Vec98& q) {
  const Mat3x32 e = ale::NodalVectors(q);
  auto M = NewMat98();
  for (const Point& p : Points(q)) {
    const auto N = NMatrix(p.sh, e);
    *M += p.w * kMat.rho * N.transpose() * N;
  }
  return M;
}

// a_h (notes §4) at one point.
Vec3 AccelH(const ale::MaterialPointShape& sh, const Mat3x32& e, const Mat3x32& ed, double hd1, double hd2) {
  return 2.0 * ed * (sh.S_h[0] * hd1 + sh.S_h[1] * hd2) +
         e * (sh.S_hh[0] * hd1 * hd1 + 2.0 * sh.S_hh[1] * hd1 * hd2 + sh.S_hh[2] * hd2 * hd2);
}

Vec98 IndependentInertialForce(const Vec98& q, const Vec98& qd) {
  const Mat3x32 e = ale::NodalVectors(q), ed = ale::NodalVectors(qd);
  Vec98 F = Vec98::Zero();
  for (const Point& p : Points(q)) {
    const auto N = NMatrix(p.sh, e);
    F += p.w * kMat.rho * N.transpose() * AccelH(p.sh, e, ed, qd(ale::kH1), qd(ale::kH2));
  }
  return F;
}

Vec98 IndependentGravity(const Vec98& q) {
  const Mat3x32 e = ale::NodalVectors(q);
  Vec98 Q = Vec98::Zero();
  for (const Point& p : Points(q)) Q += p.w * kMat.rho * NMatrix(p.sh, e).transpose() * kG;
  return Q;
}

void Print(const std::string& what, double v) {
  std::cout << "[ale] " << what << ": " << v << "\n";
  ::testing::Test::RecordProperty(what, std::to_string(v));
}

}  // namespace

// =============================================================================================
// Elastic force
// =============================================================================================

class AleElasticForceQ : public ::testing::TestWithParam<int> {};

TEST_P(AleElasticForceQ, JacobianEqualsFiniteDifferenceIncludingHColumns) {
  const auto el = MakeElement(GetParam());
  const Vec98 q = RandomState(1);
  Vec98 f;
  auto K = NewMat98();
  el.CalcAleElasticForce(q, &f, K.get());
  Vec98 f2;
  el.CalcAleElasticForce(q, &f2, nullptr);
  EXPECT_LT(RelDiff(f, f2), 1e-13);
  auto fd = FdJacobian(
      [&](const Vec98& x) {
        Vec98 r;
        el.CalcAleElasticForce(x, &r, nullptr);
        return r;
      },
      q);
  const double d = RelDiff(*K, *fd);
  const double dh = RelDiff(Eigen::MatrixXd(K->rightCols<2>()), Eigen::MatrixXd(fd->rightCols<2>()));
  const double dhr = RelDiff(Eigen::MatrixXd(K->bottomRows<2>()), Eigen::MatrixXd(fd->bottomRows<2>()));
  Print("elastic K vs FD (quadrature " + std::to_string(GetParam()) + "), all", d);
  Print("elastic K vs FD (quadrature " + std::to_string(GetParam()) + "), h columns", dh);
  Print("elastic K vs FD (quadrature " + std::to_string(GetParam()) + "), h rows", dhr);
  EXPECT_LT(d, 1e-6);
  EXPECT_LT(dh, 1e-6);
  EXPECT_LT(dhr, 1e-6);
  EXPECT_GT(MaxAbs(Eigen::MatrixXd(fd->rightCols<2>())), 1e-6 * MaxAbs(*fd)) << "h columns trivially zero?";
}

INSTANTIATE_TEST_SUITE_P(Orders, AleElasticForceQ, ::testing::Values(4, 7));

TEST(AleElasticForce, NodalRowsEqualFixedLengthForce) {
  const auto el = MakeElement();
  const Vec98 q = RandomState(2);
  Vec98 f;
  el.CalcAleElasticForce(q, &f, nullptr);
  const auto t = el.MakeFixedLength(C(q));
  Vec96 f96;
  el.CalcElasticForce(*t, ale::NodalVectors(q), nullptr, &f96);
  EXPECT_LT(RelDiff(Vec96(f.head<96>()), f96), 1e-12);
}

// With the default (invariant, exact) path, an element whose length moves integrates exactly
// by 7-point quadrature: its nodal force and tangent equal the fixed-length element's.
TEST(AleElasticForce, InvariantPathAgreesWithExactAleQuadrature) {
  ale::ElementOptions o;  // defaults: invariant path
  ASSERT_EQ(o.elastic_path, ale::ElasticPath::kInvariant);
  const ale::SolidElement el(kA, kB, kMat, o);
  const Vec98 q = RandomState(5);
  Vec98 f;
  auto K = NewMat98();
  el.CalcAleElasticForce(q, &f, K.get());
  const auto t = el.MakeFixedLength(C(q));
  Vec96 f96;
  auto K96 = std::make_unique<Mat96>();
  el.CalcElasticForceAndTangent(*t, ale::NodalVectors(q), nullptr, &f96, K96.get());
  EXPECT_LT(RelDiff(Vec96(f.head<96>()), f96), 1e-12);
  EXPECT_LT(RelDiff(Mat96(K->topLeftCorner<96, 96>()), *K96), 1e-12);
}

TEST(AleElasticForce, MatchesStrainEnergyGradientUpToFaceTerms) {
  // U(h1,h2) = ∫_{h1}^{h2} W dV  =>  dU/dh1 = F_h1 − ∫_{face h1} W dA,  dU/dh2 = F_h2 + ∫_{face h2} W dA
  // (notes §5: the h-rows omit the boundary terms). Exact with 7 points per direction.
  const auto el = MakeElement(7);
  const Vec98 q = RandomState(3);
  Vec98 f;
  el.CalcAleElasticForce(q, &f, nullptr);
  const Vec98 g = FdGradient([&](const Vec98& x) { return el.CalcAleStrainEnergy(x); }, q);
  const Mat3x32 e = ale::NodalVectors(q);
  // independent energy and face integrals of W
  double U = 0.0;
  for (const Point& p : Points(q, 7)) U += p.w * ale_test::SvkDensity(e * p.sh.D, kMat.Lambda(), kMat.Mu());
  double W1 = 0.0, W2 = 0.0;
  for (const Point& p : FacePoints(q, q(ale::kH1), 7)) W1 += p.w * ale_test::SvkDensity(e * p.sh.D, kMat.Lambda(), kMat.Mu());
  for (const Point& p : FacePoints(q, q(ale::kH2), 7)) W2 += p.w * ale_test::SvkDensity(e * p.sh.D, kMat.Lambda(), kMat.Mu());
  EXPECT_NEAR(el.CalcAleStrainEnergy(q) / U, 1.0, 1e-12);
  const double scale = MaxAbs(f);
  EXPECT_LT(RelDiff(Vec96(f.head<96>()), Vec96(g.head<96>())), 1e-6) << "nodal rows != dU/dq_e";
  Print("F_h1 - (dU/dh1 + face1 W)", (f(ale::kH1) - (g(ale::kH1) + W1)) / scale);
  Print("F_h2 - (dU/dh2 - face2 W)", (f(ale::kH2) - (g(ale::kH2) - W2)) / scale);
  EXPECT_LT(std::abs(f(ale::kH1) - (g(ale::kH1) + W1)), 1e-6 * scale);
  EXPECT_LT(std::abs(f(ale::kH2) - (g(ale::kH2) - W2)), 1e-6 * scale);
}

// =============================================================================================
// Mass matrix
// =============================================================================================

TEST(AleMassMatrix, IsSymmetricAndMatchesIndependentQuadrature) {
  const auto el = MakeElement();
  const Vec98 q = RandomState(4);
  const auto t = el.CalcInertiaTables(C(q));
  auto M = NewMat98();
  el.CalcMassMatrix(t, q, M.get());
  EXPECT_LT(MaxAbs(Mat98(*M - M->transpose())), 1e-14 * MaxAbs(*M));
  const auto Mref = IndependentMass(q);
  const double d = RelDiff(*M, *Mref);
  const double dh = RelDiff(Eigen::MatrixXd(M->bottomRows<2>()), Eigen::MatrixXd(Mref->bottomRows<2>()));
  Print("mass vs independent quadrature, all", d);
  Print("mass vs independent quadrature, h rows", dh);
  EXPECT_LT(d, 1e-12);
  EXPECT_LT(dh, 1e-12);
}

// The 98 x 98 mass matrix is positive SEMI-definite of rank 96, at every state. Its two null
// vectors are mesh motions: move the material coordinate h_j of one face and give that face's
// nodal vectors the rate ḣ_j ∂/∂h (r, r_x, r_y, r_h) that keeps every material point where it is
// (the element space is invariant under the affine reparametrisation of ζ, so the shifted field
// is represented exactly). Then ṙ = N v = 0 everywhere and vᵀMv = ∫ρ|ṙ|² = 0: sliding nodes
// through unchanged material has no kinetic energy; the h's need constraints (exit guides) or
// prescribed laws, as in a mesh. A tolerance relative to the largest eigenvalue, not a sign test:
// the zero eigenvalues come out as ±1e-16 λ_max, their sign depends on the instruction set
// (measured: -9.2e-16 with AVX2, positive with AVX-512).
TEST(AleMassMatrix, IsSemidefiniteWithTheTwoMeshMotionsAsNullSpace) {
  const auto el = MakeElement();
  for (unsigned seed : {4u, 9u}) {
    const Vec98 q = RandomState(seed);
    const auto t = el.CalcInertiaTables(C(q));
    auto M = NewMat98();
    el.CalcMassMatrix(t, q, M.get());
    const Eigen::MatrixXd Md = *M;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Md);
    const Eigen::VectorXd ev = es.eigenvalues();  // ascending
    const double top = ev(97);
    Print("mass eigenvalues / max: two smallest", std::max(std::abs(ev(0)), std::abs(ev(1))) / top);
    Print("mass eigenvalues / max: third smallest", ev(2) / top);
    EXPECT_LT(std::abs(ev(0)), 1e-13 * top);
    EXPECT_LT(std::abs(ev(1)), 1e-13 * top);
    EXPECT_GT(ev(2), 1e-8 * top) << "rank below 96";  // measured 1.9e-7
    // the nodal block alone (fixed h) is positive definite
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> en(Eigen::MatrixXd(M->topLeftCorner<96, 96>()));
    EXPECT_GT(en.eigenvalues()(0), 1e-8 * top);

    // the mesh-motion vectors built from the field, and M v = 0 for them
    const Mat3x32 e = ale::NodalVectors(q);
    const double h[2] = {q(ale::kH1), q(ale::kH2)};
    for (int j = 0; j < 2; ++j) {
      Vec98 v = Vec98::Zero();
      v(j == 0 ? ale::kH1 : ale::kH2) = 1.0;
      const double dh = 1e-5 * C(q);
      for (int node = 0; node < 8; ++node) {
        const auto nu = ale::NodeParametric(node);
        if ((nu[2] < 0) != (j == 0)) continue;  // nodes of face j only
        const double x = 0.5 * (1 + nu[0]) * kA, y = 0.5 * (1 + nu[1]) * kB;
        const auto sp = ale::EvaluateShape(kA, kB, h[0], h[1], x, y, h[j] + dh);
        const auto sm = ale::EvaluateShape(kA, kB, h[0], h[1], x, y, h[j] - dh);
        // ∂/∂h of r (S), r_x, r_y, r_h (D columns) at the node: central difference of cubics
        const Vec3 dr = e * (sp.S - sm.S) / (2 * dh);
        v.segment<3>(12 * node) = dr;
        for (int k = 0; k < 3; ++k) v.segment<3>(12 * node + 3 * (k + 1)) = e * (sp.D.col(k) - sm.D.col(k)) / (2 * dh);
      }
      const double r = (*M * v).norm() / (top * v.norm());
      Print("|M v| / (lambda_max |v|), mesh motion of face", r);
      EXPECT_LT(r, 1e-10) << "face " << j;  // measured 6e-13 to 3e-12 (central-difference error)
    }
  }
}

TEST(AleMassMatrix, NodalBlockIsCompactMassKroneckerIdentity) {
  const auto el = MakeElement();
  const Vec98 q = RandomState(5);
  const auto t = el.CalcInertiaTables(C(q));
  auto M = NewMat98();
  el.CalcMassMatrix(t, q, M.get());
  const auto ft = el.MakeFixedLength(C(q));
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(96, 96);
  for (int A = 0; A < 32; ++A)
    for (int B = 0; B < 32; ++B)
      for (int i = 0; i < 3; ++i) K(3 * A + i, 3 * B + i) = ft->compact_mass()(A, B);
  EXPECT_LT(RelDiff(Eigen::MatrixXd(M->topLeftCorner<96, 96>()), K), 1e-13);
  EXPECT_LT(RelDiff(Eigen::MatrixXd(t.value.M00), Eigen::MatrixXd(ft->compact_mass())), 1e-13);
  EXPECT_LT(RelDiff(Eigen::VectorXd(t.value.m0), Eigen::VectorXd(ft->mass_moment())), 1e-13);
}

TEST(AleMassMatrix, MassTimesVectorJacobianEqualsFiniteDifference) {
  const auto el = MakeElement();
  const Vec98 q = RandomState(6);
  const Vec98 v = RandomVelocity(60, 0.4, -0.7);
  auto J = NewMat98();
  el.CalcMassTimesVectorJacobian(el.CalcInertiaTables(C(q)), q, v, J.get());
  auto fd = FdJacobian(
      [&](const Vec98& x) {
        Mat98 M;
        el.CalcMassMatrix(el.CalcInertiaTables(C(x)), x, &M);
        return Vec98(M * v);
      },
      q);
  const double d = RelDiff(*J, *fd);
  Print("d(Mv)/dq vs FD", d);
  EXPECT_LT(d, 1e-6);
  EXPECT_GT(MaxAbs(Eigen::MatrixXd(fd->rightCols<2>())), 1e-8 * MaxAbs(*fd));
}

// =============================================================================================
// Inertia tables
// =============================================================================================

TEST(InertiaTables, DerivativesInCEqualFiniteDifferences) {
  const auto el = MakeElement();
  for (const double c : {kC, 0.05 * kC, 8.0 * kC}) {
  const double h = 1e-6 * c;
  const auto t = el.CalcInertiaTables(c);
  const auto tp = el.CalcInertiaTables(c + h), tm = el.CalcInertiaTables(c - h);
  EXPECT_DOUBLE_EQ(t.c, c);
  double worst = 0.0;
  auto check = [&](const Eigen::MatrixXd& an, const Eigen::MatrixXd& p, const Eigen::MatrixXd& m,
                   const std::string& name) {
    const Eigen::MatrixXd fd = (p - m) / (2 * h);
    const double s = std::max(MaxAbs(fd), MaxAbs(an));
    if (s == 0.0) return;
    const double d = MaxAbs(Eigen::MatrixXd(an - fd)) / s;
    worst = std::max(worst, d);
    EXPECT_LT(d, 1e-6) << name;
  };
  check(t.d_dc.M00, tp.value.M00, tm.value.M00, "M00");
  check(t.d_dc.m0, tp.value.m0, tm.value.m0, "m0");
  for (int j = 0; j < 2; ++j) {
    check(t.d_dc.M0[j], tp.value.M0[j], tm.value.M0[j], "M0[" + std::to_string(j) + "]");
    check(t.d_dc.mh[j], tp.value.mh[j], tm.value.mh[j], "mh[" + std::to_string(j) + "]");
    for (int k = 0; k < 2; ++k)
      check(t.d_dc.Mhh[j][k], tp.value.Mhh[j][k], tm.value.Mhh[j][k],
            "Mhh[" + std::to_string(j) + "][" + std::to_string(k) + "]");
    for (int p = 0; p < 3; ++p)
      check(t.d_dc.Mh_hh[j][p], tp.value.Mh_hh[j][p], tm.value.Mh_hh[j][p],
            "Mh_hh[" + std::to_string(j) + "][" + std::to_string(p) + "]");
  }
  for (int p = 0; p < 3; ++p) check(t.d_dc.M0hh[p], tp.value.M0hh[p], tm.value.M0hh[p], "M0hh[" + std::to_string(p) + "]");
  Print("inertia tables d/dc vs FD (worst member)", worst);
  }
}

TEST(InertiaTables, ValuesMatchIndependentQuadrature) {
  // The tables are those of unit length scaled entry by entry by powers of c: checked against
  // this file's own quadrature of the shape functions at lengths over four decades.
  const auto el = MakeElement();
  for (const double c : {kC, 1e-3 * kC, 0.31 * kC, 4.7 * kC, 30.0 * kC}) {
    // (h1 of the order of c: the reference's points X = h1 + (1 + ζ) c / 2 lose digits to h1 / c)
    const Vec98 q = RandomState(7, 0.4 * c, 1.4 * c);
    const auto t = el.CalcInertiaTables(C(q));
    Mat32 M00 = Mat32::Zero(), Mhh01 = Mat32::Zero(), Mh_hh12 = Mat32::Zero(), M0hh2 = Mat32::Zero();
    std::array<Mat32, 2> M0{Mat32::Zero(), Mat32::Zero()};
    ale::Vec32 m0 = ale::Vec32::Zero(), mh1 = ale::Vec32::Zero();
    for (const Point& p : Points(q)) {
      const double w = p.w * kMat.rho;
      M00 += w * p.sh.S * p.sh.S.transpose();
      for (int j = 0; j < 2; ++j) M0[j] += w * p.sh.S * p.sh.S_h[j].transpose();
      Mhh01 += w * p.sh.S_h[0] * p.sh.S_h[1].transpose();
      Mh_hh12 += w * p.sh.S_h[1] * p.sh.S_hh[0].transpose();
      M0hh2 += w * p.sh.S * p.sh.S_hh[2].transpose();
      m0 += w * p.sh.S;
      mh1 += w * p.sh.S_h[1];
    }
    EXPECT_LT(RelDiff(t.value.M00, M00), 1e-13) << c;
    EXPECT_LT(RelDiff(t.value.M0[0], M0[0]), 1e-13) << c;
    EXPECT_LT(RelDiff(t.value.M0[1], M0[1]), 1e-13) << c;
    EXPECT_LT(RelDiff(t.value.Mhh[0][1], Mhh01), 1e-13) << c;
    EXPECT_LT(RelDiff(t.value.Mh_hh[1][0], Mh_hh12), 1e-13) << c;
    EXPECT_LT(RelDiff(t.value.M0hh[2], M0hh2), 1e-13) << c;
    EXPECT_LT(RelDiff(t.value.m0, m0), 1e-13) << c;
    EXPECT_LT(RelDiff(t.value.mh[1], mh1), 1e-13) << c;
  }
}

// =============================================================================================
// Additional inertial force
// =============================================================================================

TEST(AleInertialForce, MatchesIndependentQuadratureOfNTransposeAh) {
  const auto el = MakeElement();
  const Vec98 q = RandomState(8);
  const Vec98 qd = RandomVelocity(80, 0.3, 0.9);
  Vec98 Fa;
  el.CalcInertialForce(el.CalcInertiaTables(C(q)), q, qd, &Fa, nullptr, nullptr);
  const Vec98 ref = IndependentInertialForce(q, qd);
  const double d = RelDiff(Fa, ref);
  const double dh = RelDiff(Eigen::Vector2d(Fa.tail<2>()), Eigen::Vector2d(ref.tail<2>()));
  Print("F^a vs independent quadrature", d);
  Print("F^a h rows vs independent quadrature (rel to own max)", dh);
  EXPECT_LT(d, 1e-12);
  EXPECT_LT(dh, 1e-12);
}

TEST(AleInertialForce, JacobiansEqualFiniteDifferences) {
  const auto el = MakeElement();
  const Vec98 q = RandomState(9);
  const Vec98 qd = RandomVelocity(90, -0.6, 0.8);
  Vec98 Fa;
  auto Jq = NewMat98(), Jqd = NewMat98();
  el.CalcInertialForce(el.CalcInertiaTables(C(q)), q, qd, &Fa, Jq.get(), Jqd.get());
  auto fa = [&](const Vec98& x, const Vec98& xd) {
    Vec98 r;
    el.CalcInertialForce(el.CalcInertiaTables(C(x)), x, xd, &r, nullptr, nullptr);
    return r;
  };
  auto fdq = FdJacobian([&](const Vec98& x) { return fa(x, qd); }, q);
  auto fdqd = FdJacobian([&](const Vec98& xd) { return fa(q, xd); }, qd);
  const double dq = RelDiff(*Jq, *fdq), dqd = RelDiff(*Jqd, *fdqd);
  Print("dFa/dq vs FD", dq);
  Print("dFa/dqdot vs FD", dqd);
  EXPECT_LT(dq, 1e-6);
  EXPECT_LT(dqd, 1e-6);
}

TEST(AleInertialForce, VanishesWhenMaterialCoordinatesAreAtRest) {
  const auto el = MakeElement();
  const Vec98 q = RandomState(10);
  const Vec98 qd = RandomVelocity(100, 0.0, 0.0);
  Vec98 Fa;
  auto Jq = NewMat98(), Jqd = NewMat98();
  el.CalcInertialForce(el.CalcInertiaTables(C(q)), q, qd, &Fa, Jq.get(), Jqd.get());
  EXPECT_EQ(MaxAbs(Fa), 0.0);
  EXPECT_EQ(MaxAbs(*Jq), 0.0);
  // ∂F^a/∂ḣ is not zero at ḣ = 0 (2 N_e,h q̇_e terms); only the ḣ columns may be non-zero
  EXPECT_EQ(MaxAbs(Eigen::MatrixXd(Jqd->leftCols<96>())), 0.0);
}

// =============================================================================================
// Gravity and energies
// =============================================================================================

TEST(AleGravity, ForceMatchesIndependentQuadratureAndJacobianFd) {
  const auto el = MakeElement();
  const Vec98 q = RandomState(11);
  Vec98 Q;
  auto dQ = NewMat98();
  el.CalcGravityForce(el.CalcInertiaTables(C(q)), q, kG, &Q, dQ.get());
  const Vec98 ref = IndependentGravity(q);
  Print("gravity Q vs independent quadrature", RelDiff(Q, ref));
  EXPECT_LT(RelDiff(Q, ref), 1e-12);
  auto fd = FdJacobian(
      [&](const Vec98& x) {
        Vec98 r;
        el.CalcGravityForce(el.CalcInertiaTables(C(x)), x, kG, &r, nullptr);
        return r;
      },
      q);
  Print("dQ/dq vs FD", RelDiff(*dQ, *fd));
  EXPECT_LT(RelDiff(*dQ, *fd), 1e-6);
}

TEST(AleGravity, PotentialGradientIsMinusQUpToFaceTerms) {
  // V = −∫ρ g·r dV over [h1,h2]: dV/dq_e = −Q_e exactly; for the h rows (moving domain)
  // −dV/dh1 = Q_h1 − ρ∫_{face h1} g·r dA and −dV/dh2 = Q_h2 + ρ∫_{face h2} g·r dA.
  const auto el = MakeElement();
  const Vec98 q = RandomState(12);
  Vec98 Q;
  el.CalcGravityForce(el.CalcInertiaTables(C(q)), q, kG, &Q, nullptr);
  const Vec98 g =
      FdGradient([&](const Vec98& x) { return el.CalcGravityPotential(el.CalcInertiaTables(C(x)), x, kG); }, q);
  const Mat3x32 e = ale::NodalVectors(q);
  double V = 0.0;
  for (const Point& p : Points(q)) V -= p.w * kMat.rho * kG.dot(e * p.sh.S);
  EXPECT_NEAR(el.CalcGravityPotential(el.CalcInertiaTables(C(q)), q, kG) / V, 1.0, 1e-13);
  double B1 = 0.0, B2 = 0.0;
  for (const Point& p : FacePoints(q, q(ale::kH1), 4)) B1 += p.w * kMat.rho * kG.dot(e * p.sh.S);
  for (const Point& p : FacePoints(q, q(ale::kH2), 4)) B2 += p.w * kMat.rho * kG.dot(e * p.sh.S);
  const double s = MaxAbs(Q);
  Print("dV/dq_e + Q_e (rel)", RelDiff(Vec96(-g.head<96>()), Vec96(Q.head<96>())));
  Print("dV/dh1 + Q_h1 (face term ρ∫g·r dA = " + std::to_string(B1) + ")", g(ale::kH1) + Q(ale::kH1));
  EXPECT_LT(RelDiff(Vec96(-g.head<96>()), Vec96(Q.head<96>())), 1e-7);
  EXPECT_LT(std::abs(-g(ale::kH1) - (Q(ale::kH1) - B1)), 1e-7 * s);
  EXPECT_LT(std::abs(-g(ale::kH2) - (Q(ale::kH2) + B2)), 1e-7 * s);
}

TEST(AleEnergy, KineticEnergyIsHalfQdotMQdot) {
  const auto el = MakeElement();
  const Vec98 q = RandomState(13);
  const Vec98 qd = RandomVelocity(130, 0.2, -0.5);
  const double T = el.CalcKineticEnergy(el.CalcInertiaTables(C(q)), q, qd);
  const double Tref = 0.5 * qd.dot(*IndependentMass(q) * qd);
  // and directly: ½∫ρ|ṙ|² dV with ṙ = N q̇
  double T2 = 0.0;
  const Mat3x32 e = ale::NodalVectors(q);
  for (const Point& p : Points(q)) T2 += 0.5 * p.w * kMat.rho * (NMatrix(p.sh, e) * qd).squaredNorm();
  EXPECT_NEAR(T / Tref, 1.0, 1e-12);
  EXPECT_NEAR(T / T2, 1.0, 1e-12);
}

// =============================================================================================
// ḣ = 0: the conventional element
// =============================================================================================

TEST(AleElement, ReducesToConventionalElementWhenMaterialCoordinatesAreFixed) {
  const auto el = MakeElement();
  const Vec98 q = RandomState(14);
  const Vec98 qd = RandomVelocity(140, 0.0, 0.0);
  const auto it = el.CalcInertiaTables(C(q));
  const auto ft = el.MakeFixedLength(C(q));
  const Mat3x32 e = ale::NodalVectors(q);
  // mass
  auto M = NewMat98();
  el.CalcMassMatrix(it, q, M.get());
  Eigen::MatrixXd Mk = Eigen::MatrixXd::Zero(96, 96);
  for (int A = 0; A < 32; ++A)
    for (int B = 0; B < 32; ++B)
      for (int i = 0; i < 3; ++i) Mk(3 * A + i, 3 * B + i) = ft->compact_mass()(A, B);
  EXPECT_LT(RelDiff(Eigen::MatrixXd(M->topLeftCorner<96, 96>()), Mk), 1e-13);
  // force and tangent
  Vec98 f;
  auto K = NewMat98();
  el.CalcAleElasticForce(q, &f, K.get());
  Vec96 f96;
  auto K96 = std::make_unique<Mat96>();
  el.CalcElasticForceAndTangent(*ft, e, nullptr, &f96, K96.get());
  EXPECT_LT(RelDiff(Vec96(f.head<96>()), f96), 1e-12);
  EXPECT_LT(RelDiff(Mat96(K->topLeftCorner<96, 96>()), *K96), 1e-12);
  // no additional inertia
  Vec98 Fa;
  el.CalcInertialForce(it, q, qd, &Fa, nullptr, nullptr);
  EXPECT_EQ(MaxAbs(Fa), 0.0);
  // gravity nodal rows = g ⊗ m0
  Vec98 Q;
  el.CalcGravityForce(it, q, kG, &Q, nullptr);
  Vec96 Qk;
  for (int A = 0; A < 32; ++A)
    for (int i = 0; i < 3; ++i) Qk(3 * A + i) = kG(i) * ft->mass_moment()(A);
  EXPECT_LT(RelDiff(Vec96(Q.head<96>()), Qk), 1e-13);
}
