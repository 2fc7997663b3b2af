// Cost of one Newton iteration of the paper's examples, stage by stage: residual, residual +
// iteration matrix (assembly), and the numeric factorisation + solve of every sparse backend
// on the same matrix. The matrices are those of the real scenes at a deformed state:
//   pendulum (seed §4.2, 8 elements): generalized-α iteration matrix after 50 steps of 1 ms
//            (symmetric positive definite, no multipliers);
//   helix    (seed §4.1, 100 elements): static tangent with the rigid end plate's multipliers
//            at λ = 0.02 (non-symmetric: the moment fixed in space).
// Usage: bench_linear_solvers [repetitions]   (prints a Markdown table; times are medians)
#include <Eigen/CholmodSupport>
#include <Eigen/KLUSupport>
#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseLU>
#include <Eigen/UmfPackSupport>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include "ale/constraints.hpp"
#include "ale/linear_solver.hpp"
#include "ale/generalized_alpha.hpp"
#include "ale/loads.hpp"
#include "ale/model.hpp"
#include "ale/static_solver.hpp"

namespace {

using ale::SparseMatrix;
using Clock = std::chrono::steady_clock;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double ThreadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * ts.tv_sec + 1e-6 * ts.tv_nsec;
}

// Median over `reps` calls: CPU time of this thread (the machine is shared: wall time counts
// other processes' time slices), or wall time where threads are compared.
double TimeMs(int reps, const std::function<void()>& f, bool wall = false) {
  std::vector<double> t;
  for (int i = 0; i < reps; ++i) {
    const auto t0 = Clock::now();
    const double c0 = ThreadCpuMs();
    f();
    t.push_back(wall ? std::chrono::duration<double, std::milli>(Clock::now() - t0).count() : ThreadCpuMs() - c0);
  }
  return Median(t);
}

ale::Placement AlongX() {
  ale::Placement pl;
  pl.R.col(0) = ale::Vec3::UnitY();
  pl.R.col(1) = ale::Vec3::UnitZ();
  pl.R.col(2) = ale::Vec3::UnitX();
  return pl;
}

std::unique_ptr<ale::Model> Beam(double L, double s, int elements, const ale::Material& mat) {
  auto m = std::make_unique<ale::Model>();
  ale::BoxMeshSpec ms;
  ms.length = L;
  ms.width = s;
  ms.height = s;
  ms.elements = elements;
  ms.placement = AlongX();
  ale::BodyOptions bo;
  bo.material = mat;
  m->AddBody(ms, bo);
  return m;
}

struct Case {
  std::string name;
  std::unique_ptr<ale::Model> model;
  double cM = 0, cC = 0, cK = 1;
  Eigen::VectorXd lambda;
};

Case Pendulum(int elements) {
  Case c;
  c.name = "pendulum, " + std::to_string(elements) + " elements";
  c.model = Beam(0.5, 0.1, elements, {2e6, 0.3, 7800});
  ale::Model& m = *c.model;
  const ale::BoxMesh& mesh = m.mesh(0);
  m.PinNode(0, mesh.node(0, mesh.ny(), 0));
  m.PinNode(0, mesh.node(mesh.nx(), mesh.ny(), 0));
  m.SetGravity({0, 0, -9.81});
  m.Finalize();
  ale::GeneralizedAlphaOptions o;
  o.rho_inf = 1.0;
  ale::GeneralizedAlpha ga(m, o);
  ga.Initialize(0.0);
  for (int i = 0; i < 50; ++i) ga.Step(1e-3);
  const auto P = ale::GeneralizedAlphaParameters::FromRhoInf(1.0);
  const double h = 1e-3, beta_p = (1 - P.alpha_m) / (h * h * P.beta * (1 - P.alpha_f));
  c.cM = 1.0;
  c.cC = P.gamma / (h * P.beta) / beta_p;
  c.cK = 1.0 / beta_p;
  c.lambda = Eigen::VectorXd::Zero(0);
  return c;
}

Case Helix(int elements, double lambda) {
  Case c;
  c.name = "helix, " + std::to_string(elements) + " elements";
  const double L = 10, s = 0.01;
  c.model = Beam(L, s, elements, {1.2e11, 0.0, 7850});
  ale::Model& m = *c.model;
  m.ClampLayer(0, 0);
  m.AddLoad(std::make_unique<ale::PointForce>(m, 0, ale::Vec3(0.5 * s, 0.5 * s, L), ale::Vec3(0, 0, 50 * lambda)));
  auto plate = ale::RigidPlate::Attach(&m, 0, m.mesh(0).num_layers() - 1);
  m.AddLoad(std::make_unique<ale::PlateMoment>(plate->directors_index(), ale::Vec3(0, 0, 200 * M_PI * lambda)));
  m.AddConstraint(std::move(plate));
  m.Finalize();
  ale::StaticOptions so;
  so.load_steps = std::max(1, static_cast<int>(lambda * 1000));
  const auto res = ale::SolveStatic(m, so);
  if (!res.converged) std::fprintf(stderr, "helix statics: %s\n", res.message.c_str());
  c.lambda = Eigen::VectorXd::Zero(m.num_multipliers());
  return c;
}

template <class Solver>
void Row(const char* name, const SparseMatrix& A, const Eigen::VectorXd& b, int reps) {
  Solver s;
  const auto t0 = Clock::now();
  s.analyzePattern(A);
  const double t_an = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  s.factorize(A);
  if (s.info() != Eigen::Success) {
    std::printf("| %s | %.2f | failed | | |\n", name, t_an);
    return;
  }
  const double t_f = TimeMs(reps, [&] { s.factorize(A); });
  Eigen::VectorXd x;
  const double t_s = TimeMs(reps, [&] { x = s.solve(b); });
  const double err = (A * x - b).norm() / b.norm();
  std::printf("| %s | %.2f | %.3f | %.3f | %.1e |\n", name, t_an, t_f, t_s, err);
}

// ale::LinearSolver behind the interface Row expects (symbolic analysis on the first call).
template <ale::LinearSolverKind kKind>
struct AleSolver {
  ale::LinearSolver s{kKind};
  bool ok = false;
  void analyzePattern(const SparseMatrix& A) { ok = s.Factorize(A, 1); }
  void factorize(const SparseMatrix& A) { ok = s.Factorize(A, 1); }
  Eigen::ComputationInfo info() const { return ok ? Eigen::Success : Eigen::NumericalIssue; }
  Eigen::VectorXd solve(const Eigen::VectorXd& b) const { return s.Solve(b); }
};

void Run(Case& c, int reps) {
  ale::Model& m = *c.model;
  const int n = m.num_unknowns(), nm = m.num_multipliers();
  Eigen::VectorXd q, v, a, r, phi;
  m.GetState(&q, &v, &a);
  SparseMatrix A;
  double scale = 0;
  const double t_r = TimeMs(reps, [&] { m.Evaluate(0.0, q, v, a, c.lambda, c.cM, c.cC, c.cK, &r, &phi, nullptr, &scale); });
  const double t_ra = TimeMs(reps, [&] { m.Evaluate(0.0, q, v, a, c.lambda, c.cM, c.cC, c.cK, &r, &phi, &A, &scale); });
  // The solvers see the KKT matrix scaled as ale::KktSolver scales it.
  double sum = 0;
  for (int i = 0; i < n; ++i) sum += std::abs(A.coeff(i, i));
  const double s = nm ? sum / n : 1.0;
  for (int col = 0; col < A.cols(); ++col)
    for (SparseMatrix::InnerIterator it(A, col); it; ++it) {
      if (col >= n) it.valueRef() *= s;
      if (it.row() >= n) it.valueRef() *= s;
    }
  Eigen::VectorXd b = Eigen::VectorXd::Ones(n + nm);
  const bool sym = m.symmetric_tangent() && nm == 0;
  std::printf("\n### %s: n = %d unknowns + %d multipliers, %ld non-zeros, %s\n\n", c.name.c_str(), n, nm,
              static_cast<long>(A.nonZeros()), sym ? "symmetric positive definite" : "non-symmetric KKT");
  std::printf("residual only: %.3f ms; residual + iteration matrix: %.3f ms (%d elements, 1 thread)\n", t_r, t_ra,
              m.mesh(0).num_elements());
  {
    const double w_r = TimeMs(reps, [&] { m.Evaluate(0.0, q, v, a, c.lambda, c.cM, c.cC, c.cK, &r, &phi, nullptr, &scale); }, true);
    const double w_ra = TimeMs(reps, [&] { m.Evaluate(0.0, q, v, a, c.lambda, c.cM, c.cC, c.cK, &r, &phi, &A, &scale); }, true);
    m.SetThreads(2);
    SparseMatrix A2;
    const double t_r2 =
        TimeMs(reps, [&] { m.Evaluate(0.0, q, v, a, c.lambda, c.cM, c.cC, c.cK, &r, &phi, nullptr, &scale); }, true);
    const double t_ra2 =
        TimeMs(reps, [&] { m.Evaluate(0.0, q, v, a, c.lambda, c.cM, c.cC, c.cK, &r, &phi, &A2, &scale); }, true);
    m.SetThreads(1);
    std::printf("wall time, 1 → 2 threads: residual only %.3f → %.3f ms (%.2fx), residual + iteration matrix %.3f → "
                "%.3f ms (%.2fx)\n\n",
                w_r, t_r2, w_r / t_r2, w_ra, t_ra2, w_ra / t_ra2);
  }
  std::printf("| backend | analysis ms | numeric factorisation ms | solve ms | rel. residual |\n|---|---:|---:|---:|---:|\n");
  Row<AleSolver<ale::LinearSolverKind::kBlockLU>>("ale blocklu (block-tridiagonal LU of BFS levels)", A, b, reps);
  Row<Eigen::SparseLU<SparseMatrix, Eigen::COLAMDOrdering<int>>>("Eigen SparseLU, COLAMD", A, b, reps);
  Row<Eigen::SparseLU<SparseMatrix, Eigen::AMDOrdering<int>>>("Eigen SparseLU, AMD", A, b, reps);
  Row<Eigen::SparseLU<SparseMatrix, Eigen::NaturalOrdering<int>>>("Eigen SparseLU, natural", A, b, reps);
  Row<Eigen::KLU<SparseMatrix>>("KLU", A, b, reps);
  Row<Eigen::UmfPackLU<SparseMatrix>>("UMFPACK", A, b, reps);
  if (sym) {
    Row<Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower>>("CHOLMOD supernodal LLT", A, b, reps);
    Row<Eigen::CholmodSimplicialLLT<SparseMatrix, Eigen::Lower>>("CHOLMOD simplicial LLT", A, b, reps);
    Row<Eigen::CholmodSimplicialLDLT<SparseMatrix, Eigen::Lower>>("CHOLMOD simplicial LDLT", A, b, reps);
    Row<Eigen::SimplicialLLT<SparseMatrix, Eigen::Lower, Eigen::AMDOrdering<int>>>("Eigen SimplicialLLT, AMD", A, b, reps);
    Row<Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, Eigen::AMDOrdering<int>>>("Eigen SimplicialLDLT, AMD", A, b, reps);
    Row<Eigen::SimplicialLLT<SparseMatrix, Eigen::Lower, Eigen::NaturalOrdering<int>>>("Eigen SimplicialLLT, natural", A, b,
                                                                                       reps);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const int reps = argc > 1 ? std::atoi(argv[1]) : 21;
  std::printf("## Newton-iteration cost by stage (median of %d; CPU time of the thread unless marked wall)\n", reps);
  {
    Case c = Pendulum(8);
    Run(c, reps);
  }
  {
    Case c = Helix(100, 0.02);
    Run(c, std::max(3, reps / 3));
  }
  return 0;
}
