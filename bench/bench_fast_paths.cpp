// Before/after figures of the fast paths of issue 7 ("skip what a scene doesn't need"), one
// thread, CPU time of the thread (medians; the machine is shared):
//   1. fixed-length elements (constant compact mass, no ALE terms, invariant elastic path)
//      against the ALE path on the same beam: every layer's material coordinate prescribed
//      constant (ḣ = 0), so the 98-coordinate element models the same body and evaluates its
//      mass matrix, inertia tables, convective terms and h-rows every time;
//   2. symbolic analysis reused while the pattern is unchanged, against an analysis before
//      every numeric factorisation (pattern version changed on every call);
//   3. energies: what a history row that asks for them costs, against a residual evaluation;
//   4. modified Newton keeping the factorisation across steps (reuse_tangent = 5) against full
//      Newton, 1 s of the pendulum;
//   5. two threads against one on a 100-element body: element loop and blocklu factorisation
//      (wall time).
// Usage: bench_fast_paths [repetitions]   (prints Markdown tables)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "ale/constraints.hpp"
#include "ale/generalized_alpha.hpp"
#include "ale/linear_solver.hpp"
#include "ale/model.hpp"

namespace {

using ale::SparseMatrix;

double ThreadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * ts.tv_sec + 1e-6 * ts.tv_nsec;
}

double MedianMs(int reps, const std::function<void()>& f) {
  std::vector<double> t;
  for (int i = 0; i < reps; ++i) {
    const double c0 = ThreadCpuMs();
    f();
    t.push_back(ThreadCpuMs() - c0);
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

// The pendulum of seed §4.2 (0.5 m × 0.1 m × 0.1 m, E = 2 MPa, hinged at the root's top
// edge, gravity), as scenes/scene_beams.cpp builds it; `ale_path`: layers prescribed constant.
std::unique_ptr<ale::Model> Pendulum(int elements, bool ale_path) {
  auto m = std::make_unique<ale::Model>();
  ale::BoxMeshSpec ms;
  ms.length = 0.5;
  ms.width = 0.1;
  ms.height = 0.1;
  ms.elements = elements;
  ms.placement.R.col(0) = ale::Vec3::UnitY();
  ms.placement.R.col(1) = ale::Vec3::UnitZ();
  ms.placement.R.col(2) = ale::Vec3::UnitX();
  ale::BodyOptions bo;
  bo.material = {2e6, 0.3, 7800};
  m->AddBody(ms, bo);
  const ale::BoxMesh& mesh = m->mesh(0);
  m->PinNode(0, mesh.node(0, mesh.ny(), 0));
  m->PinNode(0, mesh.node(mesh.nx(), mesh.ny(), 0));
  m->SetGravity({0, 0, -9.81});
  if (ale_path) {
    for (int l = 0; l < mesh.num_layers(); ++l) {
      const int c = mesh.layer_coordinate(l);
      const double h = m->q()[c];
      m->Prescribe(c, [h](double, double* q, double* v, double* a) { *q = h, *v = 0.0, *a = 0.0; });
    }
  }
  m->Finalize();
  return m;
}

struct RunResult {
  double cpu_ms = 0, tip_x = 0, tip_z = 0;
  long iterations = 0, factorizations = 0;
};

// 1 s of the pendulum at dt = 1 ms, ρ∞ = 1, blocklu (the scene's settings).
RunResult RunPendulum(ale::Model& m, int reuse) {
  ale::GeneralizedAlphaOptions o;
  o.rho_inf = 1.0;
  o.newton.reuse_tangent = reuse;
  o.newton.linear_solver = ale::LinearSolverKind::kBlockLU;
  ale::GeneralizedAlpha ga(m, o);
  RunResult r;
  const double c0 = ThreadCpuMs();
  ga.Initialize(0.0);
  for (int k = 1; k <= 1000; ++k) {
    const ale::StepReport s = ga.Step(1e-3 * k - ga.time());
    if (!s.ok) {
      std::fprintf(stderr, "pendulum step %d failed: %s\n", k, s.message.c_str());
      std::exit(1);
    }
    r.iterations += s.newton_iterations;
  }
  r.cpu_ms = ThreadCpuMs() - c0;
  r.factorizations = ga.factorizations();
  const ale::BoxMesh& mesh = m.mesh(0);
  const int tip = mesh.node(mesh.nx() / 2, mesh.ny() / 2, mesh.num_layers() - 1);
  r.tip_x = m.q()[mesh.node_coordinate(tip, 0)];
  r.tip_z = m.q()[mesh.node_coordinate(tip, 2)];
  return r;
}

void ElementPaths(int reps) {
  std::printf("\n### 1. Fixed-length fast path against the ALE path (pendulum, 8 elements)\n\n");
  auto fixed = Pendulum(8, false), ale_path = Pendulum(8, true);
  std::printf("elements on the ALE path: fixed model %d, prescribed-h model ", [&] {
    Eigen::VectorXd q, v, a, r, phi;
    fixed->GetState(&q, &v, &a);
    double s;
    fixed->Evaluate(0, q, v, a, Eigen::VectorXd(), 1, 0, 1, &r, &phi, nullptr, &s);
    return fixed->last_ale_elements();
  }());
  {
    Eigen::VectorXd q, v, a, r, phi;
    ale_path->GetState(&q, &v, &a);
    double s;
    ale_path->Evaluate(0, q, v, a, Eigen::VectorXd(), 1, 0, 1, &r, &phi, nullptr, &s);
    std::printf("%d\n\n", ale_path->last_ale_elements());
  }
  std::printf("| stage | fast path (fixed length) | ALE path, ḣ = 0 | ratio |\n|---|---:|---:|---:|\n");
  for (const bool with_matrix : {false, true}) {
    double t[2];
    int i = 0;
    for (ale::Model* m : {fixed.get(), ale_path.get()}) {
      Eigen::VectorXd q, v, a, r, phi;
      m->GetState(&q, &v, &a);
      SparseMatrix A;
      double s;
      t[i++] = MedianMs(reps, [&] { m->Evaluate(0, q, v, a, Eigen::VectorXd(), 1, 0.5, 0.25, &r, &phi, with_matrix ? &A : nullptr, &s); });
    }
    std::printf("| %s | %.3f ms | %.3f ms | %.1fx |\n", with_matrix ? "residual + iteration matrix" : "residual only",
                t[0], t[1], t[1] / t[0]);
  }
  const RunResult a = RunPendulum(*fixed, 1), b = RunPendulum(*ale_path, 1);
  std::printf("| 1 s, 1000 steps, full Newton | %.0f ms (%ld it.) | %.0f ms (%ld it.) | %.1fx |\n\n", a.cpu_ms,
              a.iterations, b.cpu_ms, b.iterations, b.cpu_ms / a.cpu_ms);
  std::printf("Tip at t = 1 s: fast path (%.9f, %.9f) m, ALE path (%.9f, %.9f) m — the ALE path integrates the "
              "elastic force with 4-point quadrature, the fast path exactly (invariant tensors).\n",
              a.tip_x, a.tip_z, b.tip_x, b.tip_z);
}

// A beam of `elements` elements clamped at its root (the helix's proportions: 10 m × 1 cm × 1 cm).
std::unique_ptr<ale::Model> ClampedBeam(int elements) {
  auto m = std::make_unique<ale::Model>();
  ale::BoxMeshSpec ms;
  ms.length = 10;
  ms.width = ms.height = 0.01;
  ms.elements = elements;
  ale::BodyOptions bo;
  bo.material = {1.2e11, 0.0, 7850};
  m->AddBody(ms, bo);
  m->ClampLayer(0, 0);
  m->Finalize();
  return m;
}

// Its static tangent at the reference state.
SparseMatrix BeamTangent(ale::Model& m) {
  Eigen::VectorXd q, v, a, r, phi;
  m.GetState(&q, &v, &a);
  SparseMatrix A;
  double s;
  m.Evaluate(0, q, v, a, Eigen::VectorXd(), 0, 0, 1, &r, &phi, &A, &s);
  return A;
}

void SymbolicReuse(int reps) {
  std::printf("\n### 2. Symbolic analysis reused while the pattern is unchanged\n\n");
  std::printf("Numeric factorisation with the analysis of the previous call (the solvers' path while the mesh is "
              "unchanged) against analysis + factorisation on every call (pattern version changed each time).\n\n");
  std::printf("| matrix | backend | reused analysis | analysis every time | ratio |\n|---|---|---:|---:|---:|\n");
  struct M {
    std::string name;
    SparseMatrix A;
  };
  std::vector<M> mats;
  {
    auto p = Pendulum(8, false);
    Eigen::VectorXd q, v, a, r, phi;
    p->GetState(&q, &v, &a);
    SparseMatrix A;
    double s;
    p->Evaluate(0, q, v, a, Eigen::VectorXd(), 1, 0.5, 0.25, &r, &phi, &A, &s);
    mats.push_back({"pendulum 8 el. (n = " + std::to_string(A.rows()) + ")", A});
  }
  for (int ne : {100, 1000}) {
    SparseMatrix A = BeamTangent(*ClampedBeam(ne));
    mats.push_back({"clamped beam " + std::to_string(ne) + " el. (n = " + std::to_string(A.rows()) + ")", A});
  }
  for (const auto& mat : mats) {
    for (const auto kind : {ale::LinearSolverKind::kBlockLU, ale::LinearSolverKind::kSparseLU,
                            ale::LinearSolverKind::kKlu, ale::LinearSolverKind::kUmfpack}) {
      const int r = mat.A.rows() > 20000 ? std::max(3, reps / 5) : reps;
      ale::LinearSolver same(kind), fresh(kind);
      same.Factorize(mat.A, 1);
      int version = 1;
      const double t_same = MedianMs(r, [&] { same.Factorize(mat.A, 1); });
      const double t_fresh = MedianMs(r, [&] { fresh.Factorize(mat.A, ++version); });
      std::printf("| %s | %s | %.3f ms | %.3f ms | %.2fx |\n", mat.name.c_str(), ale::LinearSolverName(kind), t_same,
                  t_fresh, t_fresh / t_same);
    }
  }
}

void Energies(int reps) {
  std::printf("\n### 3. Energies only when a row asks for them (pendulum, 8 elements)\n\n");
  auto m = Pendulum(8, false);
  Eigen::VectorXd q, v, a, r, phi;
  m->GetState(&q, &v, &a);
  double s;
  SparseMatrix A;
  const double t_r = MedianMs(reps, [&] { m->Evaluate(0, q, v, a, Eigen::VectorXd(), 1, 0.5, 0.25, &r, &phi, nullptr, &s); });
  const double t_ra = MedianMs(reps, [&] { m->Evaluate(0, q, v, a, Eigen::VectorXd(), 1, 0.5, 0.25, &r, &phi, &A, &s); });
  double sink = 0;
  const double t_e = MedianMs(reps, [&] { sink += m->CalcEnergies().strain; });
  std::printf("| evaluation | CPU ms |\n|---|---:|\n| residual | %.4f |\n| residual + iteration matrix | %.4f |\n"
              "| energies (kinetic, strain, gravity) | %.4f |\n\n",
              t_r, t_ra, t_e);
  std::printf("A step of the pendulum costs about one residual + matrix and two residuals; energies at every step "
              "would add %.0f %% to it: they are computed only for the history rows and sensors that ask.%s\n",
              100.0 * t_e / (t_ra + 2 * t_r), sink < 0 ? " " : "");
}

void ModifiedNewton() {
  std::printf("\n### 4. Modified Newton across steps (pendulum, 1 s at dt = 1 ms, blocklu)\n\n");
  std::printf("| elements | reuse_tangent | CPU ms per step | Newton it. per step | factorisations | tip x [m] | tip z [m] |\n"
              "|---:|---:|---:|---:|---:|---:|---:|\n");
  for (int ne : {1, 8}) {
    for (int reuse : {1, 5}) {
      auto m = Pendulum(ne, false);
      const RunResult r = RunPendulum(*m, reuse);
      std::printf("| %d | %d | %.3f | %.2f | %ld | %.12f | %.12f |\n", ne, reuse, r.cpu_ms / 1000, r.iterations / 1000.0,
                  r.factorizations, r.tip_x, r.tip_z);
    }
  }
}

void Threads(int reps) {
  std::printf("\n### 5. Two threads on a 100-element body (wall time: both threads count)\n\n");
  auto beam = ClampedBeam(100);
  ale::Model& m = *beam;
  Eigen::VectorXd q, v, a, r, phi;
  m.GetState(&q, &v, &a);
  double s;
  SparseMatrix A = BeamTangent(m);
  std::printf("Clamped beam of 100 elements (n = %ld), static tangent at the reference state. Element loop: colour "
              "groups of elements without a common coordinate (OpenMP). blocklu: the two halves of the twisted block "
              "elimination.\n\n",
              static_cast<long>(A.rows()));
  std::printf("| stage | 1 thread | 2 threads | speed-up |\n|---|---:|---:|---:|\n");
  // 1 and 2 threads alternate call by call, so that both see the same state of this shared
  // machine (the second vCPU is not always free); medians of the wall times.
  ale::LinearSolver ls1(ale::LinearSolverKind::kBlockLU), ls2(ale::LinearSolverKind::kBlockLU);
  ls2.set_threads(2);
  ls1.Factorize(A, 1);
  ls2.Factorize(A, 1);
  std::vector<double> w[2][3];
  const auto wall = [](const std::function<void()>& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  };
  SparseMatrix A2;
  for (int rep = 0; rep < 3 * reps; ++rep)
    for (int th : {1, 2}) {
      m.SetThreads(th);
      w[th - 1][0].push_back(wall([&] { m.Evaluate(0, q, v, a, Eigen::VectorXd(), 0, 0, 1, &r, &phi, nullptr, &s); }));
      w[th - 1][1].push_back(wall([&] { m.Evaluate(0, q, v, a, Eigen::VectorXd(), 0, 0, 1, &r, &phi, &A2, &s); }));
      w[th - 1][2].push_back(wall([&] { (th == 1 ? ls1 : ls2).Factorize(A, 1); }));
    }
  double t[2][3];
  for (int th = 0; th < 2; ++th)
    for (int k = 0; k < 3; ++k) {
      std::sort(w[th][k].begin(), w[th][k].end());
      t[th][k] = w[th][k][w[th][k].size() / 2];
    }
  const char* names[3] = {"residual", "residual + tangent (assembled)", "blocklu numeric factorisation"};
  for (int k = 0; k < 3; ++k)
    std::printf("| %s | %.3f ms | %.3f ms | %.2fx |\n", names[k], t[0][k], t[1][k], t[0][k] / t[1][k]);
  const double w1 = t[0][1] + t[0][2], w2 = t[1][1] + t[1][2];
  std::printf("| tangent + factorisation (one full Newton iteration, without the solve) | %.3f ms | %.3f ms | %.2fx |\n",
              w1, w2, w1 / w2);
}

}  // namespace

int main(int argc, char** argv) {
  const int reps = argc > 1 ? std::max(3, std::atoi(argv[1])) : 31;
  std::printf("## Fast paths: before / after (bench_fast_paths, median of %d, CPU time of one thread)\n", reps);
  ElementPaths(reps);
  SymbolicReuse(reps);
  Energies(reps);
  ModifiedNewton();
  Threads(reps);
  return 0;
}
