// Locking remedy of the solid element (ElementOptions::locking = Locking::kDecoupled,
// ale/material.hpp ElasticLaw; docs/locking.md): the law itself, rigid motion, the constant-strain
// patch test, force = energy gradient and every tangent against finite differences on the
// quadrature, invariant and ALE paths, the invariant path against exact quadrature, identity with
// the plain element at ν = 0, and the static cantilever against beam theory.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <iostream>
#include <memory>
#include <random>

#include "ale/element.hpp"
#include "ale/errors.hpp"
#include "ale/loads.hpp"
#include "ale/model.hpp"
#include "ale/shape_functions.hpp"
#include "ale/static_solver.hpp"
#include "ale_test_util.hpp"

namespace {

using ale::Mat3;
using ale::Mat3x32;
using ale::Mat96;
using ale::Mat98;
using ale::Vec3;
using ale::Vec96;
using ale::Vec98;
using ale_test::MaxAbs;
using ale_test::RelDiff;

const ale::Material kAl{7.0e10, 0.3, 2700.0};
constexpr double kA = 0.7, kB = 0.3, kC = 1.3;

ale::SolidElement Make(ale::ElasticPath path, int quadrature = 4, double damping = 0.0,
                       ale::Locking locking = ale::Locking::kDecoupled, const ale::Material& m = kAl) {
  ale::ElementOptions o;
  o.quadrature = quadrature;
  o.elastic_path = path;
  o.stiffness_damping = damping;
  o.locking = locking;
  return ale::SolidElement(kA, kB, m, o);
}

Mat3x32 RandomState(double amp, unsigned seed) {
  std::mt19937 rng(seed);
  Mat3x32 e = ale_test::BoxNodalVectors(kA, kB, kC);
  ale_test::Perturb(&e, amp, kC, &rng);
  return e;
}
Vec96 Flat(const Mat3x32& e) { return Eigen::Map<const Vec96>(e.data()); }
Mat3x32 Unflat(const Vec96& v) { return Eigen::Map<const Mat3x32>(v.data()); }

// The decoupled strain energy density, written out independently of ale::ElasticLaw:
// W = μ E:E + ½ λ_t (E_xx + E_yy)² + μ ν E_hh², λ_t = 2λμ/(λ + 2μ) (plane stress in the section).
double DecoupledDensity(const Mat3& F, const ale::Material& m) {
  const Mat3 E = 0.5 * (F.transpose() * F - Mat3::Identity());
  const double lam = m.Lambda(), mu = m.Mu(), lt = 2 * lam * mu / (lam + 2 * mu);
  const double tt = E(0, 0) + E(1, 1);
  return mu * E.squaredNorm() + 0.5 * lt * tt * tt + mu * m.nu * E(2, 2) * E(2, 2);
}

double IndependentEnergy(const ale::Material& m, const Mat3x32& e, int n) {
  const ale_test::Rule g = ale_test::IndependentGauss(n);
  double U = 0.0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const auto sh = ale::EvaluateShape(kA, kB, 0.0, kC, kA * (1 + g.x[i]) / 2, kB * (1 + g.x[j]) / 2,
                                           kC * (1 + g.x[k]) / 2);
        U += g.w[i] * g.w[j] * g.w[k] * kA * kB * kC / 8 * DecoupledDensity(e * sh.D, m);
      }
  return U;
}

}  // namespace

TEST(ElasticLaw, DecoupledGivesYoungsModulusAxiallyAndIsotropicAtNuZero) {
  const ale::ElasticLaw w = ale::ElasticLaw::Of(kAl, ale::Locking::kDecoupled);
  ASSERT_TRUE(w.decoupled);
  // S_hh = (2μ + κ_h) E_hh = E E_hh (uniaxial, no transverse strain needed): 2μ(1 + ν) = E
  EXPECT_NEAR((2 * w.mu + w.kappa_h) / kAl.E, 1.0, 1e-15);
  // the section's in-plane law is plane stress: λ_t + 2μ = E/(1 − ν²)
  EXPECT_NEAR((w.lambda_t + 2 * w.mu) / (kAl.E / (1 - kAl.nu * kAl.nu)), 1.0, 1e-15);
  EXPECT_FALSE(ale::ElasticLaw::Of(kAl, ale::Locking::kNone).decoupled);
  EXPECT_FALSE(ale::ElasticLaw::Of(ale::Material{kAl.E, 0.0, kAl.rho}, ale::Locking::kDecoupled).decoupled)
      << "at nu = 0 the decoupled law is the isotropic one";
}

TEST(ElementOptions, RejectsAnUnknownLockingValue) {
  ale::ElementOptions o;
  o.locking = static_cast<ale::Locking>(7);
  EXPECT_THROW(o.Validate(), ale::InvalidArgument);
}

class DecoupledPath : public ::testing::TestWithParam<ale::ElasticPath> {};

TEST_P(DecoupledPath, RigidMotionGivesZeroStrainEnergyAndForce) {
  std::mt19937 rng(7);
  const auto el = Make(GetParam());
  const auto t = el.MakeFixedLength(kC);
  for (int trial = 0; trial < 3; ++trial) {
    const Mat3 R = ale_test::RandomRotation(&rng);
    const Vec3 d(3.0, -7.0, 11.0);
    const Mat3x32 e = ale_test::AffineNodalVectors(kA, kB, kC, 0.0, d, R);
    Vec96 f;
    auto K = std::make_unique<Mat96>();
    el.CalcElasticForceAndTangent(*t, e, nullptr, &f, K.get());
    EXPECT_LT(MaxAbs(f), 1e-12 * kAl.E * kB * kC) << "max |F^e| = " << MaxAbs(f);
    EXPECT_LT(std::abs(el.CalcStrainEnergy(*t, e)), 1e-20 * kAl.E * kA * kB * kC);
  }
}

// Constant-strain patch test: an affine deformation r = G X gives E = ½(GᵀG − I) everywhere, the
// energy V W(E) and face tractions P = G S(E) exactly, S of the decoupled law (written out here).
TEST_P(DecoupledPath, ConstantStrainPatchTestIsPassedExactly) {
  const auto el = Make(GetParam());
  const auto t = el.MakeFixedLength(kC);
  const double lx = 1.1, ly = 0.95, lz = 1.2;
  const Mat3 G = Vec3(lx, ly, lz).asDiagonal();
  const Mat3x32 e = ale_test::AffineNodalVectors(kA, kB, kC, 0.0, Vec3::Zero(), G);
  const Vec3 Ed(0.5 * (lx * lx - 1), 0.5 * (ly * ly - 1), 0.5 * (lz * lz - 1));
  const double lam = kAl.Lambda(), mu = kAl.Mu(), lt = 2 * lam * mu / (lam + 2 * mu), V = kA * kB * kC;
  const Vec3 S(2 * mu * Ed(0) + lt * (Ed(0) + Ed(1)), 2 * mu * Ed(1) + lt * (Ed(0) + Ed(1)), kAl.E * Ed(2));
  const double W = mu * Ed.squaredNorm() + 0.5 * lt * (Ed(0) + Ed(1)) * (Ed(0) + Ed(1)) + mu * kAl.nu * Ed(2) * Ed(2);
  EXPECT_NEAR(el.CalcStrainEnergy(*t, e) / (V * W), 1.0, 1e-13);
  const Vec3 P(lx * S(0), ly * S(1), lz * S(2));
  const Vec3 area(kB * kC, kA * kC, kA * kB);
  Vec96 f;
  el.CalcElasticForce(*t, e, nullptr, &f);
  const auto& s = ale_test::NodeSigns();
  for (int dir = 0; dir < 3; ++dir)
    for (double side : {-1.0, 1.0}) {
      Vec3 sum = Vec3::Zero();
      for (int i = 0; i < 8; ++i)
        if (s[i][dir] == side) sum += f.segment<3>(3 * (4 * i));
      Vec3 ref = Vec3::Zero();
      ref(dir) = side * P(dir) * area(dir);
      EXPECT_LT((sum - ref).norm(), 1e-12 * std::abs(P(dir) * area(dir))) << "face " << dir << " " << side;
    }
}

TEST_P(DecoupledPath, ForceIsGradientOfIndependentEnergy) {
  const auto el = Make(GetParam(), 7);
  const auto t = el.MakeFixedLength(kC);
  const Mat3x32 e = RandomState(0.05, 2);
  EXPECT_NEAR(el.CalcStrainEnergy(*t, e) / IndependentEnergy(kAl, e, 7), 1.0, 1e-12);
  Vec96 f;
  el.CalcElasticForce(*t, e, nullptr, &f);
  const Vec96 q = Flat(e);
  Vec96 fd;
  for (int j = 0; j < 96; ++j) {
    const double h = 1e-6;
    Vec96 qp = q, qm = q;
    qp(j) += h;
    qm(j) -= h;
    fd(j) = (IndependentEnergy(kAl, Unflat(qp), 7) - IndependentEnergy(kAl, Unflat(qm), 7)) / (2 * h);
  }
  const double d = RelDiff(f, fd);
  std::cout << "[fd] decoupled F^e vs dU/dq: " << d << "\n";
  EXPECT_LT(d, 1e-6);
}

// K and (with Kelvin–Voigt damping) R against central differences of the force.
TEST_P(DecoupledPath, TangentsEqualFiniteDifferenceJacobians) {
  for (double beta : {0.0, 0.01}) {
    const auto el = Make(GetParam(), 4, beta);
    const auto t = el.MakeFixedLength(kC);
    const Mat3x32 e = RandomState(0.05, 3);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1, 1);
    Mat3x32 v;
    for (int A = 0; A < 32; ++A)
      for (int i = 0; i < 3; ++i) v(i, A) = u(rng) * (A % 4 == 0 ? 0.5 : 0.3);
    const Mat3x32* vp = beta > 0 ? &v : nullptr;
    Vec96 f, f2;
    auto K = std::make_unique<Mat96>(), R = std::make_unique<Mat96>();
    el.CalcElasticForceAndTangent(*t, e, vp, &f, K.get(), R.get());
    el.CalcElasticForce(*t, e, vp, &f2);
    EXPECT_LT(RelDiff(f, f2), 1e-13);
    auto fdK = std::make_unique<Mat96>(), fdR = std::make_unique<Mat96>();
    const Vec96 q = Flat(e), qd = Flat(v);
    for (int j = 0; j < 96; ++j) {
      const double h = 1e-6;
      Vec96 a = q, b = q, fp, fm;
      a(j) += h;
      b(j) -= h;
      el.CalcElasticForce(*t, Unflat(a), vp, &fp);
      el.CalcElasticForce(*t, Unflat(b), vp, &fm);
      fdK->col(j) = (fp - fm) / (2 * h);
      if (beta > 0) {
        Vec96 va = qd, vb = qd;
        va(j) += h;
        vb(j) -= h;
        const Mat3x32 Va = Unflat(va), Vb = Unflat(vb);
        el.CalcElasticForce(*t, e, &Va, &fp);
        el.CalcElasticForce(*t, e, &Vb, &fm);
        fdR->col(j) = (fp - fm) / (2 * h);
      }
    }
    const double dK = RelDiff(*K, *fdK);
    std::cout << "[fd] decoupled K vs FD (beta " << beta << "): " << dK << "\n";
    EXPECT_LT(dK, 1e-6);
    if (beta > 0) {
      const double dR = RelDiff(*R, *fdR);
      std::cout << "[fd] decoupled R vs FD: " << dR << "\n";
      EXPECT_LT(dR, 1e-6);
    } else {
      EXPECT_LT(MaxAbs(Mat96(*K - K->transpose())), 1e-12 * MaxAbs(*K));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Paths, DecoupledPath,
                         ::testing::Values(ale::ElasticPath::kQuadrature, ale::ElasticPath::kInvariant),
                         [](const auto& info) {
                           return info.param == ale::ElasticPath::kQuadrature ? std::string("Quadrature")
                                                                              : std::string("Invariant");
                         });

// The invariant tensors under the remedy integrate exactly: equal to 7-point quadrature.
TEST(DecoupledInvariant, EqualsExactQuadrature) {
  const auto inv = Make(ale::ElasticPath::kInvariant);
  const auto q7 = Make(ale::ElasticPath::kQuadrature, 7);
  const auto ti = inv.MakeFixedLength(kC), tq = q7.MakeFixedLength(kC);
  const Mat3x32 e = RandomState(0.3, 6);
  Vec96 fi, fq;
  auto Ki = std::make_unique<Mat96>(), Kq = std::make_unique<Mat96>();
  inv.CalcElasticForceAndTangent(*ti, e, nullptr, &fi, Ki.get());
  q7.CalcElasticForceAndTangent(*tq, e, nullptr, &fq, Kq.get());
  std::cout << "[exact] invariant vs quadrature 7: force " << RelDiff(fi, fq) << ", tangent " << RelDiff(*Ki, *Kq)
            << "\n";
  EXPECT_LT(RelDiff(fi, fq), 1e-12);
  EXPECT_LT(RelDiff(*Ki, *Kq), 1e-12);
  EXPECT_NEAR(inv.CalcStrainEnergy(*ti, e) / q7.CalcStrainEnergy(*tq, e), 1.0, 1e-12);
}

// The mixed-stress tangent (Magisano et al.) under the remedy: the force is the same, and at the
// converged state (increment zero) the tangent is the standard one.
TEST(DecoupledQuadrature, MixedTangentWithZeroIncrementIsTheStandardTangent) {
  const auto el = Make(ale::ElasticPath::kQuadrature, 4);
  const auto t = el.MakeFixedLength(kC);
  const Mat3x32 e = RandomState(0.05, 8), de = Mat3x32::Zero();
  Vec96 f1, f2;
  auto K1 = std::make_unique<Mat96>(), K2 = std::make_unique<Mat96>();
  el.CalcElasticForceAndTangent(*t, e, nullptr, &f1, K1.get());
  el.CalcElasticForceAndTangent(*t, e, nullptr, &f2, K2.get(), nullptr, &de);
  EXPECT_LT(RelDiff(f2, f1), 1e-14);
  EXPECT_LT(RelDiff(*K2, *K1), 1e-13);
}

// At ν = 0 the remedy is the plain element bit for bit, on every path.
TEST(Decoupled, IsThePlainElementBitForBitAtNuZero) {
  const ale::Material m0{kAl.E, 0.0, kAl.rho};
  const Mat3x32 e = RandomState(0.1, 9);
  for (auto path : {ale::ElasticPath::kQuadrature, ale::ElasticPath::kInvariant}) {
    const auto a = Make(path, 4, 0.0, ale::Locking::kNone, m0), b = Make(path, 4, 0.0, ale::Locking::kDecoupled, m0);
    const auto ta = a.MakeFixedLength(kC), tb = b.MakeFixedLength(kC);
    Vec96 fa, fb;
    auto Ka = std::make_unique<Mat96>(), Kb = std::make_unique<Mat96>();
    a.CalcElasticForceAndTangent(*ta, e, nullptr, &fa, Ka.get());
    b.CalcElasticForceAndTangent(*tb, e, nullptr, &fb, Kb.get());
    EXPECT_EQ(MaxAbs(Vec96(fa - fb)), 0.0);
    EXPECT_EQ(MaxAbs(Mat96(*Ka - *Kb)), 0.0);
  }
}

// ALE path: the 98 x 98 Jacobian (h columns and rows included) against central differences, and
// the nodal rows against the fixed-length element of the same law.
TEST(DecoupledAle, JacobianEqualsFiniteDifferenceIncludingHColumns) {
  const double h1 = 0.3, h2 = 1.0;
  std::mt19937 rng(11);
  Mat3x32 e = ale_test::BoxNodalVectors(kA, kB, h2 - h1, h1);
  ale_test::Perturb(&e, 0.05, kA, &rng);
  Vec98 q;
  q.head<96>() = Eigen::Map<const Vec96>(e.data());
  q(ale::kH1) = h1;
  q(ale::kH2) = h2;
  for (auto path : {ale::ElasticPath::kQuadrature, ale::ElasticPath::kInvariant}) {
    const auto el = Make(path, 4);
    Vec98 f, fn;
    auto K = std::make_unique<Mat98>();
    el.CalcAleElasticForce(q, &f, K.get());
    el.CalcAleElasticForce(q, &fn, nullptr);
    EXPECT_LT(RelDiff(f, fn), 1e-13);
    auto fd = std::make_unique<Mat98>();
    for (int j = 0; j < 98; ++j) {
      Vec98 a = q, b = q, fa, fb;
      a(j) += 1e-6;
      b(j) -= 1e-6;
      el.CalcAleElasticForce(a, &fa, nullptr);
      el.CalcAleElasticForce(b, &fb, nullptr);
      fd->col(j) = (fa - fb) / 2e-6;
    }
    const double d = RelDiff(*K, *fd);
    const double dh = RelDiff(Eigen::MatrixXd(K->rightCols<2>()), Eigen::MatrixXd(fd->rightCols<2>()));
    const double dr = RelDiff(Eigen::MatrixXd(K->bottomRows<2>()), Eigen::MatrixXd(fd->bottomRows<2>()));
    std::cout << "[fd] decoupled ALE K vs FD: all " << d << ", h columns " << dh << ", h rows " << dr << "\n";
    EXPECT_LT(d, 1e-6);
    EXPECT_LT(dh, 1e-6);
    EXPECT_LT(dr, 1e-6);
    const auto t = el.MakeFixedLength(h2 - h1);
    Vec96 f96;
    el.CalcElasticForce(*t, e, nullptr, &f96);
    EXPECT_LT(RelDiff(Vec96(f.head<96>()), f96), 1e-12);
    // the ALE strain energy is the same law's
    const auto plain = Make(path, 4, 0.0, ale::Locking::kNone);
    EXPECT_GT(std::abs(el.CalcAleStrainEnergy(q) / plain.CalcAleStrainEnergy(q) - 1.0), 1e-4);
  }
}

// ---------------------------------------------------------------------------------------------
// Static cantilever against beam theory (the accuracy target: 0.5 % from 4 elements on).
// Clamped face (positions and in-face slopes of the root layer held, as the scenes do), one element
// through the section, linear range (δ/L = 1e-4). Beam theory (Timoshenko 1921; shear
// coefficient of the rectangle κ = 10(1 + ν)/(12 + 11ν), Cowper 1966):
//   tip load P:        δ = P L³/(3EI) + P L/(κGA)
//   own weight q = ρgA: δ = q L⁴/(8EI) + q L²/(2κGA)
//   axial pull P:      δ = P L/(EA)
namespace {

struct Section {
  const char* name;
  double L, W, H;  // length; local x (width, global Y); local y (height, global Z: the bending direction)
  double E, rho;
};
enum class Load { kTip, kGravity, kAxial };

double CantileverError(const Section& s, double nu, int elements, ale::Locking locking, Load load) {
  ale::Model m;
  ale::BoxMeshSpec ms;
  ms.length = s.L;
  ms.width = s.W;
  ms.height = s.H;
  ms.elements = elements;
  ms.placement.R.col(0) = Vec3::UnitY();
  ms.placement.R.col(1) = Vec3::UnitZ();
  ms.placement.R.col(2) = Vec3::UnitX();
  ale::BodyOptions bo;
  bo.material = ale::Material{s.E, nu, s.rho};
  bo.element.locking = locking;
  m.AddBody(ms, bo);
  m.ClampLayer(0, 0);
  const double A = s.W * s.H, I = s.W * s.H * s.H * s.H / 12.0, G = s.E / (2 * (1 + nu));
  const double kappa = 10 * (1 + nu) / (12 + 11 * nu);
  double theory = 0.0;
  Vec3 F = Vec3::Zero();
  if (load == Load::kTip) {
    const double P = 1e-4 * 3 * s.E * I / (s.L * s.L);
    F = Vec3(0, 0, -P);
    theory = P * std::pow(s.L, 3) / (3 * s.E * I) + P * s.L / (kappa * G * A);
  } else if (load == Load::kAxial) {
    const double P = 1e-4 * s.E * A;
    F = Vec3(P, 0, 0);
    theory = P * s.L / (s.E * A);
  } else {
    const double q0 = s.rho * 9.81 * A, scale = (1e-4 * s.L) / (q0 * std::pow(s.L, 4) / (8 * s.E * I));
    m.SetGravity(Vec3(0, 0, -9.81 * scale));
    const double q = q0 * scale;
    theory = q * std::pow(s.L, 4) / (8 * s.E * I) + q * s.L * s.L / (2 * kappa * G * A);
  }
  if (load != Load::kGravity) {  // consistent loads of a uniform traction on the end face
    m.AddLoad(std::make_unique<ale::PointForce>(m, 0, Vec3(0.5 * s.W, 0.5 * s.H, s.L), (2.0 / 3.0) * F));
    for (double x : {0.0, s.W})
      for (double y : {0.0, s.H}) m.AddLoad(std::make_unique<ale::PointForce>(m, 0, Vec3(x, y, s.L), F / 12.0));
  }
  m.Finalize();
  ale::StaticOptions so;
  so.load_steps = 1;
  const ale::StaticResult sr = ale::SolveStatic(m, so);
  EXPECT_TRUE(sr.converged) << sr.message;
  const Vec3 tip = m.Position(0, Vec3(0.5 * s.W, 0.5 * s.H, s.L));
  const double model = load == Load::kAxial ? tip.x() - s.L : -tip.z();
  return model / theory - 1.0;
}

// Princeton beam (Dowell & Traybar 1975), the moving strip of seed example 4.3, a deep section.
const Section kSections[] = {
    {"princeton", 0.508, 0.0127, 0.003175, 7.17e10, 2800.0},
    {"strip", 1.8, 0.154, 0.00952, 6.8335e10, 2738.6},
    {"deep", 2.0, 0.1, 0.1, 2.0e11, 7850.0},
};

}  // namespace

TEST(DecoupledCantilever, WithinHalfAPercentOfBeamTheoryFromFourElements) {
  for (const Section& s : kSections)
    for (double nu : {0.3, 0.33})
      for (int ne : {4, 8})
        for (Load load : {Load::kTip, Load::kGravity, Load::kAxial}) {
          const double err = CantileverError(s, nu, ne, ale::Locking::kDecoupled, load);
          std::cout << "[cantilever] " << s.name << " nu " << nu << " elements " << ne << " load "
                    << static_cast<int>(load) << ": " << err << "\n";
          EXPECT_LT(std::abs(err), 5e-3) << s.name << " nu " << nu << " elements " << ne << " load "
                                         << static_cast<int>(load);
        }
}

// The plain element locks on the same problem (why the remedy exists): more than 3 % too stiff
// in bending for the thin sections at 4 elements.
TEST(PlainCantilever, LocksInBendingAtNuPointThree) {
  for (int k = 0; k < 2; ++k) {
    const double err = CantileverError(kSections[k], 0.3, 4, ale::Locking::kNone, Load::kTip);
    std::cout << "[cantilever] plain " << kSections[k].name << " tip, 4 elements: " << err << "\n";
    EXPECT_LT(err, -0.03);
  }
}
