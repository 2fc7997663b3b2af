// Block-tridiagonal LU of a sparse matrix whose graph is "long and thin" (a beam of node layers).
//
// Analysis: a breadth-first search of the graph of A + Aᵀ from the first unknown (the root of
// the first body) sorts the unknowns into levels; by construction an entry (i, j) joins levels
// that differ by at most one, so in level order A is block tridiagonal with
//   A = [D_0 U_0; L_1 D_1 U_1; ...; L_K D_K].
// For a beam a level is one node layer (48 coordinates), and the end plate's multipliers and
// coordinates are the last levels. Numeric factorisation (block Thomas algorithm):
//   S_0 = D_0,  X_k = S_k⁻¹ U_k,  S_{k+1} = D_{k+1} − L_{k+1} X_k,
// with a dense partial-pivoting LU of every S_k: ≈ 4.7 n_k³ flop per level and no fill outside
// the blocks (a general sparse LU of the helix spends most of its time on symbolic work for the
// same band).
//
// Twisted order ("burn at both ends"): the chain is eliminated from both ends towards a middle
// level m, so that two threads can take one half each —
//   top:    S_0 = D_0,          X_k = S_k⁻¹ U_k,  S_{k+1} = D_{k+1} − L_{k+1} X_k      (k < m),
//   bottom: T_{K−1} = D_{K−1},  Y_k = T_k⁻¹ L_k,  T_{k−1} = D_{k−1} − U_{k−1} Y_k      (k > m),
//   middle: M = D_m − L_m X_{m−1} − U_m Y_{m+1}.
// The order is the same for every thread count (the results are too); with fewer than
// kMinTwistedLevels levels m = K − 1 (the plain forward chain). There is no pivoting between
// levels: a numerically singular block (relative pivot below 1e-13) makes Factorize return
// false, and the caller falls back to a sparse LU.
// ALE_DEBUG_BLOCKLU=1 prints the level sizes and any rejected pivot on stderr.
#pragma once

#include <vector>

#include <Eigen/Dense>

#include "ale/dae_system.hpp"

namespace ale::detail {

class BlockTridiagonalLU {
 public:
  /// Builds the levels and the map from the non-zeros of A into the blocks. Returns false if a
  /// level would be wider than `max_level` (then the block form is not worth it).
  bool Analyze(const SparseMatrix& A, int max_level = 512);
  /// Numeric factorisation of A (same pattern as analysed). False if a block is singular.
  /// threads ≥ 2 runs the two halves of the twisted elimination concurrently (OpenMP).
  /// `symmetric`: A is symmetric (only its lower triangle is read then) and probably positive
  /// definite: a block Cholesky is tried first, the LU taken if a block is not definite.
  bool Factorize(const SparseMatrix& A, int threads = 1, bool symmetric = false);
  /// The last successful factorisation was the block Cholesky.
  bool cholesky() const { return cholesky_; }
  Eigen::VectorXd Solve(const Eigen::VectorXd& b) const;
  int num_levels() const { return static_cast<int>(size_.size()); }
  int max_level() const;
  /// The level where the two eliminations meet.
  int middle_level() const { return mid_; }
  static constexpr int kMinTwistedLevels = 8;

 private:
  std::vector<int> perm_;    // level order → original index
  std::vector<int> start_;   // first position of each level in level order (num_levels + 1)
  std::vector<int> size_;
  /// Eliminates levels [k0, k1) of one end; false (and *bad = the level) on a singular block.
  bool Sweep(bool from_top, int* bad);
  /// The same for the block Cholesky: C_k C_kᵀ = S_k, X_k = W_k = C_k⁻¹ L_{k+1}ᵀ above the
  /// middle, V_k = C_k⁻¹ L_k below it; false if a block is not positive definite.
  bool SweepCholesky(bool from_top);
  void LoadValues(const SparseMatrix& A);
  std::vector<Eigen::MatrixXd> D_, U_, L_, X_;  // D_k (S_k / T_k / M after factorising), U_k, L_k, X_k or Y_k
  int mid_ = 0;
  std::vector<Eigen::PartialPivLU<Eigen::MatrixXd>> lu_;
  std::vector<Eigen::LLT<Eigen::MatrixXd, Eigen::Lower>> llt_;
  bool cholesky_ = false;
  /// Where the non-zeros of A go, as runs: values [src, src + len) of A to dst .. dst + len − 1
  /// (a column of A in one level is a contiguous piece of a block column).
  struct CopyRun {
    long src;
    double* dst;
    int len;
  };
  std::vector<CopyRun> runs_;
  std::vector<char> zero_D_;  // D_k has entries outside the pattern: zeroed before the copy
  long nnz_ = -1;
};

}  // namespace ale::detail
