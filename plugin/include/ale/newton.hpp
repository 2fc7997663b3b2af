// Shared pieces of the Newton-based solvers: tolerances and the scaled KKT solve.
#pragma once

#include "ale/dae_system.hpp"
#include "ale/linear_solver.hpp"

namespace ale {

struct NewtonOptions {
  int max_iterations = 25;
  double residual_tol = 1e-8;     ///< ‖r‖ ≤ tol · (force scale of the system)
  double increment_tol = 1e-9;    ///< ‖Δq‖∞ ≤ tol · (1 + ‖q‖∞)
  double constraint_tol = 1e-10;  ///< ‖Φ‖∞ [m]
  /// Eigen's SparseLU: the fastest refactorisation measured here (helix KKT n = 4812: 11 ms vs
  /// KLU 29 ms, UMFPACK 84 ms; pendulum, 8 elements: 2.6 ms per step vs 3.0 ms with kAuto's
  /// CHOLMOD LLᵀ on Debian's reference BLAS).
  LinearSolverKind linear_solver = LinearSolverKind::kSparseLU;
  /// Reuse the factorised iteration matrix for this many iterations before refactorising
  /// (1 = full Newton). A modified Newton that stalls refactorises automatically.
  int reuse_tangent = 1;
  /// Backtracking line search on ‖r‖² + (w‖Φ‖)² (statics). Off by default: on slender beams
  /// (helix) it found no decrease within 4 halvings and only added residual evaluations.
  bool line_search = false;
  /// Mixed-stress ("MIP") Newton (Magisano, Leonetti & Garcea, CMAME 2017; DaeSystem::
  /// SetTangentIncrement): the geometric stiffness of each tangent comes from the stress of the
  /// strain linearised along the last increment. Same solution; far fewer iterations on slender
  /// structures in large rotation, whose linear increments stretch the stiff axial direction.
  /// Full Newton only: with reuse_tangent > 1 the standard tangent is used.
  bool mixed_tangent = false;
  void Validate() const;
};

/// Solves the KKT systems [A11 A12; A21 0] of the solvers with the multiplier rows and columns
/// scaled by the mean |diagonal| of A11, so that constraint rows (of order 1) and stiffness
/// rows (of order EA/L) do not spoil the pivoting (cf. Bottasso, Bauchau & Cardona 2008).
class KktSolver {
 public:
  explicit KktSolver(LinearSolverKind kind) : solver_(kind) {}
  /// Factorises A (n unknowns, the rest multipliers); A is scaled in place. `symmetric`:
  /// the system's tangent is symmetric (Cholesky is tried when there are no multipliers).
  bool Factorize(SparseMatrix* A, int n, int pattern_version, bool symmetric = false);
  /// Solves for [Δq; Δλ] given the right-hand side [b_q; b_φ] (unscaled).
  Eigen::VectorXd Solve(const Eigen::VectorXd& b) const;
  const LinearSolver& linear_solver() const { return solver_; }
  void set_threads(int threads) { solver_.set_threads(threads); }

 private:
  LinearSolver solver_;
  int n_ = 0;
  double s_ = 1.0;
};

/// Convergence test shared by the solvers. The residual is accepted if either its norm
/// relative to the system's force scale is below residual_tol, or its Jacobi-scaled form
/// max_i |cK r_i / A_ii| (a displacement estimate, immune to the very different stiffness of
/// position and slope rows) is below residual_tol·(1 + ‖q‖∞); the increment and the
/// constraints must be small too. Round-off stagnation (increments 1e-6 below tolerance) ends
/// the iteration as converged.
struct NewtonCheck {
  double force_residual = 0.0;   ///< ‖r‖ / force scale
  double jacobi_residual = 0.0;  ///< max |cK r_i / A_ii| / (1 + ‖q‖∞)
  double constraint = 0.0;       ///< ‖Φ‖∞
  double increment = 1.0;        ///< ‖Δq‖∞ / (1 + ‖q‖∞) of the last increment
  /// The last increment was solved with a matrix formed at the iterate it started from. A
  /// stale matrix (modified Newton) can give tiny increments far from the solution, so the
  /// round-off-stagnation exit is taken only after a fresh one.
  bool fresh_matrix = true;
  bool Converged(const NewtonOptions& o, int iteration) const;
};

/// max_i |scale · r_i / A_ii| over the first n rows (rows with a zero diagonal use the mean).
double JacobiScaledResidual(const Eigen::VectorXd& diag, const Eigen::VectorXd& r, double scale);
/// The first n diagonal entries of A.
Eigen::VectorXd Diagonal(const SparseMatrix& A, int n);

/// True if every entry is finite.
bool AllFinite(const Eigen::VectorXd& x);

}  // namespace ale
