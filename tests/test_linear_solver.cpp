// ale::LinearSolver backends on the iteration matrices of the paper's examples: the block-
// tridiagonal LU (kBlockLU) against Eigen's SparseLU, and its fallback.
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
#include <random>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <string>

#include "ale/constraints.hpp"
#include "ale/generalized_alpha.hpp"
#include "ale/linear_solver.hpp"
#include "ale/loads.hpp"
#include "ale/model.hpp"
#include "ale/newton.hpp"
#include "ale/static_solver.hpp"
#include "../plugin/src/block_tridiagonal_lu.hpp"
#include "../plugin/src/dense_block.hpp"

namespace {

using ale::LinearSolverKind;
using ale::SparseMatrix;

ale::Placement AlongX() {
  ale::Placement pl;
  pl.R.col(0) = ale::Vec3::UnitY();
  pl.R.col(1) = ale::Vec3::UnitZ();
  pl.R.col(2) = ale::Vec3::UnitX();
  return pl;
}

void AddBeam(ale::Model* m, double L, double s, int elements, const ale::Material& mat) {
  ale::BoxMeshSpec ms;
  ms.length = L;
  ms.width = s;
  ms.height = s;
  ms.elements = elements;
  ms.placement = AlongX();
  ale::BodyOptions bo;
  bo.material = mat;
  m->AddBody(ms, bo);
}

// The seed's pendulum (0.5 m, 0.1 m square, E = 2e6, ν = 0.3, ρ = 7800), hinged at the two
// nodes of its root's top edge.
void AddPendulum(ale::Model* m, int elements) {
  AddBeam(m, 0.5, 0.1, elements, {2e6, 0.3, 7800});
  const ale::BoxMesh& mesh = m->mesh(0);
  m->PinNode(0, mesh.node(0, mesh.ny(), 0));
  m->PinNode(0, mesh.node(mesh.nx(), mesh.ny(), 0));
}

// Helix set-up (seed §4.1) with 12 elements, loaded to 3 % of the paper's loads: clamped root,
// rigid end plate (multipliers), moment fixed in space (non-symmetric tangent).
void MakeHelix(ale::Model* m, Eigen::VectorXd* mu_out) {
  const double L = 10, s = 0.01, f = 0.03;
  AddBeam(m, L, s, 12, {1.2e11, 0.0, 7850});
  m->ClampLayer(0, 0);
  m->AddLoad(std::make_unique<ale::PointForce>(*m, 0, ale::Vec3(0.5 * s, 0.5 * s, L), ale::Vec3(0, 0, 50 * f)));
  auto plate = ale::RigidPlate::Attach(m, 0, m->mesh(0).num_layers() - 1);
  m->AddLoad(std::make_unique<ale::PlateMoment>(plate->directors_index(), ale::Vec3(0, 0, 200 * M_PI * f)));
  m->AddConstraint(std::move(plate));
  m->Finalize();
  ale::StaticOptions so;
  so.load_steps = 6;
  ASSERT_TRUE(ale::SolveStatic(*m, so).converged);
  // The equilibrium's multipliers, from r(q, 0) + Φ_qᵀ μ = 0 (least squares): with μ = 0 the
  // plate's massless directors would keep only the skew load stiffness of the moment, and the
  // matrix would be singular (solutions then differ by round-off between builds).
  const int n = m->num_unknowns(), nm = m->num_multipliers();
  Eigen::VectorXd q, v, a, r, phi;
  m->GetState(&q, &v, &a);
  SparseMatrix A;
  double scale;
  m->Evaluate(0.0, q, v, a, Eigen::VectorXd::Zero(nm), 0.0, 0.0, 1.0, &r, &phi, &A, &scale);
  const Eigen::MatrixXd G = Eigen::MatrixXd(A).block(n, 0, nm, n);
  *mu_out = (G * G.transpose()).ldlt().solve(-G * r);
  ASSERT_LT((r + G.transpose() * *mu_out).norm(), 1e-6 * r.norm() + 1e-8);
}

Eigen::VectorXd Solve(LinearSolverKind kind, const SparseMatrix& A0, int n, const Eigen::VectorXd& b, bool symmetric,
                      std::string* backend) {
  SparseMatrix A = A0;
  ale::KktSolver kkt(kind);
  EXPECT_TRUE(kkt.Factorize(&A, n, 1, symmetric));
  *backend = kkt.linear_solver().last_backend();
  return kkt.Solve(b);
}

TEST(BlockLU, MatchesSparseLUOnTheHelixKktMatrix) {
  ale::Model m;
  Eigen::VectorXd mu;
  MakeHelix(&m, &mu);
  const int n = m.num_unknowns(), nm = m.num_multipliers();
  ASSERT_GT(nm, 0);
  Eigen::VectorXd q, v, a, r, phi;
  m.GetState(&q, &v, &a);
  SparseMatrix A;
  double scale;
  m.Evaluate(0.0, q, v, a, mu, 0.0, 0.0, 1.0, &r, &phi, &A, &scale);
  std::mt19937 gen(7);
  std::normal_distribution<double> N01;
  Eigen::VectorXd b(n + nm);
  for (int i = 0; i < b.size(); ++i) b[i] = N01(gen);
  std::string be_block, be_lu;
  const Eigen::VectorXd x_block = Solve(LinearSolverKind::kBlockLU, A, n, b, false, &be_block);
  const Eigen::VectorXd x_lu = Solve(LinearSolverKind::kSparseLU, A, n, b, false, &be_lu);
  EXPECT_EQ(be_block, "blocklu") << "the block LU fell back to " << be_block;
  EXPECT_EQ(be_lu, "sparselu");
  // The slender helix's KKT matrix is ill-conditioned (axial vs bending stiffness, soft
  // directions of compliance ~1e10): two backward-stable solvers then agree only to cond·ε in
  // x, so the criterion is the normwise backward error ‖Ax − b‖ / (‖A‖‖x‖ + ‖b‖), which must be
  // at round-off for both. measured: blocklu 4.5e-22, sparselu 4.1e-24; forward difference 9.6e-9
  const double nA = A.norm();
  const auto backward = [&](const Eigen::VectorXd& x) { return (A * x - b).norm() / (nA * x.norm() + b.norm()); };
  std::printf("backward error: blocklu %.2e, sparselu %.2e; |x_blocklu - x_sparselu| / |x| = %.2e\n",
              backward(x_block), backward(x_lu), (x_block - x_lu).norm() / x_lu.norm());
  EXPECT_LT(backward(x_block), 1e-14);
  EXPECT_LT(backward(x_lu), 1e-14);
  EXPECT_LT((x_block - x_lu).norm(), 1e-6 * x_lu.norm());
}

TEST(BlockLU, MatchesSparseLUOnThePendulumIterationMatrix) {
  ale::Model m;
  AddPendulum(&m, 6);
  m.SetGravity({0, 0, -9.81});
  m.Finalize();
  ale::GeneralizedAlphaOptions o;
  ale::GeneralizedAlpha ga(m, o);
  ga.Initialize(0.0);
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(ga.Step(1e-3).ok);
  const int n = m.num_unknowns();
  Eigen::VectorXd q, v, a, r, phi, lam;
  m.GetState(&q, &v, &a);
  SparseMatrix A;
  m.Evaluate(0.02, q, v, a, lam, 1.0, 1e-3, 2.5e-7, &r, &phi, &A, nullptr);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, -1.0, 2.0);
  std::string be_block, be_lu;
  const Eigen::VectorXd x_block = Solve(LinearSolverKind::kBlockLU, A, n, b, true, &be_block);
  const Eigen::VectorXd x_lu = Solve(LinearSolverKind::kSparseLU, A, n, b, true, &be_lu);
  EXPECT_EQ(be_block, "blocklu-cholesky");  // symmetric positive definite: the block Cholesky
  // Two backward-stable solvers agree in x only to κ·ε, and κ₂ of this iteration matrix
  // (symmetric positive definite: mass + h²β·stiffness) is 1.1e6, so κ·ε = 2.4e-10: the former
  // fixed bound 1e-11 was below that worst case (it passed by a margin of 130, the measured
  // difference being 7.6e-14 with AVX2 and SSE2 alike). As for the helix matrix above: the
  // backward error at round-off for both, and the forward difference within 10 κ ε.
  const Eigen::MatrixXd Ad(A);
  const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Ad, Eigen::EigenvaluesOnly).eigenvalues();
  ASSERT_GT(ev.minCoeff(), 0.0) << "not positive definite";
  const double kappa = ev.maxCoeff() / ev.minCoeff(), eps = std::numeric_limits<double>::epsilon();
  const double nA = A.norm();
  const auto backward = [&](const Eigen::VectorXd& x) { return (A * x - b).norm() / (nA * x.norm() + b.norm()); };
  std::printf("pendulum matrix: kappa %.2e; backward error blocklu %.2e, sparselu %.2e; |x_blocklu - x_sparselu| / |x| = "
              "%.2e (10 kappa eps = %.2e)\n",
              kappa, backward(x_block), backward(x_lu), (x_block - x_lu).norm() / x_lu.norm(), 10 * kappa * eps);
  EXPECT_LT(backward(x_block), 1e-14);
  EXPECT_LT(backward(x_lu), 1e-14);
  EXPECT_LT((x_block - x_lu).norm(), 10 * kappa * eps * x_lu.norm());
}

TEST(BlockLU, SolvesDisconnectedAndGeneralPatterns) {
  // Two uncoupled chains with random couplings inside a band, plus an isolated unknown.
  const int N = 61;
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  ale::Triplets t;
  for (int i = 0; i < N; ++i) {
    t.emplace_back(i, i, 8.0 + U(gen));
    if (i == 30) continue;  // isolated
    for (int d = 1; d <= 3; ++d) {
      const int j = i + d;
      if (j >= N || (i < 30) != (j < 30) || j == 30) continue;
      t.emplace_back(i, j, U(gen));
      t.emplace_back(j, i, U(gen));
    }
  }
  SparseMatrix A(N, N);
  A.setFromTriplets(t.begin(), t.end());
  A.makeCompressed();
  const Eigen::VectorXd x0 = Eigen::VectorXd::LinSpaced(N, 1.0, 3.0);
  const Eigen::VectorXd b = A * x0;
  ale::LinearSolver s(LinearSolverKind::kBlockLU);
  ASSERT_TRUE(s.Factorize(A, 1));
  EXPECT_STREQ(s.last_backend(), "blocklu");
  EXPECT_LT((s.Solve(b) - x0).lpNorm<Eigen::Infinity>(), 1e-12);
  // Same pattern, new values: numeric factorisation only.
  A *= 2.0;
  ASSERT_TRUE(s.Factorize(A, 1));
  EXPECT_EQ(s.symbolic_count(), 1);
  EXPECT_LT((s.Solve(b) - 0.5 * x0).lpNorm<Eigen::Infinity>(), 1e-12);
}

TEST(BlockLU, PivotsAZeroDiagonalTogetherWithItsNeighbours) {
  // [0 1; 1 0]: unknown 1 (zero diagonal, like a multiplier) joins the level of unknown 0.
  ale::Triplets t = {{0, 0, 0.0}, {0, 1, 1.0}, {1, 0, 1.0}, {1, 1, 0.0}};
  SparseMatrix A(2, 2);
  A.setFromTriplets(t.begin(), t.end());
  A.makeCompressed();
  ale::LinearSolver s(LinearSolverKind::kBlockLU);
  ASSERT_TRUE(s.Factorize(A, 1));
  EXPECT_STREQ(s.last_backend(), "blocklu");
  const Eigen::VectorXd x = s.Solve(Eigen::Vector2d(2.0, 3.0));
  EXPECT_NEAR(x[0], 3.0, 1e-14);
  EXPECT_NEAR(x[1], 2.0, 1e-14);
}

TEST(BlockLU, FallsBackToSparseLUOnASingularSchurComplement) {
  // [1 1 0; 1 1 1; 0 1 1] (det = −1): levels {0}, {1}, {2}; S_1 = 1 − 1·1 = 0.
  ale::Triplets t = {{0, 0, 1.0}, {0, 1, 1.0}, {1, 0, 1.0}, {1, 1, 1.0}, {1, 2, 1.0}, {2, 1, 1.0}, {2, 2, 1.0}};
  SparseMatrix A(3, 3);
  A.setFromTriplets(t.begin(), t.end());
  A.makeCompressed();
  ale::LinearSolver s(LinearSolverKind::kBlockLU);
  ASSERT_TRUE(s.Factorize(A, 1));
  EXPECT_STREQ(s.last_backend(), "sparselu");
  const Eigen::Vector3d x0(1.0, -2.0, 3.0);
  const Eigen::VectorXd b = A * Eigen::VectorXd(x0);
  EXPECT_LT((s.Solve(b) - Eigen::VectorXd(x0)).lpNorm<Eigen::Infinity>(), 1e-14);
}

TEST(BlockLU, TwistedEliminationIsExactAndTheSameForAnyThreadCount) {
  // A non-symmetric band matrix of 300 unknowns (bandwidth 3: 100 levels of 3): eliminated from
  // both ends towards the middle level, in one thread or two (one half each). The solution is
  // A⁻¹ b to round-off, and the two thread counts agree bit for bit.
  const int N = 300;
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  ale::Triplets t;
  for (int i = 0; i < N; ++i) {
    t.emplace_back(i, i, 8.0 + U(gen));
    for (int d = 1; d <= 3 && i + d < N; ++d) {
      t.emplace_back(i, i + d, U(gen));
      t.emplace_back(i + d, i, U(gen));
    }
  }
  SparseMatrix A(N, N);
  A.setFromTriplets(t.begin(), t.end());
  A.makeCompressed();
  const Eigen::VectorXd x0 = Eigen::VectorXd::LinSpaced(N, -1.0, 2.0);
  const Eigen::VectorXd b = A * x0;
  ale::LinearSolver one(LinearSolverKind::kBlockLU), two(LinearSolverKind::kBlockLU);
  two.set_threads(2);
  ASSERT_TRUE(one.Factorize(A, 1));
  ASSERT_TRUE(two.Factorize(A, 1));
  EXPECT_STREQ(one.last_backend(), "blocklu");
  EXPECT_STREQ(two.last_backend(), "blocklu");
  const Eigen::VectorXd x1 = one.Solve(b), x2 = two.Solve(b);
  EXPECT_LT((x1 - x0).lpNorm<Eigen::Infinity>(), 1e-12);
  EXPECT_EQ((x1 - x2).lpNorm<Eigen::Infinity>(), 0.0);
  // And against Eigen's dense LU of the same matrix.
  const Eigen::VectorXd xd = Eigen::MatrixXd(A).partialPivLu().solve(b);
  EXPECT_LT((x1 - xd).lpNorm<Eigen::Infinity>(), 1e-12);
}

TEST(BlockLU, FallsBackWhenTheBottomEliminationMeetsASingularBlock) {
  // Tridiagonal, 9 levels of one unknown: diagonal 4 except the last two (1), off-diagonals 1.
  // From the bottom T_8 = 1 and T_7 = 1 − 1·1/1 = 0: the twisted elimination stops there (a
  // top-down chain would not: its last pivots are −0.37 and 0.73) and the solver falls back to
  // SparseLU, which solves the non-singular matrix.
  const int N = 9;
  ale::Triplets t;
  for (int i = 0; i < N; ++i) {
    t.emplace_back(i, i, i >= N - 2 ? 1.0 : 4.0);
    if (i + 1 < N) t.emplace_back(i, i + 1, 1.0), t.emplace_back(i + 1, i, 1.0);
  }
  SparseMatrix A(N, N);
  A.setFromTriplets(t.begin(), t.end());
  A.makeCompressed();
  ale::LinearSolver s(LinearSolverKind::kBlockLU);
  ASSERT_TRUE(s.Factorize(A, 1));
  EXPECT_STREQ(s.last_backend(), "sparselu");
  const Eigen::VectorXd x0 = Eigen::VectorXd::LinSpaced(N, 1.0, 2.0);
  EXPECT_LT((s.Solve(A * x0) - x0).lpNorm<Eigen::Infinity>(), 1e-13);
}

// A symmetric band matrix of 300 unknowns (bandwidth 3: 100 levels of 3), diagonal `d` ± 1,
// off-diagonals in [−1, 1].
SparseMatrix SymmetricBand(double d, unsigned seed) {
  const int N = 300;
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  ale::Triplets t;
  for (int i = 0; i < N; ++i) {
    t.emplace_back(i, i, (i % 2 ? d : std::abs(d)) + U(gen));
    for (int k = 1; k <= 3 && i + k < N; ++k) {
      const double a = U(gen);
      t.emplace_back(i, i + k, a);
      t.emplace_back(i + k, i, a);
    }
  }
  SparseMatrix A(N, N);
  A.setFromTriplets(t.begin(), t.end());
  A.makeCompressed();
  return A;
}

TEST(BlockLU, SymmetricPositiveDefiniteTakesTheBlockCholeskyTheSameForAnyThreadCount) {
  // Told symmetric, the twisted elimination factorises C Cᵀ (lower triangles only): A⁻¹ b to
  // round-off, bit for bit the same in one thread and two.
  const SparseMatrix A = SymmetricBand(8.0, 5);
  const Eigen::VectorXd x0 = Eigen::VectorXd::LinSpaced(A.rows(), -1.0, 2.0);
  const Eigen::VectorXd b = A * x0;
  ale::LinearSolver one(LinearSolverKind::kBlockLU), two(LinearSolverKind::kBlockLU);
  two.set_threads(2);
  ASSERT_TRUE(one.Factorize(A, 1, true));
  ASSERT_TRUE(two.Factorize(A, 1, true));
  EXPECT_STREQ(one.last_backend(), "blocklu-cholesky");
  EXPECT_STREQ(two.last_backend(), "blocklu-cholesky");
  const Eigen::VectorXd x1 = one.Solve(b), x2 = two.Solve(b);
  EXPECT_LT((x1 - x0).lpNorm<Eigen::Infinity>(), 1e-12);
  EXPECT_EQ((x1 - x2).lpNorm<Eigen::Infinity>(), 0.0);
  // Not told symmetric: the blocks are exactly symmetric, so still the Cholesky ...
  ASSERT_TRUE(one.Factorize(A, 1, false));
  EXPECT_STREQ(one.last_backend(), "blocklu-cholesky");
  EXPECT_EQ((one.Solve(b) - x1).lpNorm<Eigen::Infinity>(), 0.0);
  // ... and the LU once they are not (one coupling entry changed by 1e-12 of itself).
  SparseMatrix B = A;
  B.coeffRef(150, 151) *= 1.0 + 1e-12;
  ASSERT_TRUE(one.Factorize(B, 1, false));
  EXPECT_STREQ(one.last_backend(), "blocklu");
  const Eigen::VectorXd bB = B * x0;
  EXPECT_LT((one.Solve(bB) - x0).lpNorm<Eigen::Infinity>(), 1e-12);
}

TEST(BlockLU, ExactlySymmetricLevelsOfTheHelixTakeTheCholesky) {
  // The helix's KKT matrix is symmetric except at its end plate (the moment fixed in space):
  // the levels of the sweep from the clamp take the symmetric factorisation, those from the
  // plate on the LU; the twisted elimination's middle sits a third of the chain from the plate.
  ale::Model m;
  Eigen::VectorXd mu;
  MakeHelix(&m, &mu);
  Eigen::VectorXd q, v, a, r, phi;
  m.GetState(&q, &v, &a);
  SparseMatrix A;
  double scale;
  m.Evaluate(0.0, q, v, a, mu, 0.0, 0.0, 1.0, &r, &phi, &A, &scale);
  // scaled as KktSolver scales it (multiplier rows and columns by the mean |diagonal|)
  const int n = m.num_unknowns();
  const double s = A.diagonal().head(n).cwiseAbs().mean();
  for (int col = 0; col < A.cols(); ++col)
    for (SparseMatrix::InnerIterator it(A, col); it; ++it) {
      if (col >= n) it.valueRef() *= s;
      if (it.row() >= n) it.valueRef() *= s;
    }
  ale::detail::BlockTridiagonalLU lu;
  ASSERT_TRUE(lu.Analyze(A));
  ASSERT_TRUE(lu.Factorize(A, 1, false));
  // The sweep from the plate takes the LU on every level: it is given a third of the chain.
  const int K = lu.num_levels();
  EXPECT_LT(lu.cholesky_levels(), K);
  EXPECT_GE(lu.cholesky_levels(), (2 * K) / 3 - 1);
  EXPECT_TRUE(lu.middle_level() == (2 * (K - 1) + 1) / 3 || lu.middle_level() == K / 3) << lu.middle_level();
  ale::detail::BlockTridiagonalLU two;
  ASSERT_TRUE(two.Analyze(A));
  ASSERT_TRUE(two.Factorize(A, 2, false));
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(A.rows(), -1.0, 1.0);
  const Eigen::VectorXd x = lu.Solve(b);
  EXPECT_LT((A * x - b).norm() / (A.norm() * x.norm() + b.norm()), 1e-14);
  EXPECT_EQ((x - two.Solve(b)).lpNorm<Eigen::Infinity>(), 0.0);
}

TEST(BlockLU, SymmetricIndefiniteLevelsTakeTheSymmetricFactorisation) {
  // Diagonal +8 / −8 alternating: symmetric, non-singular, not definite. The levels take
  // C S Cᵀ (LDLᵀ without pivoting), not the LU: A⁻¹ b to round-off, the same in two threads.
  const SparseMatrix A = SymmetricBand(-8.0, 6);
  const Eigen::VectorXd x0 = Eigen::VectorXd::LinSpaced(A.rows(), 1.0, 3.0);
  const Eigen::VectorXd b = A * x0;
  ale::LinearSolver s(LinearSolverKind::kBlockLU), two(LinearSolverKind::kBlockLU);
  two.set_threads(2);
  ASSERT_TRUE(s.Factorize(A, 1, true));
  ASSERT_TRUE(two.Factorize(A, 1, true));
  EXPECT_STREQ(s.last_backend(), "blocklu");  // not "blocklu-cholesky": the matrix is indefinite
  const Eigen::VectorXd x = s.Solve(b);
  EXPECT_LT((x - x0).lpNorm<Eigen::Infinity>(), 1e-12);
  EXPECT_EQ((x - two.Solve(b)).lpNorm<Eigen::Infinity>(), 0.0);
  ale::detail::BlockTridiagonalLU lu;
  ASSERT_TRUE(lu.Analyze(A));
  ASSERT_TRUE(lu.Factorize(A, 1, true));
  EXPECT_EQ(lu.cholesky_levels(), lu.num_levels());
  EXPECT_GT(lu.indefinite_levels(), lu.num_levels() / 2);
}

TEST(BlockLU, ALevelTheSymmetricFactorisationCannotTakeGoesToTheLUAndTheNextOnesBack) {
  // A chain of 60 pairs of unknowns (each pair coupled to itself and to the neighbouring pairs),
  // symmetric positive definite except pair 30: diagonal 1e-10, coupling 1 between its two
  // unknowns, 1e-8 to its neighbours. Without pivoting its factor would grow by 1e10: that level
  // takes the partial-pivoting LU, and since its Schur update is still symmetric, the levels
  // after it take the Cholesky again.
  const int P = 60, N = 2 * P;
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  ale::Triplets t;
  for (int p = 0; p < P; ++p) {
    const bool bad = p == 30;
    t.emplace_back(2 * p, 2 * p, bad ? 1e-10 : 10.0 + U(gen));
    t.emplace_back(2 * p + 1, 2 * p + 1, bad ? 1e-10 : 10.0 + U(gen));
    const double c = bad ? 1.0 : U(gen);
    t.emplace_back(2 * p, 2 * p + 1, c);
    t.emplace_back(2 * p + 1, 2 * p, c);
    if (p + 1 < P)
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) {
          const double a = (bad || p + 1 == 30) ? 1e-8 : U(gen);
          t.emplace_back(2 * p + i, 2 * p + 2 + j, a);
          t.emplace_back(2 * p + 2 + j, 2 * p + i, a);
        }
  }
  SparseMatrix A(N, N);
  A.setFromTriplets(t.begin(), t.end());
  A.makeCompressed();
  const Eigen::VectorXd x0 = Eigen::VectorXd::LinSpaced(N, -1.0, 2.0);
  const Eigen::VectorXd b = A * x0;
  for (const bool hint : {true, false}) {
    ale::detail::BlockTridiagonalLU one, two;
    ASSERT_TRUE(one.Analyze(A));
    ASSERT_TRUE(two.Analyze(A));
    ASSERT_TRUE(one.Factorize(A, 1, hint));
    ASSERT_TRUE(two.Factorize(A, 2, hint));
    EXPECT_LT(one.cholesky_levels(), one.num_levels());      // the bad pair's level: LU
    EXPECT_GE(one.cholesky_levels(), one.num_levels() - 2);  // (and at most the middle with it)
    const Eigen::VectorXd x1 = one.Solve(b);
    // The bad level's condition (1e10 between its pivots) bounds the accuracy.
    EXPECT_LT((A * x1 - b).norm() / b.norm(), 1e-13);
    EXPECT_EQ((x1 - two.Solve(b)).lpNorm<Eigen::Infinity>(), 0.0);
  }
}

TEST(DenseBlock, SignedCholeskyFactorsIndefiniteBlocksAndIsTheCholeskyOnDefiniteOnes) {
  std::mt19937 gen(17);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (const int n : {3, 13, 48, 59}) {
    Eigen::MatrixXd A(n, n);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i <= j; ++i) A(i, j) = A(j, i) = U(gen);
    // Indefinite: A = C S Cᵀ to round-off, and the signs are its inertia (Sylvester's law).
    Eigen::MatrixXd M = A;
    for (int i = 0; i < n; ++i) M(i, i) += (i % 3 == 0 ? -4.0 : 4.0);
    Eigen::MatrixXd F = M;
    std::vector<double> sign(n);
    int negative = -1;
    ASSERT_TRUE(ale::detail::dense::SignedCholesky(n, F.data(), n, sign.data(), &negative)) << n;
    const Eigen::MatrixXd C = F.triangularView<Eigen::Lower>();
    const Eigen::VectorXd S = Eigen::Map<const Eigen::VectorXd>(sign.data(), n);
    EXPECT_LT((C * S.asDiagonal() * C.transpose() - M).norm() / M.norm(), 1e-13) << n;  // n ε, modest growth
    const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M).eigenvalues();
    EXPECT_EQ(negative, (ev.array() < 0.0).count()) << n;
    EXPECT_EQ(negative, (S.array() < 0.0).count()) << n;
    // Definite: no negative sign, and the Cholesky factor (Eigen's LLT to round-off).
    Eigen::MatrixXd P = A * A.transpose() + Eigen::MatrixXd::Identity(n, n);
    Eigen::MatrixXd F1 = P;
    ASSERT_TRUE(ale::detail::dense::SignedCholesky(n, F1.data(), n, sign.data(), &negative));
    EXPECT_EQ(negative, 0);
    const Eigen::MatrixXd C1 = F1.triangularView<Eigen::Lower>();
    const Eigen::MatrixXd L = P.llt().matrixL();
    EXPECT_LT((C1 - L).lpNorm<Eigen::Infinity>() / L.lpNorm<Eigen::Infinity>(), 1e-14) << n;
  }
  // A zero pivot, and a pivot so small that the factor would grow beyond kMaxGrowth: refused.
  Eigen::Matrix2d Z;
  Z << 0.0, 1.0, 1.0, 0.0;
  std::vector<double> sign(2);
  int negative = 0;
  EXPECT_FALSE(ale::detail::dense::SignedCholesky(2, Z.data(), 2, sign.data(), &negative));
  Z << 1e-8, 1.0, 1.0, 1.0;  // C(1, 0)² = 1e8 > 1e6 × max diagonal
  EXPECT_FALSE(ale::detail::dense::SignedCholesky(2, Z.data(), 2, sign.data(), &negative));
}

TEST(BlockLU, LevelsAreTheNodeLayersOfABeam) {
  // A search from the root's first coordinate would put the rest of the root layer into the
  // next layer's level (1, 89, 48, ...); the levels are the node layers instead: the root
  // layer's 42 unknowns (two pinned nodes), then 48 per layer.
  ale::Model m;
  AddPendulum(&m, 8);
  m.Finalize();
  Eigen::VectorXd q, v, a, r, phi;
  m.GetState(&q, &v, &a);
  SparseMatrix A;
  double scale;
  m.Evaluate(0.0, q, v, a, Eigen::VectorXd(), 1.0, 0.0, 1e-6, &r, &phi, &A, &scale);
  ale::detail::BlockTridiagonalLU lu;
  ASSERT_TRUE(lu.Analyze(A));
  EXPECT_EQ(lu.num_levels(), 9);
  EXPECT_EQ(lu.max_level(), 48);
  ASSERT_TRUE(lu.Factorize(A, 1, m.symmetric_tangent()));
  EXPECT_TRUE(lu.cholesky());
  const Eigen::VectorXd x0 = Eigen::VectorXd::LinSpaced(A.rows(), -1.0, 1.0);
  const Eigen::VectorXd b = A * x0;
  const Eigen::VectorXd xd = Eigen::MatrixXd(A).partialPivLu().solve(b);
  EXPECT_LT((lu.Solve(b) - xd).norm(), 1e-9 * xd.norm());
}

TEST(LinearSolver, ParsesBlockLU) {
  EXPECT_EQ(ale::ParseLinearSolverKind("blocklu"), LinearSolverKind::kBlockLU);
  EXPECT_STREQ(ale::LinearSolverName(LinearSolverKind::kBlockLU), "blocklu");
}

}  // namespace
