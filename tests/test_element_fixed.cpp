// Fixed-length (conventional ANCF, 96 coordinates) path of SolidElement (element.hpp):
// peer data (Project Chrono ChElementHexaANCF_3843), rigid motion, energy/force/tangent
// consistency, compact mass, analytic uniform stretch, quadrature convergence, no heap use.
#include <gtest/gtest.h>

#include <limits>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <memory>
#include <new>
#include <random>
#include <string>

#include <Eigen/Dense>

#include "ale/element.hpp"
#include "ale/shape_functions.hpp"
#include "ale_test_util.hpp"
// Private: the kernels with an explicit register-tile shape (test-only entry points).
#include "../plugin/src/element_kernels.hpp"

// ---------------------------------------------------------------------------------------------
// Allocation counting: global operator new/delete are replaced here, and malloc & co. are
// interposed (Eigen's dynamic matrices allocate with malloc, not operator new).
// ---------------------------------------------------------------------------------------------
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_new_calls{0};
std::atomic<long> g_malloc_calls{0};
}  // namespace

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void __libc_free(void*);
void* __libc_memalign(size_t, size_t);

void* malloc(size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_malloc_calls;
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t s) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_malloc_calls;
  return __libc_calloc(n, s);
}
void* realloc(void* p, size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_malloc_calls;
  return __libc_realloc(p, n);
}
void free(void* p) { __libc_free(p); }
void* aligned_alloc(size_t al, size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_malloc_calls;
  return __libc_memalign(al, n);
}
void* memalign(size_t al, size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_malloc_calls;
  return __libc_memalign(al, n);
}
int posix_memalign(void** p, size_t al, size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_malloc_calls;
  *p = __libc_memalign(al, n);
  return *p ? 0 : 12 /*ENOMEM*/;
}
}

namespace {
void* CountedNew(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_new_calls;
  void* p = __libc_malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  return p;
}
void* CountedNewAligned(std::size_t n, std::align_val_t al) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_new_calls;
  void* p = __libc_memalign(static_cast<size_t>(al), n ? n : 1);
  if (!p) throw std::bad_alloc();
  return p;
}
}  // namespace

void* operator new(std::size_t n) { return CountedNew(n); }
void* operator new[](std::size_t n) { return CountedNew(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try { return CountedNew(n); } catch (...) { return nullptr; }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try { return CountedNew(n); } catch (...) { return nullptr; }
}
void* operator new(std::size_t n, std::align_val_t al) { return CountedNewAligned(n, al); }
void* operator new[](std::size_t n, std::align_val_t al) { return CountedNewAligned(n, al); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }

namespace {

using ale::Mat3x32;
using ale::Mat96;
using ale::Vec96;
using ale_test::MaxAbs;
using ale_test::RelDiff;

const ale::Material kSteel{210e9, 0.3, 7850.0};

std::unique_ptr<Mat96> NewMat96() { return std::make_unique<Mat96>(Mat96::Zero()); }

ale::SolidElement MakeElement(double a, double b, int quadrature, double damping = 0.0,
                              const ale::Material& m = kSteel) {
  ale::ElementOptions o;
  o.quadrature = quadrature;
  o.elastic_path = ale::ElasticPath::kQuadrature;
  o.stiffness_damping = damping;
  return ale::SolidElement(a, b, m, o);
}

// Peer state: unit cube, slopes = identity; node B (index 1) position z += 0.001 if `disp`.
Mat3x32 PeerState(bool disp) {
  Mat3x32 e = ale_test::BoxNodalVectors(1, 1, 1);
  if (disp) e(2, 4 * 1) = 0.001;
  return e;
}
Mat3x32 PeerVelocity(bool vel) {
  Mat3x32 v = Mat3x32::Zero();
  if (vel) v(2, 4 * 1) = 0.001;
  return v;
}

Vec96 Flat(const Mat3x32& e) { return Eigen::Map<const Vec96>(e.data()); }
Mat3x32 Unflat(const Vec96& v) { return Eigen::Map<const Mat3x32>(v.data()); }

void Report(const std::string& what, double value) {
  std::cout << "[peer] " << std::left << std::setw(58) << what << " max rel diff = " << std::scientific
            << std::setprecision(3) << value << std::defaultfloat << "\n";
  ::testing::Test::RecordProperty(what, std::to_string(value));
}

// Deformed non-cubic state used by the consistency tests.
constexpr double kA = 0.7, kB = 0.3, kC = 1.3;
Mat3x32 RandomState(double amp, unsigned seed) {
  std::mt19937 rng(seed);
  Mat3x32 e = ale_test::BoxNodalVectors(kA, kB, kC);
  ale_test::Perturb(&e, amp, kC, &rng);
  return e;
}

// Independent strain energy: own Gauss rule, deformation gradient from EvaluateShape.
double IndependentEnergy(double a, double b, double c, const ale::Material& m, const Mat3x32& e, int n) {
  const ale_test::Rule g = ale_test::IndependentGauss(n);
  double U = 0.0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const auto sh = ale::EvaluateShape(a, b, 0.0, c, a * (1 + g.x[i]) / 2, b * (1 + g.x[j]) / 2,
                                           c * (1 + g.x[k]) / 2);
        const ale::Mat3 F = e * sh.D;
        U += g.w[i] * g.w[j] * g.w[k] * a * b * c / 8 * ale_test::SvkDensity(F, m.Lambda(), m.Mu());
      }
  return U;
}

}  // namespace

// =============================================================================================
// Peer data
// =============================================================================================

TEST(PeerChrono3843, CompactMassMatchesPeer) {
  const auto el = MakeElement(1, 1, 4);
  const auto t = el.MakeFixedLength(1.0);
  const Eigen::MatrixXd ref = ale_test::ReadMatrix("UT_ANCFBrick_3843_MassMatrix.txt", 32, 32);
  const Eigen::MatrixXd Mc = t->compact_mass();
  const double d = RelDiff(Mc, ref);
  Report("compact mass vs MassMatrix.txt", d);
  EXPECT_LT(d, 1e-12);
  EXPECT_NEAR(Mc(0, 0), 394.784391534388, 1e-9);
  EXPECT_NEAR(Mc(0, 1), 50.0489417989414, 1e-9);
  EXPECT_NEAR(Mc(1, 1), 8.30687830687825, 1e-9);
}

TEST(PeerChrono3843, GravityMatchesPeer) {
  const auto el = MakeElement(1, 1, 4);
  const auto t = el.MakeFixedLength(1.0);
  const ale::Vec3 g(0, 0, -9.80665);
  Vec96 Q;
  for (int A = 0; A < 32; ++A)
    for (int i = 0; i < 3; ++i) Q(3 * A + i) = g(i) * t->mass_moment()(A);
  const Eigen::MatrixXd ref = ale_test::ReadMatrix("UT_ANCFBrick_3843_Grav.txt", 96, 1);
  const double d = RelDiff(Q, ref);
  Report("gravity g (x) mass_moment vs Grav.txt", d);
  EXPECT_LT(d, 1e-12);
  EXPECT_NEAR(Q(2), -9622.77531249993, 1e-8);
}

// The peer's forces/tangents agree with EXACT integration (7 Gauss points per direction, or
// the invariant path) to ~1e-14, not with 4x4x4 Gauss as its README says: with 4 points the
// O(u²) part of the force differs by ~1e-6 relative (see QuadratureFourDiffersByIntegrationError).
struct PeerConfig {
  const char* name;
  ale::ElasticPath path;
  int quadrature;
};
class PeerElastic : public ::testing::TestWithParam<PeerConfig> {
 protected:
  ale::SolidElement Element(double damping = 0.0) const {
    ale::ElementOptions o;
    o.quadrature = GetParam().quadrature;
    o.elastic_path = GetParam().path;
    o.stiffness_damping = damping;
    return ale::SolidElement(1, 1, kSteel, o);
  }
  std::string Tag(const std::string& s) const { return std::string(GetParam().name) + ": " + s; }
};

TEST_P(PeerElastic, InternalForceSmallDisplacementMatchesPeer) {
  const auto el = Element();
  const auto t = el.MakeFixedLength(1.0);
  Vec96 f;
  el.CalcElasticForce(*t, PeerState(true), nullptr, &f);
  const Eigen::MatrixXd ref = ale_test::ReadMatrix("UT_ANCFBrick_3843_IntFrcSmallDispNoVel.txt", 96, 1);
  const double d = RelDiff(Eigen::MatrixXd(-f), ref);  // peer Fi = −F^e
  Report(Tag("-F^e vs IntFrcSmallDispNoVel.txt"), d);
  EXPECT_LT(d, 1e-12);
}

TEST_P(PeerElastic, TangentUndeformedMatchesPeer) {
  const auto el = Element();
  const auto t = el.MakeFixedLength(1.0);
  Vec96 f;
  auto K = NewMat96();
  el.CalcElasticForceAndTangent(*t, PeerState(false), nullptr, &f, K.get());
  const Eigen::MatrixXd ref = ale_test::ReadMatrix("UT_ANCFBrick_3843_JacNoDispNoVelNoDamping.txt", 96, 96);
  const double d = RelDiff(Eigen::MatrixXd(*K), ref);
  Report(Tag("K vs JacNoDispNoVelNoDamping.txt"), d);
  EXPECT_LT(d, 1e-12);
  EXPECT_NEAR((*K)(0, 0) / 7.075961538e10, 1.0, 1e-9);
  EXPECT_LT(MaxAbs(f), 1e-12 * MaxAbs(*K));  // undeformed: no force
}

TEST_P(PeerElastic, TangentSmallDisplacementMatchesPeer) {
  const auto el = Element();
  const auto t = el.MakeFixedLength(1.0);
  Vec96 f;
  auto K = NewMat96();
  el.CalcElasticForceAndTangent(*t, PeerState(true), nullptr, &f, K.get());
  const Eigen::MatrixXd ref = ale_test::ReadMatrix("UT_ANCFBrick_3843_JacSmallDispNoVelNoDamping.txt", 96, 96);
  const double d = RelDiff(Eigen::MatrixXd(*K), ref);
  Report(Tag("K vs JacSmallDispNoVelNoDamping.txt"), d);
  EXPECT_LT(d, 1e-12);
}

TEST_P(PeerElastic, DampedForceSmallVelocityMatchesPeer) {
  const auto el = Element(0.01);
  const auto t = el.MakeFixedLength(1.0);
  const Mat3x32 v = PeerVelocity(true);
  Vec96 f;
  el.CalcElasticForce(*t, PeerState(false), &v, &f);
  const Eigen::MatrixXd ref = ale_test::ReadMatrix("UT_ANCFBrick_3843_IntFrcNoDispSmallVel.txt", 96, 1);
  const double d = RelDiff(Eigen::MatrixXd(-f), ref);
  Report(Tag("-F^e (damped) vs IntFrcNoDispSmallVel.txt"), d);
  // Only the viscous stress βCĖ (~β E |ė|, i.e. 1e-5 E here) is non-zero; the round-off of the
  // elastic strain ½(FᵀF − I) at F ≈ I (~1e-16 E) is ~1e-11 of it in a quadrature kernel.
  EXPECT_LT(d, 1e-10);
}

TEST_P(PeerElastic, DampedKAndRMatchPeer) {
  const std::tuple<const char*, bool, bool> files[] = {
      {"UT_ANCFBrick_3843_JacNoDispNoVelWithDamping.txt", false, false},
      {"UT_ANCFBrick_3843_JacSmallDispNoVelWithDamping.txt", true, false},
      {"UT_ANCFBrick_3843_JacNoDispSmallVelWithDamping.txt", false, true}};
  const auto el = Element(0.01);
  const auto t = el.MakeFixedLength(1.0);
  for (const auto& [file, disp, vel] : files) {
    const Mat3x32 v = PeerVelocity(vel);
    Vec96 f;
    auto K = NewMat96();
    auto R = NewMat96();
    el.CalcElasticForceAndTangent(*t, PeerState(disp), &v, &f, K.get(), R.get());
    const Eigen::MatrixXd ref = ale_test::ReadMatrix(file, 192, 96);
    const double dK = RelDiff(Eigen::MatrixXd(*K), Eigen::MatrixXd(ref.topRows(96)));
    const double dR = RelDiff(Eigen::MatrixXd(*R), Eigen::MatrixXd(ref.bottomRows(96)));
    Report(Tag(std::string("K vs ") + file), dK);
    Report(Tag(std::string("R vs ") + file), dR);
    EXPECT_LT(dK, 1e-12) << file;
    EXPECT_LT(dR, 1e-12) << file;
  }
}

INSTANTIATE_TEST_SUITE_P(Exact, PeerElastic,
                         ::testing::Values(PeerConfig{"quadrature 7", ale::ElasticPath::kQuadrature, 7},
                                           PeerConfig{"invariant", ale::ElasticPath::kInvariant, 4}),
                         [](const ::testing::TestParamInfo<PeerConfig>& i) {
                           return i.param.path == ale::ElasticPath::kInvariant ? std::string("Invariant")
                                                                               : std::string("Quadrature7");
                         });

TEST(PeerChrono3843, QuadratureFourDiffersByIntegrationError) {
  // informational: the peer data are exactly integrated; 4x4x4 Gauss is exact only for the
  // linear (undeformed-state) tangent. Report the gap and bound it loosely.
  const auto el = MakeElement(1, 1, 4);
  const auto t = el.MakeFixedLength(1.0);
  Vec96 f;
  auto K0 = NewMat96();
  auto K = NewMat96();
  el.CalcElasticForceAndTangent(*t, PeerState(false), nullptr, &f, K0.get());
  el.CalcElasticForceAndTangent(*t, PeerState(true), nullptr, &f, K.get());
  const double dK0 =
      RelDiff(Eigen::MatrixXd(*K0), ale_test::ReadMatrix("UT_ANCFBrick_3843_JacNoDispNoVelNoDamping.txt", 96, 96));
  const double dF =
      RelDiff(Eigen::MatrixXd(-f), ale_test::ReadMatrix("UT_ANCFBrick_3843_IntFrcSmallDispNoVel.txt", 96, 1));
  const double dK =
      RelDiff(Eigen::MatrixXd(*K), ale_test::ReadMatrix("UT_ANCFBrick_3843_JacSmallDispNoVelNoDamping.txt", 96, 96));
  Report("quadrature 4: K undeformed vs peer", dK0);
  Report("quadrature 4: -F^e small disp vs peer", dF);
  Report("quadrature 4: K small disp vs peer", dK);
  EXPECT_LT(dK0, 1e-12);  // undeformed tangent integrand has degree 6: exact with 4 points
  EXPECT_LT(dF, 1e-5);
  EXPECT_LT(dK, 1e-5);
}

// =============================================================================================
// Rigid motion
// =============================================================================================

TEST(ElasticForce, ZeroStrainAndForceUnderLargeRigidMotion) {
  std::mt19937 rng(2024);
  const auto el = MakeElement(kA, kB, 4);
  const auto t = el.MakeFixedLength(kC);
  for (int trial = 0; trial < 3; ++trial) {
    const ale::Mat3 R = ale_test::RandomRotation(&rng);
    std::uniform_real_distribution<double> u(-10, 10);
    const ale::Vec3 d(u(rng), u(rng), u(rng));
    const Mat3x32 e = ale_test::AffineNodalVectors(kA, kB, kC, 0.0, d, R);
    for (double xi : {-1.0, -0.3, 0.5, 1.0})
      for (double eta : {-0.7, 0.2, 1.0})
        for (double zeta : {-1.0, 0.1, 0.9}) {
          const auto eps = el.CalcGreenStrain(kC, e, xi, eta, zeta);
          EXPECT_LT(eps.cwiseAbs().maxCoeff(), 1e-13) << "at " << xi << "," << eta << "," << zeta;
        }
    Vec96 f;
    el.CalcElasticForce(*t, e, nullptr, &f);
    const double scale = kSteel.E * kB * kC;  // stress x largest face area
    EXPECT_LT(MaxAbs(f), 1e-12 * scale) << "max |F^e| = " << MaxAbs(f);
    EXPECT_LT(std::abs(el.CalcStrainEnergy(*t, e)), 1e-20 * kSteel.E * kA * kB * kC);
  }
}

// =============================================================================================
// Consistency: energy -> force -> tangent
// =============================================================================================

TEST(StrainEnergy, MatchesIndependentQuadrature) {
  const Mat3x32 e = RandomState(0.05, 1);
  for (int n : {4, 7}) {
    const auto el = MakeElement(kA, kB, n);
    const auto t = el.MakeFixedLength(kC);
    const double U = el.CalcStrainEnergy(*t, e);
    const double Uref = IndependentEnergy(kA, kB, kC, kSteel, e, n);
    EXPECT_NEAR(U / Uref, 1.0, 1e-12) << "quadrature " << n;
  }
}

TEST(ElasticForce, IsGradientOfStrainEnergy) {
  const auto el = MakeElement(kA, kB, 4);
  const auto t = el.MakeFixedLength(kC);
  const Mat3x32 e = RandomState(0.05, 2);
  Vec96 f;
  el.CalcElasticForce(*t, e, nullptr, &f);
  const Vec96 q = Flat(e);
  Vec96 fd;
  for (int j = 0; j < 96; ++j) {
    const double h = 1e-6 * ((j / 3) % 4 == 0 ? kC : 1.0);
    Vec96 qp = q, qm = q;
    qp(j) += h;
    qm(j) -= h;
    fd(j) = (el.CalcStrainEnergy(*t, Unflat(qp)) - el.CalcStrainEnergy(*t, Unflat(qm))) / (2 * h);
  }
  const double d = RelDiff(f, fd);
  std::cout << "[fd] F^e vs dU/dq: max rel diff " << d << "\n";
  EXPECT_LT(d, 1e-6);
}

TEST(ElasticTangent, EqualsFiniteDifferenceJacobianOfForce) {
  const auto el = MakeElement(kA, kB, 4);
  const auto t = el.MakeFixedLength(kC);
  const Mat3x32 e = RandomState(0.05, 3);
  Vec96 f;
  auto K = NewMat96();
  el.CalcElasticForceAndTangent(*t, e, nullptr, &f, K.get());
  Vec96 f2;
  el.CalcElasticForce(*t, e, nullptr, &f2);
  EXPECT_LT(RelDiff(f, f2), 1e-13) << "force of CalcElasticForceAndTangent != CalcElasticForce";
  auto fd = NewMat96();
  const Vec96 q = Flat(e);
  for (int j = 0; j < 96; ++j) {
    const double h = 1e-6 * ((j / 3) % 4 == 0 ? kC : 1.0);
    Vec96 qp = q, qm = q, fp, fm;
    qp(j) += h;
    qm(j) -= h;
    el.CalcElasticForce(*t, Unflat(qp), nullptr, &fp);
    el.CalcElasticForce(*t, Unflat(qm), nullptr, &fm);
    fd->col(j) = (fp - fm) / (2 * h);
  }
  const double d = RelDiff(*K, *fd);
  std::cout << "[fd] K vs FD Jacobian of F^e: max rel diff " << d << "\n";
  EXPECT_LT(d, 1e-6);
}

TEST(ElasticTangent, IsSymmetricWithoutDamping) {
  const auto el = MakeElement(kA, kB, 4);
  const auto t = el.MakeFixedLength(kC);
  Vec96 f;
  auto K = NewMat96();
  el.CalcElasticForceAndTangent(*t, RandomState(0.05, 4), nullptr, &f, K.get());
  EXPECT_LT(MaxAbs(Mat96(*K - K->transpose())), 1e-12 * MaxAbs(*K));
}

TEST(DampedElasticForce, TangentsEqualFiniteDifferenceJacobians) {
  const double beta = 0.01;
  const auto el = MakeElement(kA, kB, 4, beta);
  const auto t = el.MakeFixedLength(kC);
  const Mat3x32 e = RandomState(0.05, 5);
  std::mt19937 rng(55);
  std::uniform_real_distribution<double> u(-1, 1);
  Mat3x32 v;
  for (int A = 0; A < 32; ++A)
    for (int i = 0; i < 3; ++i) v(i, A) = u(rng) * (A % 4 == 0 ? 0.5 : 0.3);
  Vec96 f;
  auto K = NewMat96();
  auto R = NewMat96();
  el.CalcElasticForceAndTangent(*t, e, &v, &f, K.get(), R.get());
  // damping adds β C Ė: compare with the undamped force
  Vec96 f0;
  el.CalcElasticForce(*t, e, nullptr, &f0);
  EXPECT_GT(RelDiff(f, f0), 1e-6) << "damping has no effect";
  auto fdK = NewMat96();
  auto fdR = NewMat96();
  const Vec96 q = Flat(e), qd = Flat(v);
  for (int j = 0; j < 96; ++j) {
    const double h = 1e-6 * ((j / 3) % 4 == 0 ? kC : 1.0);
    Vec96 qp = q, qm = q, fp, fm;
    qp(j) += h;
    qm(j) -= h;
    const Mat3x32 ep = Unflat(qp), em = Unflat(qm);
    el.CalcElasticForce(*t, ep, &v, &fp);
    el.CalcElasticForce(*t, em, &v, &fm);
    fdK->col(j) = (fp - fm) / (2 * h);
    Vec96 vp = qd, vm = qd;
    vp(j) += h;
    vm(j) -= h;
    const Mat3x32 Vp = Unflat(vp), Vm = Unflat(vm);
    el.CalcElasticForce(*t, e, &Vp, &fp);
    el.CalcElasticForce(*t, e, &Vm, &fm);
    fdR->col(j) = (fp - fm) / (2 * h);
  }
  const double dK = RelDiff(*K, *fdK), dR = RelDiff(*R, *fdR);
  std::cout << "[fd] damped K vs FD: " << dK << ", R vs FD: " << dR << "\n";
  EXPECT_LT(dK, 1e-6);
  EXPECT_LT(dR, 1e-6);
  EXPECT_LT(MaxAbs(Mat96(*R - R->transpose())), 1e-12 * MaxAbs(*R)) << "R should be symmetric";
}

// =============================================================================================
// Compact mass
// =============================================================================================

TEST(CompactMass, IsSymmetricPositiveDefinite) {
  const auto el = MakeElement(kA, kB, 4);
  const auto t = el.MakeFixedLength(kC);
  const Eigen::MatrixXd Mc = t->compact_mass();
  // M00 += w S Sᵀ rounds (w S_i) S_j and (w S_j) S_i differently: symmetric to the round-off of
  // a 64-term sum, not bit for bit (measured 0.3 ε with AVX2, 0.6 ε with SSE2).
  EXPECT_LT(MaxAbs(Eigen::MatrixXd(Mc - Mc.transpose())), 64 * std::numeric_limits<double>::epsilon() * MaxAbs(Mc));
  Eigen::MatrixXd M96 = Eigen::MatrixXd::Zero(96, 96);
  for (int A = 0; A < 32; ++A)
    for (int B = 0; B < 32; ++B)
      for (int i = 0; i < 3; ++i) M96(3 * A + i, 3 * B + i) = Mc(A, B);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(M96);
  const double lmin = es.eigenvalues().minCoeff(), lmax = es.eigenvalues().maxCoeff();
  std::cout << "[mass] 96x96 eigenvalues in [" << lmin << ", " << lmax << "], condition " << lmax / lmin << "\n";
  EXPECT_GT(lmin, 0.0);
  EXPECT_GT(lmin, 1e-12 * lmax);
}

TEST(CompactMass, PositionBlockSumsToTotalMass) {
  const auto el = MakeElement(kA, kB, 4);
  const auto t = el.MakeFixedLength(kC);
  double s = 0.0, m0 = 0.0;
  for (int i = 0; i < 8; ++i) {
    m0 += t->mass_moment()(4 * i);
    for (int j = 0; j < 8; ++j) s += t->compact_mass()(4 * i, 4 * j);
  }
  const double m = kSteel.rho * kA * kB * kC;
  EXPECT_NEAR(s / m, 1.0, 1e-13);
  EXPECT_NEAR(m0 / m, 1.0, 1e-13);
}

TEST(CompactMass, MassMomentGivesBoxCentroid) {
  const auto el = MakeElement(kA, kB, 4);
  const auto t = el.MakeFixedLength(kC);
  const Mat3x32 e = ale_test::BoxNodalVectors(kA, kB, kC);
  const ale::Vec3 xc = e * t->mass_moment() / (kSteel.rho * kA * kB * kC);
  EXPECT_LT((xc - ale::Vec3(kA / 2, kB / 2, kC / 2)).norm(), 1e-14);
  // and for a rotated/translated box: centroid moves rigidly
  std::mt19937 rng(9);
  const ale::Mat3 R = ale_test::RandomRotation(&rng);
  const ale::Vec3 d(1, -2, 3);
  const Mat3x32 e2 = ale_test::AffineNodalVectors(kA, kB, kC, 0.0, d, R);
  const ale::Vec3 xc2 = e2 * t->mass_moment() / (kSteel.rho * kA * kB * kC);
  EXPECT_LT((xc2 - (d + R * ale::Vec3(kA / 2, kB / 2, kC / 2))).norm(), 1e-13);
}

TEST(CompactMass, MatchesIndependentQuadratureOfShapeProducts) {
  const auto el = MakeElement(kA, kB, 4);
  const auto t = el.MakeFixedLength(kC);
  const ale_test::Rule g = ale_test::IndependentGauss(4);
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(32, 32);
  Eigen::VectorXd m0 = Eigen::VectorXd::Zero(32);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) {
        const auto sh = ale::EvaluateShape(kA, kB, 0.0, kC, kA * (1 + g.x[i]) / 2, kB * (1 + g.x[j]) / 2,
                                           kC * (1 + g.x[k]) / 2);
        const double w = g.w[i] * g.w[j] * g.w[k] * kA * kB * kC / 8 * kSteel.rho;
        M += w * sh.S * sh.S.transpose();
        m0 += w * sh.S;
      }
  // the reference weights (Golub–Welsch, Eigen's eigensolver) carry ~2.5 ε themselves: measured
  // 2.4e-15; the bound of the ALE twin (test_element_ale.cpp)
  EXPECT_LT(RelDiff(Eigen::MatrixXd(t->compact_mass()), M), 1e-13);
  EXPECT_LT(RelDiff(Eigen::VectorXd(t->mass_moment()), m0), 1e-13);
}

// =============================================================================================
// Uniform stretch (analytic)
// =============================================================================================

TEST(UniformStretch, GivesAnalyticStrainEnergyAndTraction) {
  const double lx = 1.1, ly = 0.95, lz = 1.2;
  const auto el = MakeElement(kA, kB, 4);
  const auto t = el.MakeFixedLength(kC);
  const ale::Mat3 G = ale::Vec3(lx, ly, lz).asDiagonal();
  const Mat3x32 e = ale_test::AffineNodalVectors(kA, kB, kC, 0.0, ale::Vec3::Zero(), G);
  const ale::Vec3 Ed(0.5 * (lx * lx - 1), 0.5 * (ly * ly - 1), 0.5 * (lz * lz - 1));
  for (double xi : {-1.0, 0.3, 1.0})
    for (double eta : {-0.5, 1.0})
      for (double zeta : {-1.0, 0.0, 0.77}) {
        const auto eps = el.CalcGreenStrain(kC, e, xi, eta, zeta);
        // F = e D is a 32-term sum with cancellation: round-off ~1e-15 (measured 1.9e-15 AVX2,
        // 2.1e-15 SSE2); a wrong strain is off by >= 1e-6
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(eps(k), Ed(k), 1e-13);
        for (int k = 3; k < 6; ++k) EXPECT_NEAR(eps(k), 0.0, 1e-13);
      }
  const double lam = kSteel.Lambda(), mu = kSteel.Mu(), V = kA * kB * kC;
  const double tr = Ed.sum();
  const double Uref = V * (0.5 * lam * tr * tr + mu * Ed.squaredNorm());
  EXPECT_NEAR(el.CalcStrainEnergy(*t, e) / Uref, 1.0, 1e-13);

  // second Piola–Kirchhoff S = λ tr(E) I + 2μE; first PK P = F S (diagonal).
  const ale::Vec3 S = lam * tr * ale::Vec3::Ones() + 2 * mu * Ed;
  const ale::Vec3 P(lx * S(0), ly * S(1), lz * S(2));
  const ale::Vec3 area(kB * kC, kA * kC, kA * kB);
  Vec96 f;
  el.CalcElasticForce(*t, e, nullptr, &f);
  const auto& s = ale_test::NodeSigns();
  for (int dir = 0; dir < 3; ++dir) {
    for (double side : {-1.0, 1.0}) {
      ale::Vec3 sum = ale::Vec3::Zero();
      for (int i = 0; i < 8; ++i)
        if (s[i][dir] == side) sum += f.segment<3>(3 * (4 * i));
      ale::Vec3 ref = ale::Vec3::Zero();
      ref(dir) = side * P(dir) * area(dir);  // traction P·n integrated over the face
      EXPECT_LT((sum - ref).norm(), 1e-12 * std::abs(P(dir) * area(dir)))
          << "face " << dir << (side > 0 ? "+" : "-") << ": " << sum.transpose() << " vs " << ref.transpose();
    }
  }
}

// =============================================================================================
// Quadrature convergence
// =============================================================================================

TEST(ElasticQuadrature, SevenPointsPerDirectionAreExact) {
  const Mat3x32 e = RandomState(0.3, 6);  // strongly deformed
  std::vector<Vec96> f(11);
  std::vector<double> U(11);
  std::vector<std::unique_ptr<Mat96>> K(11);
  for (int n = 4; n <= 10; ++n) {
    const auto el = MakeElement(kA, kB, n);
    const auto t = el.MakeFixedLength(kC);
    K[n] = NewMat96();
    el.CalcElasticForceAndTangent(*t, e, nullptr, &f[n], K[n].get());
    U[n] = el.CalcStrainEnergy(*t, e);
  }
  for (int n = 4; n <= 9; ++n) {
    std::cout << "[quadrature] order " << n << " vs 10: force " << RelDiff(f[n], f[10]) << ", tangent "
              << RelDiff(*K[n], *K[10]) << ", energy " << std::abs(U[n] / U[10] - 1) << "\n";
  }
  for (int n = 7; n <= 9; ++n) {
    EXPECT_LT(RelDiff(f[n], f[10]), 1e-12) << "order " << n;
    EXPECT_LT(RelDiff(*K[n], *K[10]), 1e-12) << "order " << n;
    EXPECT_NEAR(U[n] / U[10], 1.0, 1e-12) << "order " << n;
  }
  // degree counting: integrand degree 12 per direction -> 6 points are not exact
  EXPECT_GT(RelDiff(f[6], f[10]), 1e-10);
  EXPECT_GT(RelDiff(f[5], f[10]), 1e-10);
}

// =============================================================================================
// No heap allocation in the kernels
// =============================================================================================

TEST(ElementKernels, DoNotAllocateOnTheHeap) {
  struct Cfg {
    ale::ElasticPath path;
    int quadrature;
  };
  const Cfg cfgs[] = {{ale::ElasticPath::kQuadrature, 4},
                      {ale::ElasticPath::kQuadrature, 5},
                      {ale::ElasticPath::kQuadrature, 7},
                      {ale::ElasticPath::kInvariant, 4}};
  for (const Cfg& cfg : cfgs) {
   for (ale::Locking locking : {ale::Locking::kNone, ale::Locking::kDecoupled}) {
    for (double beta : {0.0, 0.01}) {
      ale::ElementOptions o;
      o.quadrature = cfg.quadrature;
      o.elastic_path = cfg.path;
      o.stiffness_damping = beta;
      o.locking = locking;
      const ale::SolidElement el(kA, kB, kSteel, o);
      const auto t = el.MakeFixedLength(kC);
      const Mat3x32 e = RandomState(0.05, 7);
      const Mat3x32 v = 0.1 * RandomState(0.05, 8);
      auto f = std::make_unique<Vec96>();
      auto K = NewMat96();
      auto R = NewMat96();
      const Mat3x32* vp = beta > 0 ? &v : nullptr;
      // warm-up
      el.CalcElasticForce(*t, e, vp, f.get());
      el.CalcElasticForceAndTangent(*t, e, vp, f.get(), K.get(), R.get());
      g_new_calls = 0;
      g_malloc_calls = 0;
      g_counting = true;
      el.CalcElasticForce(*t, e, vp, f.get());
      const long new_force = g_new_calls.load(), malloc_force = g_malloc_calls.load();
      el.CalcElasticForceAndTangent(*t, e, vp, f.get(), K.get(), R.get());
      g_counting = false;
      const long new_tan = g_new_calls.load() - new_force, malloc_tan = g_malloc_calls.load() - malloc_force;
      const std::string ctx = std::string(cfg.path == ale::ElasticPath::kInvariant ? "invariant" : "quadrature ") +
                              (cfg.path == ale::ElasticPath::kInvariant ? "" : std::to_string(cfg.quadrature)) +
                              ", beta " + std::to_string(beta) +
                              (locking == ale::Locking::kDecoupled ? ", locking decoupled" : "");
      std::cout << "[alloc] " << ctx << ": force new/malloc " << new_force << "/" << malloc_force
                << ", tangent new/malloc " << new_tan << "/" << malloc_tan << "\n";
      EXPECT_EQ(new_force, 0) << "operator new calls in CalcElasticForce, " << ctx;
      EXPECT_EQ(malloc_force, 0) << "malloc calls in CalcElasticForce, " << ctx;
      EXPECT_EQ(new_tan, 0) << "operator new calls in CalcElasticForceAndTangent, " << ctx;
      EXPECT_EQ(malloc_tan, 0) << "malloc calls in CalcElasticForceAndTangent, " << ctx;
    }
   }
  }
}

// The kernels instantiated with the register tiles of an AVX-512 build (8 lanes, 32 registers;
// the struct form simd::Packed<8> on narrower ISAs) give the results of the build's own tiles:
// this is how an AVX2 machine checks AVX-512's tile logic (padding, remainders, chunking, slabs).
// Relative tolerance, not bit equality: the vectorisation changes the summation order.
TEST(ElementKernels, Avx512TileShapesMatchNativeShapes) {
  using ale::detail::KernelAccess;
  using ale::detail::KernelShape;
  struct Cfg {
    ale::ElasticPath path;
    int quadrature;
  };
  const Cfg cfgs[] = {{ale::ElasticPath::kQuadrature, 2}, {ale::ElasticPath::kQuadrature, 3},
                      {ale::ElasticPath::kQuadrature, 4}, {ale::ElasticPath::kQuadrature, 5},
                      {ale::ElasticPath::kQuadrature, 7}, {ale::ElasticPath::kInvariant, 4}};
  const Mat3x32 e = RandomState(0.1, 11);
  const Mat3x32 v = 0.1 * RandomState(0.05, 12);
  const Mat3x32 de = 0.01 * RandomState(0.05, 13);
  for (const Cfg& cfg : cfgs) {
   for (ale::Locking locking : {ale::Locking::kNone, ale::Locking::kDecoupled}) {
    for (double beta : {0.0, 0.01}) {
      for (const Mat3x32* dep : {static_cast<const Mat3x32*>(nullptr), static_cast<const Mat3x32*>(&de)}) {
        ale::ElementOptions o;
        o.quadrature = cfg.quadrature;
        o.elastic_path = cfg.path;
        o.stiffness_damping = beta;
        o.locking = locking;
        const ale::SolidElement el(kA, kB, kSteel, o);
        const auto t = el.MakeFixedLength(kC);
        const Mat3x32* vp = beta > 0 ? &v : nullptr;
        const std::string path = cfg.path == ale::ElasticPath::kInvariant
                                     ? std::string("invariant")
                                     : "quadrature " + std::to_string(cfg.quadrature);
        const std::string ctx = path + ", beta " + std::to_string(beta) + (dep ? ", mixed stress" : "") +
                                (locking == ale::Locking::kDecoupled ? ", locking decoupled" : "");
        Vec96 f1, f2, f3, f4;
        KernelAccess::ElasticForce(el, *t, e, vp, &f1, KernelShape::kNative);
        KernelAccess::ElasticForce(el, *t, e, vp, &f2, KernelShape::kAvx512);
        EXPECT_LT(RelDiff(f2, f1), 1e-13) << ctx;
        auto K1 = NewMat96(), K2 = NewMat96(), R1 = NewMat96(), R2 = NewMat96();
        KernelAccess::ElasticForceAndTangent(el, *t, e, vp, &f3, K1.get(), R1.get(), dep, KernelShape::kNative);
        KernelAccess::ElasticForceAndTangent(el, *t, e, vp, &f4, K2.get(), R2.get(), dep, KernelShape::kAvx512);
        EXPECT_LT(RelDiff(f4, f3), 1e-13) << ctx;
        EXPECT_LT(RelDiff(*K2, *K1), 1e-13) << ctx;
        if (beta > 0) {
          EXPECT_GT(MaxAbs(*R1), 0.0) << ctx;
          EXPECT_LT(RelDiff(*R2, *R1), 1e-13) << ctx;
        }
        // and the native kernel is the public one
        Vec96 f5;
        auto K5 = NewMat96();
        el.CalcElasticForceAndTangent(*t, e, vp, &f5, K5.get(), nullptr, dep);
        EXPECT_EQ(RelDiff(*K5, *K1), 0.0) << ctx;
      }
    }
   }
  }
}

TEST(ElementKernels, AllocationCounterWorks) {
  // sanity check of the instrumentation itself
  static double* volatile p_sink;
  static void* volatile m_sink;
  g_new_calls = 0;
  g_malloc_calls = 0;
  g_counting = true;
  p_sink = new double[100];
  m_sink = std::malloc(64);
  Eigen::MatrixXd X(50, 50);
  g_counting = false;
  delete[] p_sink;
  std::free(m_sink);
  EXPECT_GE(g_new_calls.load(), 1);
  EXPECT_GE(g_malloc_calls.load(), 2);
  EXPECT_EQ(X.rows(), 50);
}
