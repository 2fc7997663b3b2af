// What a Newton iteration costs against the element evaluations it calls (issue "a Newton
// iteration at most 1.3x the cost of the element evaluations it calls"), in one run:
//
//   (a) iteration: one Newton iteration as the solvers do it, timed through the solvers
//       themselves (ale::GeneralizedAlpha::Step, ale::SolveStatic): the residual (Model::Evaluate),
//       the convergence test, the residual + iteration matrix (Model::Evaluate), the KKT
//       scaling, factorisation and solve, the update. The solvers are run with unreachable
//       tolerances and max_iterations = K, so that they make exactly K solves, and (a) is
//       [T(K2) − T(K1)] / (K2 − K1): what one more iteration costs, without the per-solve set-up
//       (the first iteration's single evaluation, the final residual, the symbolic analysis).
//   (b) kernels: the element kernels that iteration calls — SolidElement::CalcElasticForce
//       (residual) and CalcElasticForceAndTangent (tangent; mixed-stress where the solver uses
//       it) of every element — called directly on the same element states, one after the other.
//
// and the ratio (a)/(b). Also per stage (Model::Evaluate residual only, with the iteration
// matrix, KktSolver::Factorize, KktSolver::Solve), each timed alone on the same state.
// Wall time, one thread (threads = 1, the scenes' default), median of the repetitions.
//
// Cases (scenes/scene_beams.cpp builds, the scenes' defaults: elastic_path = invariant,
// linear_solver = blocklu, the scene's locking and tangent; full Newton, reuse_tangent = 1):
//   pendulum, 8 elements: generalized-α iteration matrix, dt = 1e-3, ρ∞ = 1, after 50 steps;
//   helix, 100 elements: statics with the mixed tangent, 100 load steps, after 5 of them;
//   cantilever, 10 / 100 / 1000 / 10⁴ elements (the cantilever scene: 2 m, 0.1 m × 0.1 m,
//   E = 2e11, ν = 0, tip force 1 kN, statics in 10 load steps, after 2 of them);
//   cantilever 4 × 2 elements across (0.2 m × 0.1 m section), 10 along: 80 elements.
//
// Usage: bench_newton [--quick] [--only SUBSTRING] [--profile SUBSTRING SECONDS]
//   --quick    skips the 10⁴-element cantilever;
//   K1=, K2=   (environment) the two solve counts of (a) (default 1 and 6, 1 and 4 from 5000 elements);
//   --profile  runs only the iterations of the first matching case for about SECONDS (for
//              `perf record -g build/bin/bench_newton --profile pendulum 20`), no table.
#include <immintrin.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "ale/constraints.hpp"
#include "ale/element.hpp"
#include "ale/generalized_alpha.hpp"
#include "ale/loads.hpp"
#include "ale/model.hpp"
#include "ale/newton.hpp"
#include "ale/static_solver.hpp"
#include "ale/version.hpp"

namespace {

using ale::SparseMatrix;
using Clock = std::chrono::steady_clock;

double NowMs() { return std::chrono::duration<double, std::milli>(Clock::now().time_since_epoch()).count(); }

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Median wall time of f over repetitions: at least `min_reps`, and more until about `budget_ms`.
double TimeMs(const std::function<void()>& f, int min_reps = 5, double budget_ms = 400.0) {
  std::vector<double> t;
  const double start = NowMs();
  while (static_cast<int>(t.size()) < min_reps || (NowMs() - start < budget_ms && t.size() < 1000)) {
    const double t0 = NowMs();
    f();
    t.push_back(NowMs() - t0);
  }
  return Median(t);
}

// FMA peak of one core, measured here (AVX2: 12 independent ymm accumulators, as bench_peak).
double FmaPeakGflops() {
#if defined(__AVX2__) && defined(__FMA__)
  constexpr int kAcc = 12, kInner = 1 << 14;
  __m256d acc[kAcc];
  for (int k = 0; k < kAcc; ++k) acc[k] = _mm256_set1_pd(1.0 + 0.01 * k);
  const __m256d a = _mm256_set1_pd(0.999999), b = _mm256_set1_pd(1.0e-6);
  double best = 0.0;
  for (int rep = 0; rep < 30; ++rep) {
    const double t0 = NowMs();
    for (int r = 0; r < kInner; ++r) {
      for (int k = 0; k < kAcc; ++k) acc[k] = _mm256_fmadd_pd(acc[k], a, b);
      for (int k = 0; k < kAcc; ++k) asm volatile("" : "+x"(acc[k]));  // keep the 12 chains in registers
    }
    const double ms = NowMs() - t0;
    best = std::max(best, 8.0 * kAcc * kInner / (ms * 1e6));
  }
  double sink = 0.0;
  for (int k = 0; k < kAcc; ++k) sink += _mm256_cvtsd_f64(acc[k]);
  if (sink == 42.0) std::printf(" ");
  return best;
#else
  return 0.0;
#endif
}

ale::Placement AlongX() {
  ale::Placement pl;
  pl.R.col(0) = ale::Vec3::UnitY();
  pl.R.col(1) = ale::Vec3::UnitZ();
  pl.R.col(2) = ale::Vec3::UnitX();
  return pl;
}

std::unique_ptr<ale::Model> Beam(double L, double W, double H, int elements, int across_x, int across_y,
                                 const ale::Material& mat, ale::Locking locking) {
  auto m = std::make_unique<ale::Model>();
  ale::BoxMeshSpec ms;
  ms.length = L;
  ms.width = W;
  ms.height = H;
  ms.elements = elements;
  ms.across_x = across_x;
  ms.across_y = across_y;
  ms.placement = AlongX();
  ale::BodyOptions bo;
  bo.material = mat;
  bo.element.elastic_path = ale::ElasticPath::kInvariant;
  bo.element.locking = locking;
  m->AddBody(ms, bo);
  return m;
}

struct Case {
  std::string name;
  std::unique_ptr<ale::Model> model;
  bool dynamic = false;
  bool mixed = false;
  // dynamics: the integrator's state after the steps taken
  ale::GeneralizedAlphaOptions go;
  double dt = 0.0, t = 0.0;
  Eigen::VectorXd qdd, apseudo, lambda;
  // statics: the converged state of the last load step, and the next increment
  ale::StaticOptions so;
  ale::StaticProgress progress;
  Eigen::VectorXd dq_global;  // last load increment (global layout): the kernels' mixed-stress increment
};

ale::NewtonOptions SceneNewton(bool mixed) {
  ale::NewtonOptions o;
  o.linear_solver = ale::LinearSolverKind::kBlockLU;
  o.reuse_tangent = 1;
  o.mixed_tangent = mixed;
  return o;
}

Case Pendulum(int elements) {
  Case c;
  c.name = "pendulum, " + std::to_string(elements) + " el., dynamic (dt = 1e-3)";
  c.model = Beam(0.5, 0.1, 0.1, elements, 1, 1, {2e6, 0.3, 7800}, ale::Locking::kNone);
  ale::Model& m = *c.model;
  const ale::BoxMesh& mesh = m.mesh(0);
  m.PinNode(0, mesh.node(0, mesh.ny(), 0));
  m.PinNode(0, mesh.node(mesh.nx(), mesh.ny(), 0));
  m.SetGravity({0, 0, -9.81});
  m.Finalize();
  c.dynamic = true;
  c.dt = 1e-3;
  c.go.rho_inf = 1.0;
  c.go.newton = SceneNewton(false);
  ale::GeneralizedAlpha ga(m, c.go);
  m.SetLoadFactor(1.0);
  ga.Initialize(0.0);
  for (int k = 1; k <= 50; ++k)
    if (!ga.Step(1e-3 * k - ga.time()).ok) std::fprintf(stderr, "pendulum: step %d failed\n", k);
  c.t = ga.time();
  c.qdd = ga.accelerations();
  c.apseudo = ga.pseudo_accelerations();
  c.lambda = ga.lambda();
  return c;
}

// Load stepping in `steps` equal increments, stopped after `taken` of them.
void StaticPrefix(Case& c, int steps, int taken) {
  ale::Model& m = *c.model;
  c.so.load_steps = steps;
  c.so.newton = SceneNewton(c.mixed);
  int done = 0;
  ale::StaticOptions so = c.so;
  so.on_step = [&](double, int) { ++done; };
  so.on_progress = [&](const ale::StaticProgress& p) { c.progress = p; };
  so.stop_requested = [&] { return done >= taken; };
  m.SetLoadFactor(0.0);
  const ale::StaticResult r = ale::SolveStatic(m, so);
  if (r.steps != taken) std::fprintf(stderr, "%s: %d load steps instead of %d (%s)\n", c.name.c_str(), r.steps, taken, r.message.c_str());
  // the last increment (global layout) for the mixed-stress kernels
  c.dq_global = Eigen::VectorXd::Zero(m.num_coordinates());
  m.ScatterUnknowns(m.GatherUnknowns(m.q()) - c.progress.q_prev, &c.dq_global);
  m.SetLoadFactor(c.progress.lambda);
  // Continue as SolveStatic's resume does, but with no secant predictor (steps = 0), so that a
  // failing Newton is not retried.
  c.progress.steps = 0;
  c.progress.newton_iterations = 0;
  c.progress.cuts = 0;
  c.progress.last_step = 0.0;
  c.progress.q_prev = m.GatherUnknowns(m.q());
  c.progress.mu_prev = c.progress.mu;
}

Case Helix() {
  Case c;
  c.name = "helix, 100 el., statics, mixed tangent";
  const double L = 10, s = 0.01;
  c.model = Beam(L, s, s, 100, 1, 1, {1.2e11, 0.0, 7850}, ale::Locking::kDecoupled);
  ale::Model& m = *c.model;
  m.ClampLayer(0, 0);
  m.AddLoad(std::make_unique<ale::PointForce>(m, 0, ale::Vec3(0.5 * s, 0.5 * s, L), ale::Vec3(0, 0, 50)));
  auto plate = ale::RigidPlate::Attach(&m, 0, m.mesh(0).num_layers() - 1);
  m.AddLoad(std::make_unique<ale::PlateMoment>(plate->directors_index(), ale::Vec3(0, 0, 200 * M_PI)));
  m.AddConstraint(std::move(plate));
  m.Finalize();
  c.mixed = true;
  StaticPrefix(c, 100, 5);
  return c;
}

Case Cantilever(int elements, int across_x = 1, int across_y = 1) {
  Case c;
  const double L = 2, W = 0.1 * across_x / std::max(1, across_y), H = 0.1;
  c.name = "cantilever, " + std::to_string(elements * across_x * across_y) + " el." +
           (across_x * across_y > 1 ? " (" + std::to_string(across_x) + " x " + std::to_string(across_y) + " across, " +
                                          std::to_string(elements) + " along)"
                                    : std::string()) +
           ", statics";
  c.model = Beam(L, W, H, elements, across_x, across_y, {2e11, 0.0, 7850}, ale::Locking::kDecoupled);
  ale::Model& m = *c.model;
  m.ClampLayer(0, 0);
  m.AddLoad(std::make_unique<ale::PointForce>(m, 0, ale::Vec3(0.5 * W, 0.5 * H, L), ale::Vec3(0, 0, -1000)));
  m.Finalize();
  StaticPrefix(c, 10, 2);
  return c;
}

// ---- (a): the solvers' own iterations ----

// One generalized-α step that makes exactly K Newton solves (and then fails; the state is
// restored by the integrator).
struct DynamicRunner {
  Case& c;
  ale::GeneralizedAlphaOptions o;
  std::unique_ptr<ale::GeneralizedAlpha> ga;
  DynamicRunner(Case& cs, int K) : c(cs), o(cs.go) {
    o.newton.max_iterations = K;
    o.newton.residual_tol = 1e-300;
    o.newton.increment_tol = 1e-300;
    o.max_halvings = 0;
    ga = std::make_unique<ale::GeneralizedAlpha>(*c.model, o);
    ga->Reset(c.t, c.qdd, c.apseudo, c.lambda);
  }
  void Run() {
    const ale::StepReport r = ga->Step(c.dt);
    if (r.ok || r.newton_iterations != o.newton.max_iterations) {
      std::fprintf(stderr, "%s: the step made %d iterations (%s)\n", c.name.c_str(), r.newton_iterations, r.message.c_str());
      std::exit(1);
    }
  }
};

// One load increment that makes exactly K Newton solves (then fails; SolveStatic restores the state).
struct StaticRunner {
  Case& c;
  ale::StaticOptions o;
  StaticRunner(Case& cs, int K) : c(cs), o(cs.so) {
    o.newton.max_iterations = K;
    o.newton.residual_tol = 1e-300;
    o.newton.increment_tol = 1e-300;
    o.max_cuts = 0;
    o.resume = &c.progress;
    o.on_step = nullptr;
    o.on_progress = nullptr;
    o.stop_requested = nullptr;
  }
  void Run() {
    const ale::StaticResult r = ale::SolveStatic(*c.model, o);
    if (r.converged || r.newton_iterations != o.newton.max_iterations) {
      std::fprintf(stderr, "%s: the increment made %ld iterations (%s)\n", c.name.c_str(), r.newton_iterations,
                   r.message.c_str());
      std::exit(1);
    }
  }
};

std::function<void()> SolverRun(Case& c, int K, std::shared_ptr<void>* keep) {
  if (c.dynamic) {
    auto r = std::make_shared<DynamicRunner>(c, K);
    *keep = r;
    return [r] { r->Run(); };
  }
  auto r = std::make_shared<StaticRunner>(c, K);
  *keep = r;
  return [r] { r->Run(); };
}

// ---- (b): the kernels on the same element states ----

struct ElementStates {
  std::vector<std::shared_ptr<const ale::FixedLengthTables>> tables;  // per element
  std::vector<ale::Mat3x32> e, ve, de;
};

ElementStates GatherStates(const Case& c) {
  const ale::Model& m = *c.model;
  ElementStates s;
  std::vector<std::shared_ptr<const ale::FixedLengthTables>> by_length;
  for (int bi = 0; bi < m.num_bodies(); ++bi) {
    const ale::BoxMesh& mesh = m.mesh(bi);
    const int off = m.body_offset(bi);
    for (int el = 0; el < mesh.num_elements(); ++el) {
      const auto dofs = mesh.element_coordinates(el);
      ale::Mat3x32 e, v, d;
      for (int i = 0; i < 96; ++i) {
        e.data()[i] = m.q()[off + dofs[i]];
        v.data()[i] = m.v()[off + dofs[i]];
        d.data()[i] = c.dq_global.size() ? c.dq_global[off + dofs[i]] : 0.0;
      }
      const double len = m.q()[off + dofs[97]] - m.q()[off + dofs[96]];
      std::shared_ptr<const ale::FixedLengthTables> tab;
      for (const auto& t : by_length)
        if (std::abs(t->c() - len) <= 1e-12 * len) tab = t;
      if (!tab) {
        tab = m.element(bi).MakeFixedLength(len);
        by_length.push_back(tab);
      }
      s.tables.push_back(tab);
      s.e.push_back(e);
      s.ve.push_back(v);
      s.de.push_back(d);
    }
  }
  return s;
}

// The kernels as Model::Evaluate calls them: force with the velocities (residual), force and
// tangent with the velocities and, for the mixed tangent, the increment.
struct KernelRunner {
  const ale::Model& m;
  const ElementStates& s;
  bool mixed;
  ale::Vec96 f;
  ale::Mat96 K;
  double sink = 0.0;
  void Force() {
    for (size_t k = 0; k < s.e.size(); ++k) {
      m.element(0).CalcElasticForce(*s.tables[k], s.e[k], &s.ve[k], &f);
      sink += f[0];
    }
  }
  void Tangent() {
    for (size_t k = 0; k < s.e.size(); ++k) {
      m.element(0).CalcElasticForceAndTangent(*s.tables[k], s.e[k], &s.ve[k], &f, &K, nullptr, mixed ? &s.de[k] : nullptr);
      sink += K(0, 0);
    }
  }
};

struct Row {
  std::string name;
  int elements = 0, unknowns = 0, multipliers = 0;
  double kf = 0, kt = 0, iter = 0, ev_r = 0, ev_ra = 0, fac = 0, sol = 0;
};

Row Measure(Case& c, bool verbose) {
  ale::Model& m = *c.model;
  Row row;
  row.name = c.name;
  row.elements = m.mesh(0).num_elements();
  row.unknowns = m.num_unknowns();
  row.multipliers = m.num_multipliers();
  const bool big = row.elements >= 5000;
  const int reps = big ? 3 : 7;
  const double budget = big ? 0.0 : 600.0;
  // (b) and (a), interleaved so that both see the same machine load: the kernels (force, then
  // force + tangent) and the solver making K1 and K2 solves.
  const ElementStates st = GatherStates(c);
  KernelRunner kr{m, st, c.mixed, {}, {}, 0.0};
  const int K1 = std::getenv("K1") ? std::atoi(std::getenv("K1")) : 1, K2 = std::getenv("K2") ? std::atoi(std::getenv("K2")) : big ? 4 : 6;
  std::shared_ptr<void> keep1, keep2;
  auto run1 = SolverRun(c, K1, &keep1), run2 = SolverRun(c, K2, &keep2);
  kr.Tangent();
  run1();
  run2();  // warm: symbolic analysis (dynamics: kept by the integrator's solver)
  std::vector<double> tkf, tkt, t1, t2;
  const double start = NowMs();
  while (static_cast<int>(t1.size()) < reps || (NowMs() - start < 5 * budget && t1.size() < 300)) {
    double t0 = NowMs();
    kr.Force();
    tkf.push_back(NowMs() - t0);
    t0 = NowMs();
    kr.Tangent();
    tkt.push_back(NowMs() - t0);
    t0 = NowMs();
    run1();
    t1.push_back(NowMs() - t0);
    t0 = NowMs();
    run2();
    t2.push_back(NowMs() - t0);
  }
  row.kf = Median(tkf);
  row.kt = Median(tkt);
  row.iter = (Median(t2) - Median(t1)) / (K2 - K1);
  // Stages, each alone at the (restored) state: the coefficients of the iteration.
  Eigen::VectorXd q, v, a, r, phi;
  m.GetState(&q, &v, &a);
  double cM = 0, cC = 0, cK = 1;
  Eigen::VectorXd lam = Eigen::VectorXd::Zero(m.num_multipliers());
  double t = 0.0;
  if (c.dynamic) {
    const auto P = ale::GeneralizedAlphaParameters::FromRhoInf(c.go.rho_inf);
    const double h = c.dt, beta_p = (1 - P.alpha_m) / (h * h * P.beta * (1 - P.alpha_f));
    cM = 1.0;
    cC = P.gamma / (h * P.beta) / beta_p;
    cK = 1.0 / beta_p;
    a = c.qdd;
    lam = c.lambda;
    t = c.t;
  } else {
    lam = c.progress.mu;
    v.setZero();
    a.setZero();
    if (c.mixed) {
      const Eigen::VectorXd d = m.GatherUnknowns(c.dq_global);
      m.SetTangentIncrement(&d);
    }
  }
  SparseMatrix A;
  double scale = 0;
  m.Evaluate(t, q, v, a, lam, cM, cC, cK, &r, &phi, &A, &scale);
  row.ev_r = TimeMs([&] { m.Evaluate(t, q, v, a, lam, cM, cC, cK, &r, &phi, nullptr, &scale); }, reps, budget);
  row.ev_ra = TimeMs([&] { m.Evaluate(t, q, v, a, lam, cM, cC, cK, &r, &phi, &A, &scale); }, reps, budget);
  if (c.mixed) m.SetTangentIncrement(nullptr);
  ale::KktSolver kkt(c.dynamic ? c.go.newton.linear_solver : c.so.newton.linear_solver);
  const int n = m.num_unknowns();
  SparseMatrix B = A;
  kkt.Factorize(&B, n, m.pattern_version(), m.symmetric_tangent());  // analysis
  std::vector<double> tf;
  for (int k = 0; k < reps || (k < 200 && NowMs() - start < 6 * budget); ++k) {
    std::copy(A.valuePtr(), A.valuePtr() + A.nonZeros(), B.valuePtr());
    const double t0 = NowMs();
    kkt.Factorize(&B, n, m.pattern_version(), m.symmetric_tangent());
    tf.push_back(NowMs() - t0);
  }
  row.fac = Median(tf);
  Eigen::VectorXd b = Eigen::VectorXd::Ones(A.rows()), x;
  row.sol = TimeMs([&] { x = kkt.Solve(b); }, reps, budget);
  m.SetState(t, q, v, c.dynamic ? c.qdd : a);
  if (verbose) std::fprintf(stderr, "  %s: done\n", c.name.c_str());
  return row;
}

void PrintRows(const std::vector<Row>& rows) {
  std::printf("| case | elements | unknowns + multipliers | (b) kernels: force + tangent [ms] | (a) Newton iteration [ms] | "
              "**(a)/(b)** | Evaluate r [ms] | Evaluate r + A [ms] | KKT factorise [ms] | KKT solve [ms] | (a) − stages [ms] |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const Row& r : rows) {
    const double b = r.kf + r.kt;
    std::printf("| %s | %d | %d + %d | %.4g + %.4g = %.4g | %.4g | **%.2f** | %.4g | %.4g | %.4g | %.4g | %.3g |\n", r.name.c_str(),
                r.elements, r.unknowns, r.multipliers, r.kf, r.kt, b, r.iter, r.iter / b, r.ev_r, r.ev_ra, r.fac, r.sol,
                r.iter - (r.ev_r + r.ev_ra + r.fac + r.sol));
  }
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string only, profile;
  double profile_s = 0.0;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--only") && i + 1 < argc) only = argv[++i];
    else if (!std::strcmp(argv[i], "--profile") && i + 2 < argc) {
      profile = argv[++i];
      profile_s = std::atof(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: bench_newton [--quick] [--only SUBSTRING] [--profile SUBSTRING SECONDS]\n");
      return 2;
    }
  }
  const std::vector<std::function<Case()>> makers = {
      [] { return Pendulum(8); },
      [] { return Helix(); },
      [] { return Cantilever(10); },
      [] { return Cantilever(100); },
      [] { return Cantilever(1000); },
      [] { return Cantilever(10000); },
      [] { return Cantilever(10, 4, 2); },
  };
  const std::vector<std::string> names = {"pendulum", "helix", "cantilever, 10 el", "cantilever, 100 el", "cantilever, 1000 el",
                                          "cantilever, 10000 el", "cantilever, 80 el"};
  if (!profile.empty()) {
    for (size_t k = 0; k < makers.size(); ++k) {
      if (names[k].find(profile) == std::string::npos) continue;
      Case c = makers[k]();
      std::shared_ptr<void> keep;
      auto run = SolverRun(c, 10, &keep);
      const double t0 = NowMs();
      long calls = 0;
      while (NowMs() - t0 < 1e3 * profile_s) run(), ++calls;
      std::printf("%s: %ld solver calls of 10 iterations in %.1f s\n", c.name.c_str(), calls, (NowMs() - t0) / 1e3);
      return 0;
    }
    std::fprintf(stderr, "no case matches '%s'\n", profile.c_str());
    return 2;
  }
  const double peak = FmaPeakGflops();
  std::printf("## Newton iteration against its element kernels\n\n");
  std::printf("Built for %s (-march=%s; %s); one-core FMA peak measured in this run: %.1f GFLOP/s (AVX2, 12 "
              "accumulators; bench_peak on this machine: 42–47). One thread, wall time, medians.\n\n",
              ale::BuildArchLevel(), ale::BuildArch(), ale::BuildCpuFeatures(), peak);
  std::vector<Row> rows;
  for (size_t k = 0; k < makers.size(); ++k) {
    if (quick && names[k] == "cantilever, 10000 el") continue;
    if (!only.empty() && names[k].find(only) == std::string::npos) continue;
    Case c = makers[k]();
    rows.push_back(Measure(c, true));
  }
  PrintRows(rows);
  std::printf("\n(a) = [T(%s) − T(1)] / (K − 1) of a solver call making K solves; (b) = CalcElasticForce + "
              "CalcElasticForceAndTangent of every element; stages timed alone (Evaluate r + A includes its residual).\n",
              "K");
  return 0;
}
