// Invariant-tensor ("pre-integration", seed Eq. 14 / App. A.1) elastic path, reached through
// SolidElement with ElementOptions::elastic_path = ElasticPath::kInvariant: it integrates
// exactly, so it must equal Gauss quadrature at the exact order (7 per direction; the elastic
// integrands have degree 12 in each parametric direction) to round-off.
#include <gtest/gtest.h>

#include <iostream>
#include <memory>
#include <random>

#include "ale/element.hpp"
#include "ale_test_util.hpp"

namespace {

using ale::Mat3x32;
using ale::Mat96;
using ale::Vec96;
using ale_test::RelDiff;

const ale::Material kMat{2.0e11, 0.3, 7800.0};

ale::SolidElement Make(double a, double b, ale::ElasticPath path, int quadrature, double damping = 0.0) {
  ale::ElementOptions o;
  o.elastic_path = path;
  o.quadrature = quadrature;
  o.stiffness_damping = damping;
  return ale::SolidElement(a, b, kMat, o);
}

struct Case {
  double a, b, c;
  double amp;
  unsigned seed;
};

Mat3x32 State(const Case& k) {
  std::mt19937 rng(k.seed);
  Mat3x32 e = ale_test::BoxNodalVectors(k.a, k.b, k.c);
  ale_test::Perturb(&e, k.amp, std::max({k.a, k.b, k.c}), &rng);
  return e;
}

const Case kCases[] = {{0.7, 0.3, 1.3, 0.3, 1}, {1.0, 1.0, 1.0, 0.05, 2}, {0.2, 0.1, 0.7, 0.15, 3}};

}  // namespace

TEST(InvariantElastic, TablesExistOnlyForInvariantPath) {
  const auto inv = Make(0.7, 0.3, ale::ElasticPath::kInvariant, 4);
  const auto quad = Make(0.7, 0.3, ale::ElasticPath::kQuadrature, 4);
  EXPECT_NE(inv.MakeFixedLength(1.3)->invariant(), nullptr);
  EXPECT_EQ(quad.MakeFixedLength(1.3)->invariant(), nullptr);
}

TEST(InvariantElastic, ForceTangentAndEnergyEqualExactQuadrature) {
  for (const Case& k : kCases) {
    const auto inv = Make(k.a, k.b, ale::ElasticPath::kInvariant, 4);
    const auto quad = Make(k.a, k.b, ale::ElasticPath::kQuadrature, 7);
    const auto ti = inv.MakeFixedLength(k.c);
    const auto tq = quad.MakeFixedLength(k.c);
    const Mat3x32 e = State(k);
    Vec96 fi, fq, fi2;
    auto Ki = std::make_unique<Mat96>(), Kq = std::make_unique<Mat96>();
    inv.CalcElasticForceAndTangent(*ti, e, nullptr, &fi, Ki.get());
    quad.CalcElasticForceAndTangent(*tq, e, nullptr, &fq, Kq.get());
    inv.CalcElasticForce(*ti, e, nullptr, &fi2);
    const double Ui = inv.CalcStrainEnergy(*ti, e), Uq = quad.CalcStrainEnergy(*tq, e);
    const double df = RelDiff(fi, fq), dK = RelDiff(*Ki, *Kq), dU = std::abs(Ui / Uq - 1);
    std::cout << "[invariant] box " << k.a << "x" << k.b << "x" << k.c << " amp " << k.amp << ": force " << df
              << ", tangent " << dK << ", energy " << dU << "\n";
    EXPECT_LT(df, 1e-11);
    EXPECT_LT(dK, 1e-11);
    EXPECT_LT(dU, 1e-11);
    EXPECT_LT(RelDiff(fi2, fi), 1e-13) << "CalcElasticForce != force of CalcElasticForceAndTangent";
  }
}

TEST(InvariantElastic, DampedForceAndTangentsEqualExactQuadrature) {
  const double beta = 0.01;
  for (const Case& k : kCases) {
    const auto inv = Make(k.a, k.b, ale::ElasticPath::kInvariant, 4, beta);
    const auto quad = Make(k.a, k.b, ale::ElasticPath::kQuadrature, 7, beta);
    const auto ti = inv.MakeFixedLength(k.c);
    const auto tq = quad.MakeFixedLength(k.c);
    const Mat3x32 e = State(k);
    const Mat3x32 v = State({k.a, k.b, k.c, 0.2, k.seed + 100}) - ale_test::BoxNodalVectors(k.a, k.b, k.c);
    Vec96 fi, fq;
    auto Ki = std::make_unique<Mat96>(), Kq = std::make_unique<Mat96>();
    auto Ri = std::make_unique<Mat96>(), Rq = std::make_unique<Mat96>();
    inv.CalcElasticForceAndTangent(*ti, e, &v, &fi, Ki.get(), Ri.get());
    quad.CalcElasticForceAndTangent(*tq, e, &v, &fq, Kq.get(), Rq.get());
    const double df = RelDiff(fi, fq), dK = RelDiff(*Ki, *Kq), dR = RelDiff(*Ri, *Rq);
    std::cout << "[invariant damped] box " << k.a << "x" << k.b << "x" << k.c << ": force " << df << ", K " << dK
              << ", R " << dR << "\n";
    EXPECT_LT(df, 1e-11);
    EXPECT_LT(dK, 1e-11);
    EXPECT_LT(dR, 1e-11);
  }
}

TEST(InvariantElastic, TablesForOneLengthServeThatLengthOnly) {
  // the invariant tensors depend on c (slope scaling): tables for two lengths must both be right
  const auto inv = Make(0.2, 0.1, ale::ElasticPath::kInvariant, 4);
  const auto quad = Make(0.2, 0.1, ale::ElasticPath::kQuadrature, 7);
  for (double c : {0.3, 0.9}) {
    const Case k{0.2, 0.1, c, 0.1, 11};
    const Mat3x32 e = State(k);
    Vec96 fi, fq;
    inv.CalcElasticForce(*inv.MakeFixedLength(c), e, nullptr, &fi);
    quad.CalcElasticForce(*quad.MakeFixedLength(c), e, nullptr, &fq);
    EXPECT_LT(RelDiff(fi, fq), 1e-11) << "c = " << c;
  }
}

TEST(InvariantElastic, MixedStressTangentEqualsExactQuadrature) {
  // The mixed-stress ("MIP") tangent replaces the stress of the geometric term by that of the
  // strain linearised along the last increment de, E − ½ ΔFᵀΔF. The invariant path forms it in
  // Gram space (𝕂 : deᵀde), the quadrature path point by point (C : ½ΔFᵀΔF): two independent
  // derivations that must agree at the exact order. The force is unchanged, de = 0 gives the
  // standard tangent, and the change is a geometric stiffness (δ_ij blocks) quadratic in de.
  for (const Case& k : kCases) {
    const auto inv = Make(k.a, k.b, ale::ElasticPath::kInvariant, 4);
    const auto quad = Make(k.a, k.b, ale::ElasticPath::kQuadrature, 7);
    const auto ti = inv.MakeFixedLength(k.c);
    const auto tq = quad.MakeFixedLength(k.c);
    const Mat3x32 e = State(k);
    const Mat3x32 de = State({k.a, k.b, k.c, 0.1, k.seed + 200}) - ale_test::BoxNodalVectors(k.a, k.b, k.c);
    const Mat3x32 de2 = 2.0 * de, zero = Mat3x32::Zero();
    Vec96 fi, fq, f0;
    auto Ki = std::make_unique<Mat96>(), Kq = std::make_unique<Mat96>(), K0 = std::make_unique<Mat96>();
    auto Kz = std::make_unique<Mat96>(), K2 = std::make_unique<Mat96>();
    inv.CalcElasticForceAndTangent(*ti, e, nullptr, &fi, Ki.get(), nullptr, &de);
    quad.CalcElasticForceAndTangent(*tq, e, nullptr, &fq, Kq.get(), nullptr, &de);
    inv.CalcElasticForceAndTangent(*ti, e, nullptr, &f0, K0.get());
    inv.CalcElasticForceAndTangent(*ti, e, nullptr, nullptr, Kz.get(), nullptr, &zero);
    inv.CalcElasticForceAndTangent(*ti, e, nullptr, nullptr, K2.get(), nullptr, &de2);
    const Mat96 dK = *Ki - *K0, dK2 = *K2 - *K0;
    double offblock = 0.0, unequal = 0.0;
    for (int A = 0; A < 32; ++A)
      for (int B = 0; B < 32; ++B)
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) {
            const double v = dK(3 * A + i, 3 * B + j);
            if (i != j) offblock = std::max(offblock, std::abs(v));
            else unequal = std::max(unequal, std::abs(v - dK(3 * A, 3 * B)));
          }
    const double scale = dK.cwiseAbs().maxCoeff();
    std::cout << "[mixed] box " << k.a << "x" << k.b << "x" << k.c << ": invariant vs quadrature " << RelDiff(*Ki, *Kq)
              << ", |change| / |K| " << scale / K0->cwiseAbs().maxCoeff() << "\n";
    EXPECT_GT(scale, 1e-6 * K0->cwiseAbs().maxCoeff()) << "the increment must change the tangent";
    EXPECT_LT(RelDiff(*Ki, *Kq), 1e-11);
    EXPECT_EQ(RelDiff(fi, f0), 0.0) << "the force must not depend on de";
    EXPECT_LT(RelDiff(fq, f0), 1e-11);
    EXPECT_LT(RelDiff(*Kz, *K0), 1e-15) << "de = 0 must give the standard tangent";
    EXPECT_LT(offblock, 1e-12 * scale) << "the change must be a geometric stiffness (x I3)";
    EXPECT_LT(unequal, 1e-12 * scale);
    EXPECT_LT(RelDiff(dK2, Mat96(4.0 * dK)), 1e-12) << "the change must be quadratic in de";
  }
}

TEST(InvariantElastic, EnergyFormedWithTheForceIsTheStrainEnergyBitForBit) {
  // The energy CalcElasticForce forms with the force (from the same Gram matrix and stress) is
  // CalcStrainEnergy's, bit for bit, with and without Kelvin–Voigt damping (then the elastic
  // Gram matrix apart from the damped stress), and the force is unchanged by asking for it;
  // the quadrature path does not form it (NaN).
  for (const double beta : {0.0, 0.01}) {
    for (const Case& k : kCases) {
      const auto inv = Make(k.a, k.b, ale::ElasticPath::kInvariant, 4, beta);
      const auto t = inv.MakeFixedLength(k.c);
      const Mat3x32 e = State(k);
      const Mat3x32 v = State({k.a, k.b, k.c, 0.2, k.seed + 100}) - ale_test::BoxNodalVectors(k.a, k.b, k.c);
      Vec96 f1, f2;
      double U = -1.0;
      inv.CalcElasticForce(*t, e, &v, &f1);
      inv.CalcElasticForce(*t, e, &v, &f2, &U);
      EXPECT_EQ(U, inv.CalcStrainEnergy(*t, e)) << beta;
      EXPECT_GT(U, 0.0);
      EXPECT_EQ((f1 - f2).lpNorm<Eigen::Infinity>(), 0.0);
    }
  }
  const auto quad = Make(0.7, 0.3, ale::ElasticPath::kQuadrature, 4);
  Vec96 f;
  double U = 0.0;
  quad.CalcElasticForce(*quad.MakeFixedLength(1.3), State(kCases[0]), nullptr, &f, &U);
  EXPECT_TRUE(std::isnan(U));
}
