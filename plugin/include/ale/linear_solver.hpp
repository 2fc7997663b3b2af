// Sparse direct solvers for the Newton iteration matrices, behind one interface. The
// symbolic analysis is kept while the sparsity pattern is unchanged (pattern_version);
// only the numeric factorisation is repeated.
#pragma once

#include <memory>
#include <string>

#include "ale/dae_system.hpp"

namespace ale {

enum class LinearSolverKind {
  kAuto,       ///< CHOLMOD supernodal LLᵀ for symmetric positive definite matrices, else SparseLU
  kUmfpack,    ///< SuiteSparse UMFPACK (unsymmetric multifrontal LU)
  kKlu,        ///< SuiteSparse KLU (circuit-style LU, BTF ordering)
  kSparseLU,   ///< Eigen's SparseLU (supernodal LU, no SuiteSparse): default of the solvers
  kCholmod,    ///< SuiteSparse CHOLMOD LDLᵀ: symmetric matrices only (no ALE terms, no non-symmetric loads)
  /// Block-tridiagonal LU over the level sets of a breadth-first search of the matrix graph
  /// (for a beam: one level per node layer, the end plate and its multipliers the last levels);
  /// dense partial-pivoting LU of each diagonal block, no fill outside the blocks. For a matrix
  /// the caller says is symmetric (Factorize's `symmetric`: a symmetric tangent without
  /// multipliers) a block Cholesky of its lower triangle instead, half the work, and the LU if a
  /// block is not positive definite. Falls back to SparseLU when a level is wider than 512 or a
  /// diagonal block is numerically singular.
  kBlockLU,
};

/// Parses "auto", "umfpack", "klu", "sparselu", "cholmod", "blocklu"; throws ale::InvalidArgument otherwise.
LinearSolverKind ParseLinearSolverKind(const std::string& name);
const char* LinearSolverName(LinearSolverKind kind);

class LinearSolver {
 public:
  explicit LinearSolver(LinearSolverKind kind = LinearSolverKind::kAuto);
  ~LinearSolver();
  LinearSolver(const LinearSolver&) = delete;
  LinearSolver& operator=(const LinearSolver&) = delete;

  /// Factorises A (symbolic analysis only when `pattern_version` differs from the last one).
  /// `symmetric` tells kAuto and kBlockLU that A is symmetric (they then try Cholesky and fall
  /// back to LU when A is not positive definite). Returns false if the matrix is numerically singular.
  bool Factorize(const SparseMatrix& A, int pattern_version, bool symmetric = false);
  /// The backend the last factorisation used (kAuto resolves to kCholmod... or kSparseLU).
  const char* last_backend() const { return last_backend_; }
  /// Solves A x = b with the last factorisation.
  Eigen::VectorXd Solve(const Eigen::VectorXd& b) const;

  LinearSolverKind kind() const { return kind_; }
  /// Threads of the numeric factorisation (blocklu: the two halves of its twisted elimination
  /// run concurrently with 2 or more; the other backends ignore it). The result does not depend
  /// on it.
  void set_threads(int threads) { threads_ = threads < 1 ? 1 : threads; }
  int threads() const { return threads_; }
  long symbolic_count() const { return symbolic_count_; }
  long numeric_count() const { return numeric_count_; }

 private:
  struct Impl;
  LinearSolverKind kind_;
  std::unique_ptr<Impl> impl_;
  int version_ = -1, chol_version_ = -1, threads_ = 1;
  long symbolic_count_ = 0, numeric_count_ = 0;
  bool used_cholesky_ = false, used_block_ = false;
  const char* last_backend_ = "none";
};

}  // namespace ale
