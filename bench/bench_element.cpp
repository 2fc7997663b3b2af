// Per-element cost of the 8-node ALE–ANCF solid element kernels (one thread).
//
// Element a = 0.2, b = 0.1, c = 0.5 (x, y, h), steel-like material E = 2e11, ν = 0.3, ρ = 7800, in
// a deformed random state (undeformed box nodal vectors + a fixed-seed uniform perturbation of 5 %
// of the largest side on the positions and 0.05 on the slopes). Run through
// bench/run_element_bench.sh (5 repetitions, median aggregates, JSON -> docs/benchmarks/).
//
// Counters of every benchmark:
//   flop    analytic floating-point operation count of one call (derived from the code, see the
//           comment next to each flop function; a multiply-add is 2 flops, a dense m x k times
//           k x n product is counted 2mkn, a symmetric/triangular one only for the stored half);
//   FLOP/s  flop x iterations / CPU time (benchmark::Counter::kIsRate).
// The counts describe the algorithm as written in plugin/src/element_elastic.cpp,
// element.cpp, element_ale.cpp and invariant_elastic.cpp; update them when the kernels change.
//
// The TangentPart benchmarks are a stage-by-stage replica of the quadrature tangent kernel of
// plugin/src/element_elastic.cpp before its rewrite (Eigen expressions on the same tables), timing
// each stage alone on warm data: the Eigen baseline of the register-tiled kernel. This file is
// compiled with the plugin's -march=native (bench/CMakeLists.txt) so that the replica and the
// plugin use the same instruction set.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <string>

#include <Eigen/Dense>

#include "ale/element.hpp"
#include "ale/invariant_elastic.hpp"

namespace {

using ale::ElasticPath;
using ale::Mat3;
using ale::Mat3x32;
using ale::Mat96;
using ale::Mat98;
using ale::Vec96;
using ale::Vec98;

constexpr double kA = 0.2, kB = 0.1, kC = 0.5;
constexpr double kBeta = 0.01;  // Kelvin–Voigt damping time [s]
const ale::Material kSteel{2.0e11, 0.3, 7800.0};

ale::SolidElement MakeElement(ElasticPath path, int n, double beta = 0.0, ale::Locking locking = ale::Locking::kNone) {
  ale::ElementOptions o;
  o.elastic_path = path;
  o.quadrature = n;
  o.stiffness_damping = beta;
  o.locking = locking;
  return ale::SolidElement(kA, kB, kSteel, o);
}

// Node order (ξ,η,ζ): (−,−,−) (+,−,−) (+,+,−) (−,+,−) (−,−,+) (+,−,+) (+,+,+) (−,+,+).
constexpr double kSign[8][3] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1},
                                {-1, -1, 1},  {1, -1, 1},  {1, 1, 1},  {-1, 1, 1}};

// Deformed random state: box [0,a]x[0,b]x[z0,z0+c] with identity slopes, perturbed.
Mat3x32 DeformedState(double z0 = 0.0, unsigned seed = 20240601u) {
  Mat3x32 e;
  for (int i = 0; i < 8; ++i) {
    e.col(4 * i) << kA * (1 + kSign[i][0]) / 2, kB * (1 + kSign[i][1]) / 2, z0 + kC * (1 + kSign[i][2]) / 2;
    e.col(4 * i + 1) = ale::Vec3::UnitX();
    e.col(4 * i + 2) = ale::Vec3::UnitY();
    e.col(4 * i + 3) = ale::Vec3::UnitZ();
  }
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double L = std::max({kA, kB, kC}), amp = 0.05;
  for (int A = 0; A < 32; ++A)
    for (int i = 0; i < 3; ++i) e(i, A) += (A % 4 == 0 ? amp * L : amp) * u(rng);
  return e;
}

// Random nodal velocities: positions ~ U(−0.5, 0.5) m/s, slopes ~ U(−1, 1) 1/s.
Mat3x32 RandomRate(unsigned seed = 777u) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Mat3x32 ed;
  for (int A = 0; A < 32; ++A)
    for (int i = 0; i < 3; ++i) ed(i, A) = (A % 4 == 0 ? 0.5 : 1.0) * u(rng);
  return ed;
}

// ALE state: the nodal vectors above on [h1, h2] = [0.3, 0.8] (c = 0.5), moving material
// coordinates ḣ1 = 0.7, ḣ2 = 0.9 m/s (F^a ≠ 0).
Vec98 AleState() {
  Vec98 q;
  const Mat3x32 e = DeformedState(0.3);
  q.head<96>() = Eigen::Map<const Vec96>(e.data());
  q[ale::kH1] = 0.3;
  q[ale::kH2] = 0.8;
  return q;
}
Vec98 AleRate() {
  Vec98 v;
  const Mat3x32 ed = RandomRate();
  v.head<96>() = Eigen::Map<const Vec96>(ed.data());
  v[ale::kH1] = 0.7;
  v[ale::kH2] = 0.9;
  return v;
}

void SetFlops(benchmark::State& state, double flop) {
  state.counters["flop"] = benchmark::Counter(flop);
  state.counters["FLOP/s"] = benchmark::Counter(flop * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

std::string PathLabel(ElasticPath path, int n) {
  return path == ElasticPath::kInvariant ? std::string("invariant") : "quad " + std::to_string(n);
}

// ===================================== flop counts =====================================
// np = n³ Gauss points. Per point, 3 x 3 products are 54 flops (2·27).

// Quadrature force (element_elastic.cpp, CalcElasticForce):
//   F = e D                 2·3·32·3np          =  576 np
//   per point: E = ½(FᵀF − I) 54+3+9, S = λ trE I + 2μE 16, P = (wF) S 9+54   =  145 np
//   f = P Dᵀ                2·3·3np·32          =  576 np                 → 1297 np
// Kelvin–Voigt adds Ḟ = ė D (576 np) and per point FᵀḞ 54, sym 18, stress 16, β· 9, += 9 (106 np).
double QuadForceFlops(int np, bool damped) { return np * (1297.0 + (damped ? 682.0 : 0.0)); }

// Quadrature force + tangent (CalcElasticForceAndTangent):
//   stresses + force (+ w S kept, 9)                                1306 np
//   per point: √w 1, √w F 9, G = (√wF) D_gᵀ 576, wμ 1, wμC (6 of FFᵀ) 36  623 np
//   Y_g = D_g (wS)_g          2·32·3·3                                576 np
//   Kg = Y Dᵀ, lower triangle 528 · 2·3np                            3168 np
//   T += X Xᵀ (lower of 96 x 96): 4656 · 2np                         9312 np
//   QC = Q (528 x np) · Cw (np x 6)   2·528·6                        6336 np
//   block assembly: 528 blocks · (27 λ/μ + 9 QC + 3 diag)           20592
//   → 21321 np + 20592  (np = 64: 1.39 Mflop). Symmetric products are counted for their stored
//   half; the register tiles also compute the upper part of the diagonal tiles.
// Damped (with R): damped stresses (+682 np), per point Ḟ: √wḞ 9, Ġ 576, βwμ 1, βwμ FḞᵀ 54
//   (+640 np), Td = X Xdᵀ full 2·96·96 (18432 np), QCd = Q·Cwd 2·528·9 (9504 np),
//   R blocks 528·18 = 9504, viscous assembly (528 + 496 blocks)·9·6 = 55296
//   → 50579 np + 85392.
double QuadTangentFlops(int np, bool damped) {
  return damped ? 50579.0 * np + 85392.0 : 21321.0 * np + 20592.0;
}

// Invariant path: the counts documented in the header comment of plugin/src/invariant_elastic.cpp
// (symmetry-reduced hat basis, 35,072 stored tensor entries): force ≈ 41 k multiply-adds; undamped
// tangent (incl. force) ≈ 0.39 M multiply-adds + 0.07 M adds (Walsh–Hadamard butterflies,
// scalings); damped, K and R ≈ 0.69 M multiply-adds + 2 x 0.065 M adds. Damping adds β Γ̂̇ to the
// packed strain (≈ 528 · 6 · 2 flops) and the hat transform of ė (≈ 3 k).
double InvariantForceFlops(bool damped) { return 2.0 * 41e3 + (damped ? 528.0 * 12 + 3e3 : 0.0); }
double InvariantTangentFlops(bool damped, bool with_R) {
  if (!damped) return 2.0 * 0.39e6 + 0.07e6;
  return with_R ? 2.0 * 0.69e6 + 0.13e6 : 2.0 * 0.54e6 + 0.07e6;
}

// ======================== elastic force / tangent (fixed length) ========================

void BM_ElasticForce(benchmark::State& state, ElasticPath path, int n, bool damped) {
  const auto el = MakeElement(path, n, damped ? kBeta : 0.0);
  const auto t = el.MakeFixedLength(kC);
  const Mat3x32 e = DeformedState(), ed = RandomRate();
  Vec96 f;
  for (auto _ : state) {
    el.CalcElasticForce(*t, e, damped ? &ed : nullptr, &f);
    benchmark::DoNotOptimize(f.data());
    benchmark::ClobberMemory();
  }
  SetFlops(state, path == ElasticPath::kInvariant ? InvariantForceFlops(damped) : QuadForceFlops(n * n * n, damped));
  state.SetLabel(PathLabel(path, n) + (damped ? " damped" : ""));
}

void BM_ElasticForceTangent(benchmark::State& state, ElasticPath path, int n, bool damped) {
  const auto el = MakeElement(path, n, damped ? kBeta : 0.0);
  const auto t = el.MakeFixedLength(kC);
  const Mat3x32 e = DeformedState(), ed = RandomRate();
  Vec96 f;
  auto K = std::make_unique<Mat96>(), R = std::make_unique<Mat96>();
  for (auto _ : state) {
    el.CalcElasticForceAndTangent(*t, e, damped ? &ed : nullptr, &f, K.get(), damped ? R.get() : nullptr);
    benchmark::DoNotOptimize(f.data());
    benchmark::DoNotOptimize(K->data());
    benchmark::DoNotOptimize(R->data());
    benchmark::ClobberMemory();
  }
  SetFlops(state, path == ElasticPath::kInvariant ? InvariantTangentFlops(damped, damped)
                                                  : QuadTangentFlops(n * n * n, damped));
  state.SetLabel(PathLabel(path, n) + (damped ? " damped, K and R" : ""));
}

#define ALE_ELASTIC_BENCH(fn)                                                                 \
  BENCHMARK_CAPTURE(fn, quad2, ElasticPath::kQuadrature, 2, false)->Unit(benchmark::kMicrosecond); \
  BENCHMARK_CAPTURE(fn, quad3, ElasticPath::kQuadrature, 3, false)->Unit(benchmark::kMicrosecond); \
  BENCHMARK_CAPTURE(fn, quad4, ElasticPath::kQuadrature, 4, false)->Unit(benchmark::kMicrosecond); \
  BENCHMARK_CAPTURE(fn, quad5, ElasticPath::kQuadrature, 5, false)->Unit(benchmark::kMicrosecond); \
  BENCHMARK_CAPTURE(fn, quad6, ElasticPath::kQuadrature, 6, false)->Unit(benchmark::kMicrosecond); \
  BENCHMARK_CAPTURE(fn, quad7, ElasticPath::kQuadrature, 7, false)->Unit(benchmark::kMicrosecond); \
  BENCHMARK_CAPTURE(fn, invariant, ElasticPath::kInvariant, 4, false)->Unit(benchmark::kMicrosecond); \
  BENCHMARK_CAPTURE(fn, quad4_damped, ElasticPath::kQuadrature, 4, true)->Unit(benchmark::kMicrosecond); \
  BENCHMARK_CAPTURE(fn, invariant_damped, ElasticPath::kInvariant, 4, true)->Unit(benchmark::kMicrosecond)

ALE_ELASTIC_BENCH(BM_ElasticForce);
ALE_ELASTIC_BENCH(BM_ElasticForceTangent);

// ====================== locking remedy (ElementOptions::locking, docs/locking.md) ======================
// The same kernels with Locking::kDecoupled, to be read against the plain rows above (same state,
// same element): the invariant path has one more rank update at construction and the same
// kernels; the quadrature tangent one more symmetric product over 2 np point columns.

void BM_DecoupledForce(benchmark::State& state, ElasticPath path, int n) {
  const auto el = MakeElement(path, n, 0.0, ale::Locking::kDecoupled);
  const auto t = el.MakeFixedLength(kC);
  const Mat3x32 e = DeformedState();
  Vec96 f;
  for (auto _ : state) {
    el.CalcElasticForce(*t, e, nullptr, &f);
    benchmark::DoNotOptimize(f.data());
    benchmark::ClobberMemory();
  }
  state.SetLabel(PathLabel(path, n) + " decoupled");
}
void BM_DecoupledForceTangent(benchmark::State& state, ElasticPath path, int n) {
  const auto el = MakeElement(path, n, 0.0, ale::Locking::kDecoupled);
  const auto t = el.MakeFixedLength(kC);
  const Mat3x32 e = DeformedState();
  Vec96 f;
  auto K = std::make_unique<Mat96>();
  for (auto _ : state) {
    el.CalcElasticForceAndTangent(*t, e, nullptr, &f, K.get());
    benchmark::DoNotOptimize(f.data());
    benchmark::DoNotOptimize(K->data());
    benchmark::ClobberMemory();
  }
  state.SetLabel(PathLabel(path, n) + " decoupled");
}
BENCHMARK_CAPTURE(BM_DecoupledForce, quad4, ElasticPath::kQuadrature, 4)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_DecoupledForce, quad7, ElasticPath::kQuadrature, 7)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_DecoupledForce, invariant, ElasticPath::kInvariant, 4)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_DecoupledForceTangent, quad4, ElasticPath::kQuadrature, 4)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_DecoupledForceTangent, quad7, ElasticPath::kQuadrature, 7)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_DecoupledForceTangent, invariant, ElasticPath::kInvariant, 4)->Unit(benchmark::kMicrosecond);

// ================================ tables and mass matrix ================================

// MakeFixedLength (one-off per element length): elastic tables at np points — per point the
// parent basis (≈ 1392 flops), D (≈ 256), w (4) and the 528 pair products (2640): 4292 np;
// plus the compact mass matrix on 64 points: basis + shape (1648), ρw (5), ρwS (32),
// outer product + accumulate (2048), m0 (64): 64·3797 = 243008.
// The invariant path additionally integrates the invariant tensor (InvariantElastic constructor,
// 7³ points): ≈ 45 M multiply-adds as documented in ale/invariant_elastic.hpp (90 Mflop).
double MakeFixedLengthFlops(ElasticPath path, int n) {
  const double np = n * n * n;
  double f = 4292.0 * np + 243008.0;
  if (path == ElasticPath::kInvariant) f += 2.0 * 45e6;
  return f;
}

void BM_MakeFixedLength(benchmark::State& state, ElasticPath path, int n) {
  const auto el = MakeElement(path, n);
  for (auto _ : state) {
    auto t = el.MakeFixedLength(kC);
    benchmark::DoNotOptimize(t.get());
    benchmark::ClobberMemory();
  }
  SetFlops(state, MakeFixedLengthFlops(path, n));
  state.SetLabel(PathLabel(path, n));
}
BENCHMARK_CAPTURE(BM_MakeFixedLength, quad4, ElasticPath::kQuadrature, 4)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_MakeFixedLength, quad7, ElasticPath::kQuadrature, 7)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_MakeFixedLength, invariant, ElasticPath::kInvariant, 4)->Unit(benchmark::kMillisecond);

// CalcInertiaTables (ALE, per length change; element_ale.cpp): the unit-length tables (integrated
// once per element) scaled entry by entry, value c^e u and derivative e c^(e−1) u: 3 multiplies
// for each of the 16 · 1024 + 3 · 32 entries, and 8 for the powers of c.
constexpr double kInertiaTablesFlops = 3.0 * (16 * 1024 + 3 * 32) + 8;

void BM_CalcInertiaTables(benchmark::State& state) {
  const auto el = MakeElement(ElasticPath::kQuadrature, 4);
  for (auto _ : state) {
    ale::InertiaTables t = el.CalcInertiaTables(kC);
    benchmark::DoNotOptimize(&t);
    benchmark::ClobberMemory();
  }
  SetFlops(state, kInertiaTablesFlops);
  state.SetLabel("exact (unit tables scaled), per length change");
}
BENCHMARK(BM_CalcInertiaTables)->Unit(benchmark::kMicrosecond);

// CalcMassMatrix (98 x 98): e M0[j]ᵀ 2·6144, 4 contractions Σ X_AB e_A·e_B (eᵀe 6144 + 2048);
// the rest is the setZero and the M00 ⊗ I3 scatter of 9216 entries (memory, no flops): 45056.
constexpr double kMassMatrixFlops = 2 * 6144.0 + 4 * 8192.0;

void BM_CalcMassMatrix(benchmark::State& state) {
  const auto el = MakeElement(ElasticPath::kQuadrature, 4);
  const ale::InertiaTables t = el.CalcInertiaTables(kC);
  const Vec98 q = AleState();
  auto M = std::make_unique<Mat98>();
  for (auto _ : state) {
    el.CalcMassMatrix(t, q, M.get());
    benchmark::DoNotOptimize(M->data());
    benchmark::ClobberMemory();
  }
  SetFlops(state, kMassMatrixFlops);
  state.SetLabel("98 x 98");
}
BENCHMARK(BM_CalcMassMatrix)->Unit(benchmark::kMicrosecond);

// CalcInertialForce (ḣ ≠ 0). Contract(X, u, v) = Σ (uᵀv)∘X: 8192 flops; e·Xᵀ (3x32x32): 6144.
//   F^a: combinations of M0 (3072) and M0hh (5120), 2ė Aᵀ + e Bᵀ (12480), h-rows 10 Contracts
//        (81944): 102616.
//   ∂F^a/∂q: B (5120), h-rows 2·(2·6337 + 3·7360) = 69508, F^a of the d/dc tables (102616),
//        columns (196): 177440.
//   ∂F^a/∂q̇: A (3072), h-rows 2·2·6337 (25348), ḣ columns 2·(17600 + 2·(8193 + 3·8194)) = 166300:
//        194720.
constexpr double kInertialForceFlops = 102616.0;
constexpr double kInertialJacobianFlops = 177440.0 + 194720.0;

void BM_CalcInertialForce(benchmark::State& state, bool jacobians) {
  const auto el = MakeElement(ElasticPath::kQuadrature, 4);
  const ale::InertiaTables t = el.CalcInertiaTables(kC);
  const Vec98 q = AleState(), qd = AleRate();
  Vec98 Fa;
  auto Jq = std::make_unique<Mat98>(), Jv = std::make_unique<Mat98>();
  for (auto _ : state) {
    el.CalcInertialForce(t, q, qd, &Fa, jacobians ? Jq.get() : nullptr, jacobians ? Jv.get() : nullptr);
    benchmark::DoNotOptimize(Fa.data());
    benchmark::DoNotOptimize(Jq->data());
    benchmark::DoNotOptimize(Jv->data());
    benchmark::ClobberMemory();
  }
  SetFlops(state, kInertialForceFlops + (jacobians ? kInertialJacobianFlops : 0.0));
  state.SetLabel(jacobians ? "F^a, dF^a/dq, dF^a/dqdot" : "F^a only");
}
BENCHMARK_CAPTURE(BM_CalcInertialForce, both_jacobians, true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_CalcInertialForce, force_only, false)->Unit(benchmark::kMicrosecond);

// CalcAleElasticForce (98 coordinates, quadrature n), per point (np = n³):
//   shape data with h-derivatives (double) ≈ 100 x 32 = 3200, w 3, F and F,h1, F,h2 1728,
//   E 72 + trE 2, S 36, P 63, nodal rows 576, h-rows 2·83 = 166                 → 5846 np
// With the Jacobian additionally: ∂F_h/∂e 2·1425 = 2850 np; FillElasticTables 4292 np; the
// quadrature force + tangent 21350 np + 20592; the dual-number pass for the h columns
// (shape 6464, F 3456, E..P 418, rows 1632, h-rows 442) 12414 np; columns 196.
double AleElasticFlops(int np, bool jacobian) {
  return jacobian ? (5846.0 + 2850 + 4292 + 21350 + 12414) * np + 20592 + 196 : 5846.0 * np;
}

void BM_AleElasticForce(benchmark::State& state, bool jacobian, ale::Locking locking = ale::Locking::kNone) {
  const int n = 4;
  const auto el = MakeElement(ElasticPath::kQuadrature, n, 0.0, locking);
  const Vec98 q = AleState();
  Vec98 f;
  auto K = std::make_unique<Mat98>();
  for (auto _ : state) {
    el.CalcAleElasticForce(q, &f, jacobian ? K.get() : nullptr);
    benchmark::DoNotOptimize(f.data());
    benchmark::DoNotOptimize(K->data());
    benchmark::ClobberMemory();
  }
  SetFlops(state, AleElasticFlops(n * n * n, jacobian));
  state.SetLabel(std::string("quad 4, 98 coords") + (jacobian ? ", with Jacobian" : ", force only") +
                 (locking == ale::Locking::kDecoupled ? ", decoupled" : ""));
}
BENCHMARK_CAPTURE(BM_AleElasticForce, force_only, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_AleElasticForce, with_jacobian, true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_AleElasticForce, force_only_decoupled, false, ale::Locking::kDecoupled)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_AleElasticForce, with_jacobian_decoupled, true, ale::Locking::kDecoupled)
    ->Unit(benchmark::kMicrosecond);

// ============================ tangent split (replica, quad 4) ============================
// A stage-by-stage replica of the quadrature tangent kernel *before* its rewrite (the Eigen
// expressions of plugin/src/element_elastic.cpp as of commit 7fef27a + the centring of the nodal
// positions; only change: w S kept in its own array S instead of being overwritten in place by
// D_g wS, so a stage can be repeated on unchanged inputs). It no longer describes the plugin's
// kernel (point-vectorised stresses, register-tiled products in component order, see
// element_elastic.cpp); it is kept as the Eigen baseline: BM_TangentPart/6_all is what the same
// algorithm costs through Eigen on this machine, to compare with BM_ElasticForceTangent/quad4.

constexpr int kSym[6][2] = {{0, 0}, {1, 1}, {2, 2}, {1, 0}, {2, 0}, {2, 1}};

struct TangentReplica {
  std::shared_ptr<const ale::FixedLengthTables> t;
  double lambda, mu;
  int np;
  Mat3x32 e;
  Eigen::MatrixXd F, P, S, X, Y, T, QC, Cw, Kg;
  Vec96 f;
  std::unique_ptr<Mat96> K = std::make_unique<Mat96>();

  explicit TangentReplica(int n) {
    const auto el = MakeElement(ElasticPath::kQuadrature, n);
    t = el.MakeFixedLength(kC);
    lambda = kSteel.Lambda();
    mu = kSteel.Mu();
    np = t->num_points();
    e = DeformedState();
    F.resize(3, 3 * np);
    P.resize(3, 3 * np);
    S.resize(3, 3 * np);
    X.resize(96, np);
    Y.resize(32, 3 * np);
    T.resize(96, 96);
    QC.resize(528, 6);
    Cw.resize(np, 6);
    Kg.resize(32, 32);
    for (int s = 0; s < 6; ++s) Run(s);
  }
  // 0: stresses and force
  void StressForce() {
    const auto& D = t->D();
    Mat3x32 ec = e;  // positions relative to the first node, as the plugin does
    for (int A = 0; A < 32; A += 4) ec.col(A) -= e.col(0);
    F.noalias() = ec * D;
    for (int g = 0; g < np; ++g) {
      const Mat3 Fg = F.block<3, 3>(0, 3 * g);
      const Mat3 E = 0.5 * (Fg.transpose() * Fg - Mat3::Identity());
      const Mat3 Sg = lambda * E.trace() * Mat3::Identity() + 2.0 * mu * E;
      const double w = t->weights()[g];
      P.block<3, 3>(0, 3 * g).noalias() = w * Fg * Sg;
      S.block<3, 3>(0, 3 * g) = w * Sg;
    }
    Eigen::Map<Mat3x32> fm(f.data());
    fm.noalias() = P * D.transpose();
  }
  // 1: per-point G = √w F D_gᵀ and w μ C
  void PointLoop() {
    const auto& D = t->D();
    for (int g = 0; g < np; ++g) {
      const double sw = std::sqrt(t->weights()[g]);
      const Mat3 Fg = F.block<3, 3>(0, 3 * g);
      Eigen::Map<Mat3x32> G(X.col(g).data());
      G.noalias() = (sw * Fg) * D.middleCols<3>(3 * g).transpose();
      const Mat3 C = F.block<3, 3>(0, 3 * g) * Fg.transpose();
      for (int s = 0; s < 6; ++s) Cw(g, s) = t->weights()[g] * mu * C(kSym[s][0], kSym[s][1]);
    }
  }
  // 2: geometric stiffness Kg = Σ D_g (wS)_g D_gᵀ (lower)
  void Geometric() {
    const auto& D = t->D();
    for (int g = 0; g < np; ++g) {
      const Mat3 wS = S.block<3, 3>(0, 3 * g);
      Y.middleCols<3>(3 * g).noalias() = D.middleCols<3>(3 * g) * wS;
    }
    Kg.triangularView<Eigen::Lower>() = Y * D.transpose();
  }
  // 3: symmetric rank-np update T = X Xᵀ
  void RankUpdate() {
    T.setZero();
    T.selfadjointView<Eigen::Lower>().rankUpdate(X);
  }
  // 4: QC = Q Cw
  void PairProducts() { QC.noalias() = t->pair_products() * Cw; }
  // 5: 3 x 3 block assembly into K
  void Assembly() {
    const auto Tl = [&](int r, int s) { return r >= s ? T(r, s) : T(s, r); };
    int row = 0;
    for (int a = 0; a < 32; ++a) {
      for (int b = 0; b <= a; ++b, ++row) {
        Mat3 Km;
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) Km(i, j) = lambda * Tl(3 * a + i, 3 * b + j) + mu * Tl(3 * b + i, 3 * a + j);
        for (int s = 0; s < 6; ++s) {
          const int i = kSym[s][0], j = kSym[s][1];
          Km(i, j) += QC(row, s);
          if (i != j) Km(j, i) += QC(row, s);
        }
        Mat3 Kab = Km;
        Kab.diagonal().array() += Kg(a, b);
        K->block<3, 3>(3 * a, 3 * b) = Kab;
        K->block<3, 3>(3 * b, 3 * a) = Kab.transpose();
      }
    }
  }
  void Run(int stage) {
    switch (stage) {
      case 0: StressForce(); break;
      case 1: PointLoop(); break;
      case 2: Geometric(); break;
      case 3: RankUpdate(); break;
      case 4: PairProducts(); break;
      case 5: Assembly(); break;
      default:
        for (int s = 0; s < 6; ++s) Run(s);
    }
  }
};

void BM_TangentPart(benchmark::State& state, int stage) {
  const int n = 4, np = n * n * n;
  TangentReplica r(n);
  for (auto _ : state) {
    r.Run(stage);
    benchmark::DoNotOptimize(r.K->data());
    benchmark::DoNotOptimize(r.T.data());
    benchmark::DoNotOptimize(r.f.data());
    benchmark::ClobberMemory();
  }
  const double flops[7] = {1306.0 * np, 652.0 * np, (576.0 + 3168.0) * np, 9312.0 * np,
                           6336.0 * np, 20592.0,    21350.0 * np + 20592.0};  // the replica's own count
  static const char* names[7] = {"stresses + force", "per-point G, C", "geometric D wS Dᵀ", "rank update X Xᵀ",
                                 "pair products Q Cw", "3x3 block assembly", "all stages (replica)"};
  SetFlops(state, flops[stage]);
  state.SetLabel(std::string("quad 4: ") + names[stage]);
}
BENCHMARK_CAPTURE(BM_TangentPart, 0_stress_force, 0)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_TangentPart, 1_point_loop, 1)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_TangentPart, 2_geometric, 2)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_TangentPart, 3_rank_update, 3)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_TangentPart, 4_pair_products, 4)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_TangentPart, 5_assembly, 5)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_TangentPart, 6_all, 6)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
