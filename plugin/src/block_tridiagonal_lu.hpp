// Block-tridiagonal LU of a sparse matrix whose graph is "long and thin" (a beam of node layers).
//
// Analysis: a breadth-first search of the graph of A + Aᵀ sorts the unknowns into levels; by
// construction an entry (i, j) joins levels that differ by at most one, so in level order A is
// block tridiagonal with
//   A = [D_0 U_0; L_1 D_1 U_1; ...; L_K D_K].
// Two searches are made, from the first unknown and from the set farthest from it, and the
// cheaper level structure is kept: for a beam a level is then one node layer (48 coordinates),
// and the end plate's multipliers and coordinates join the last level. Numeric factorisation
// (block Thomas algorithm): S_0 = D_0, S_{k+1} = D_{k+1} − L_{k+1} S_k⁻¹ U_k, with a dense
// partial-pivoting LU P S_k = L_s U_s of every S_k (≈ 4.7 n_k³ flop per level, no fill outside
// the blocks; a general sparse LU of the helix spends most of its time on symbolic work for the
// same band), kept as G_k = L_{k+1} U_s⁻¹ and H_k = L_s⁻¹ P U_k, S_{k+1} = D_{k+1} − G_k H_k.
// For a matrix the caller calls symmetric (Factorize's `symmetric`), a block Cholesky of the
// lower triangle instead, half the work: S_k = C_k C_kᵀ, Y_k = L_{k+1} C_k⁻ᵀ,
// S_{k+1} = D_{k+1} − Y_k Y_kᵀ. A symmetric level whose S_k is not positive definite (an
// iterate with negative geometric stiffness, a KKT level) takes the LU instead, and its Schur
// update — still symmetric — only the lower triangle, so the next level takes the Cholesky
// again. The dense kernels are those of dense_block.hpp; the blocks are read from A level by
// level as the elimination reaches them.
//
// Twisted order ("burn at both ends"): the chain is eliminated from both ends towards a middle
// level m, so that two threads can take one half each —
//   top:    S_0 = D_0,          S_{k+1} = D_{k+1} − L_{k+1} S_k⁻¹ U_k      (k < m),
//   bottom: T_{K−1} = D_{K−1},  T_{k−1} = D_{k−1} − U_{k−1} T_k⁻¹ L_k      (k > m),
//   middle: M = D_m − L_m S_{m−1}⁻¹ U_{m−1} − U_m T_{m+1}⁻¹ L_{m+1}.
// m = K/2, or, when exactly one end block is not symmetric (its sweep then takes the LU on every
// level), a third of the chain from that end. The order depends on the values only and is the
// same for every thread count (the results are too); with fewer than kMinTwistedLevels levels
// m = K − 1 (the plain forward chain). There is no pivoting between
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
  /// `symmetric`: A is symmetric (only its lower triangle is read then): a block Cholesky is
  /// tried on every level, the LU taken on a level whose block is not definite. Without it,
  /// levels whose blocks are exactly symmetric (and whose sweep has had only symmetric levels
  /// before them) are tried with the Cholesky too: the helix's KKT matrix is symmetric but at
  /// its end plate.
  bool Factorize(const SparseMatrix& A, int threads = 1, bool symmetric = false);
  /// Levels of the last factorisation made by the symmetric kernel, C Cᵀ or C S Cᵀ (the others
  /// by the LU).
  int cholesky_levels() const;
  /// Of those, the levels with negative pivots (C S Cᵀ, S ≠ I: an indefinite Schur complement).
  int indefinite_levels() const;
  /// Every level of the last factorisation was a Cholesky level (the matrix is definite).
  bool cholesky() const;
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
  /// Eliminates the levels of one end; false (and *bad = the level) on a singular block.
  bool Sweep(bool from_top, int* bad);
  void Prepare(int k, int next, bool prev_sym);
  bool Eliminate(int k, int next, bool update);
  bool FactorizeSymmetric(int k, int scratch);
  /// D_k (its factors after factorising); the coupling of level k towards the middle (size of
  /// the neighbour × size_k): X_k = G_k = B U_k⁻¹ and H_[k] = H_kᵀ = (L_k⁻¹ P_k C)ᵀ (LU),
  /// X_k = Y_k = B C_k⁻ᵀ (Cholesky; C S Cᵀ: also H_[k] = Y_k S), with B, C as in Eliminate.
  std::vector<Eigen::MatrixXd> D_, X_, H_;
  std::vector<std::vector<int>> piv_;     // row interchanges of each level's LU
  std::vector<std::vector<double>> inv_;  // 1 / the diagonal of each level's U (LU) or C (Cholesky)
  enum : char { kLU = 0, kCholesky = 1, kSigned = 2 };
  std::vector<char> chol_;                // how the level was factorised (kLU, kCholesky, kSigned)
  std::vector<std::vector<double>> sign_; // S of a kSigned level's C S Cᵀ
  std::vector<char> sym_update_;          // the level was symmetric: its Schur update is too
  Eigen::MatrixXd copy_[2];               // a block before its Cholesky, per sweep (FactorizeSymmetric)
  std::vector<char> raw_symmetric_;       // D_k as read from A is exactly symmetric
  bool hint_symmetric_ = false;           // Factorize's `symmetric`
  int mid_ = 0;
  /// Where the non-zeros of A go: values [src, src + len) of A are rows row .. row + len − 1 of
  /// column col of a block (D_k, U_k: rows of level k, columns of level k + 1; L_k: columns of
  /// level k − 1), per level; *_full_: the pattern covers the whole block.
  struct BlockRun {
    long src;
    int row, col, len;
  };
  std::vector<std::vector<BlockRun>> D_runs_, U_runs_, L_runs_;
  std::vector<char> D_full_, U_full_, L_full_;
  const double* values_ = nullptr;  // A's values during Factorize
  void LoadBlock(const std::vector<BlockRun>& runs, bool full, int rows, int cols, bool transpose,
                 Eigen::MatrixXd* M) const;
  void LoadDiagonal(int k);
  long nnz_ = -1;
};

}  // namespace ale::detail
