#include "block_tridiagonal_lu.hpp"

#include "dense_block.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace ale::detail {

int BlockTridiagonalLU::max_level() const { return size_.empty() ? 0 : *std::max_element(size_.begin(), size_.end()); }

bool BlockTridiagonalLU::Analyze(const SparseMatrix& A, int max_level) {
  nnz_ = -1;
  if (!A.isCompressed()) return false;
  const int N = static_cast<int>(A.rows());
  // Undirected adjacency of A + Aᵀ.
  std::vector<std::vector<int>> adj(N);
  for (int j = 0; j < N; ++j)
    for (SparseMatrix::InnerIterator it(A, j); it; ++it) {
      const int i = static_cast<int>(it.row());
      if (i == j) continue;
      adj[i].push_back(j);
      adj[j].push_back(i);
    }
  // Diagonal magnitudes (weak levels, below).
  std::vector<double> diag(N, 0.0);
  double dmax = 0.0;
  for (int j = 0; j < N; ++j)
    for (long p = A.outerIndexPtr()[j]; p < A.outerIndexPtr()[j + 1]; ++p)
      if (A.innerIndexPtr()[p] == j) diag[j] = std::abs(A.valuePtr()[p]);
  for (double d : diag) dmax = std::max(dmax, d);
  // Two level structures, the cheaper one is kept (Σ n_k³ after merging weak levels):
  //  1. a breadth-first search from the lowest index of each connected component;
  //  2. per component, a search from the whole set of vertices farthest from that index, listed
  //     in reverse. On a beam a search from one root coordinate puts the rest of the root layer
  //     together with the next layer (levels 1, 89, 48, ... on the pendulum), and on a section
  //     several elements across its levels are diagonal shells of the grid, wider than a node
  //     layer (1, 59, 183, 225, 297, 180, ... for 4 x 2 elements); a search from the far face
  //     gives the node layers themselves (42, 48, 48, ... and 45, 180, 180, ...).
  // Inside a level the order is the original one (deterministic).
  std::vector<int> mark(N, -1);
  // Breadth-first levels from `frontier` (marked on entry) over the unmarked vertices, each level
  // sorted, appended to *levels; returns how many vertices they hold.
  const auto sweep = [&](std::vector<int> frontier, std::vector<std::vector<int>>* levels) {
    int count = 0;
    while (!frontier.empty()) {
      std::sort(frontier.begin(), frontier.end());
      count += static_cast<int>(frontier.size());
      std::vector<int> next;
      for (int i : frontier)
        for (int j : adj[i])
          if (mark[j] < 0) {
            mark[j] = 0;
            next.push_back(j);
          }
      levels->push_back(std::move(frontier));
      frontier.swap(next);
    }
    return count;
  };
  std::vector<std::vector<int>> comp_levels;  // structure 1, level by level
  std::vector<int> comp_of_level;
  for (int next_root = 0, comp = 0, seen = 0; seen < N; ++comp) {
    while (mark[next_root] >= 0) ++next_root;
    mark[next_root] = 0;
    seen += sweep({next_root}, &comp_levels);
    comp_of_level.resize(comp_levels.size(), comp);
  }
  std::vector<std::vector<int>> far_levels;  // structure 2
  std::fill(mark.begin(), mark.end(), -1);
  for (size_t l = 0; l < comp_levels.size(); ++l) {
    if (l + 1 < comp_levels.size() && comp_of_level[l + 1] == comp_of_level[l]) continue;  // not a component's last level
    for (int i : comp_levels[l]) mark[i] = 0;
    std::vector<std::vector<int>> mine;
    sweep(comp_levels[l], &mine);
    far_levels.insert(far_levels.end(), std::make_move_iterator(mine.rbegin()), std::make_move_iterator(mine.rend()));
  }
  // A level with a (numerically) zero diagonal entry — Lagrange multipliers, massless plate
  // coordinates — is merged into the level before it: then the constraint rows are pivoted
  // together with the coordinates they hold (a dense partial-pivoting LU of [K Bᵀ; B 0] at the
  // end of the chain) instead of eliminating an indefinite block on its own, which measured
  // unstable on the helix. Merging neighbours keeps the form block tridiagonal.
  const auto merge = [&](const std::vector<std::vector<int>>& levels, std::vector<int>* perm, std::vector<int>* start) {
    perm->clear();
    start->assign(1, 0);
    for (size_t k = 0; k < levels.size(); ++k) {
      bool weak = false;
      for (int i : levels[k]) weak = weak || !(diag[i] > 1e-12 * dmax);
      perm->insert(perm->end(), levels[k].begin(), levels[k].end());
      if (weak && k > 0) start->back() = static_cast<int>(perm->size());
      else start->push_back(static_cast<int>(perm->size()));
    }
    double cost = 0.0;
    for (size_t k = 0; k + 1 < start->size(); ++k) cost += std::pow(static_cast<double>((*start)[k + 1] - (*start)[k]), 3);
    return cost;
  };
  std::vector<int> perm2, start2;
  const double cost1 = merge(comp_levels, &perm_, &start_);
  const double cost2 = merge(far_levels, &perm2, &start2);
  if (std::getenv("ALE_DEBUG_BLOCKLU")) {
    std::fprintf(stderr, "blocklu: level structures cost %.4g (search from index 0) and %.4g (from the far side):", cost1, cost2);
    for (size_t k = 0; k + 1 < start2.size(); ++k) std::fprintf(stderr, " %d", start2[k + 1] - start2[k]);
    std::fprintf(stderr, "\n");
  }
  if (cost2 < cost1) {
    perm_.swap(perm2);
    start_.swap(start2);
  }
  std::vector<int> level(N, -1);
  const int K = static_cast<int>(start_.size()) - 1;
  size_.resize(K);
  for (int k = 0; k < K; ++k)
    for (int p = start_[k]; p < start_[k + 1]; ++p) level[perm_[p]] = k;
  std::vector<int> pos(N);
  for (int k = 0; k < K; ++k) {
    size_[k] = start_[k + 1] - start_[k];
    if (size_[k] > max_level) return false;
    for (int p = start_[k]; p < start_[k + 1]; ++p) pos[perm_[p]] = p - start_[k];
  }
  mid_ = K >= kMinTwistedLevels ? K / 2 : K - 1;
  D_.resize(K);
  X_.resize(K);
  H_.resize(K);
  piv_.resize(K);
  inv_.resize(K);
  chol_.assign(K, 0);
  sign_.resize(K);
  sym_update_.assign(K, 0);
  raw_symmetric_.assign(K, 0);
  for (int k = 0; k < K; ++k) {
    D_[k].setZero(size_[k], size_[k]);
    // The coupling of level k to its neighbour towards the middle (k + 1 above it, k − 1 below).
    const int nb = k < mid_ ? size_[k + 1] : k > mid_ ? size_[k - 1] : 0;
    X_[k].setZero(nb, size_[k]);
    H_[k].setZero(nb, size_[k]);
    piv_[k].assign(size_[k], 0);
    sign_[k].assign(size_[k], 1.0);
    inv_[k].assign(size_[k], 0.0);
  }
  // Each non-zero's place in its block (D_k, U_k: rows of level k and columns of level k + 1,
  // L_k: rows of k, columns of k − 1), as runs of consecutive rows of one block column. The
  // blocks are read from A level by level as the elimination reaches them (no copy of the
  // whole matrix first).
  D_runs_.assign(K, {});
  U_runs_.assign(K, {});
  L_runs_.assign(K, {});
  std::vector<long> cD(K, 0), cU(K, 0), cL(K, 0);
  // (A is compressed: Model and KktSolver keep it so.)
  for (int j = 0; j < N; ++j)
    for (long p = A.outerIndexPtr()[j]; p < A.outerIndexPtr()[j + 1]; ++p) {
      const int i = A.innerIndexPtr()[p];
      const int li = level[i], lj = level[j];
      std::vector<BlockRun>* runs;
      if (li == lj) runs = &D_runs_[li], ++cD[li];
      else if (lj == li + 1) runs = &U_runs_[li], ++cU[li];
      else runs = &L_runs_[li], ++cL[li];  // lj == li − 1 (BFS levels)
      const int r = pos[i], c = pos[j];
      if (!runs->empty() && runs->back().src + runs->back().len == p && runs->back().col == c &&
          runs->back().row + runs->back().len == r)
        ++runs->back().len;
      else
        runs->push_back({p, r, c, 1});
    }
  D_full_.resize(K);
  U_full_.resize(K);
  L_full_.resize(K);
  for (int k = 0; k < K; ++k) {
    D_full_[k] = cD[k] == static_cast<long>(size_[k]) * size_[k];
    U_full_[k] = k + 1 < K && cU[k] == static_cast<long>(size_[k]) * size_[k + 1];
    L_full_[k] = k > 0 && cL[k] == static_cast<long>(size_[k]) * size_[k - 1];
  }
  nnz_ = A.nonZeros();
  if (std::getenv("ALE_DEBUG_BLOCKLU")) {
    std::fprintf(stderr, "blocklu: %d levels:", K);
    for (int k = 0; k < K; ++k) std::fprintf(stderr, " %d", size_[k]);
    std::fprintf(stderr, "\n");
  }
  return true;
}

// Block `runs` of A (rows × cols) into M, or its transpose (cols × rows); zeroed first where A's
// pattern does not cover it.
void BlockTridiagonalLU::LoadBlock(const std::vector<BlockRun>& runs, bool full, int rows, int cols, bool transpose,
                                   Eigen::MatrixXd* M) const {
  if (transpose) M->resize(cols, rows);
  else M->resize(rows, cols);
  if (!full) M->setZero();
  const double* val = values_;
  double* m = M->data();
  const long ld = M->rows();
  for (const BlockRun& r : runs) {
    const double* src = val + r.src;
    if (!transpose) {
      std::copy(src, src + r.len, m + r.row + r.col * ld);
    } else {
      double* dst = m + r.col + r.row * ld;
      for (int t = 0; t < r.len; ++t) dst[t * ld] = src[t];
    }
  }
}


namespace {

bool ExactlySymmetric(const Eigen::MatrixXd& D) {
  const int n = static_cast<int>(D.rows());
  for (int j = 0; j < n; ++j)
    for (int i = j + 1; i < n; ++i)
      if (!(D(i, j) == D(j, i))) return false;
  return true;
}

}  // namespace

// Level k of a sweep towards `next` (k ± 1), before its elimination: its coupling blocks are
// read from A — X_[k] = B (L_{k+1} above the middle, U_{k−1} below it) and H_[k] = Cᵀ (C = U_k
// above, L_k below) — and its method chosen: the Cholesky if either the caller said the matrix
// is symmetric or its raw blocks are exactly (D_k = D_kᵀ, B = C ᵀ), and the Schur update the
// level received from the one before it in the sweep is symmetric (prev_sym).
void BlockTridiagonalLU::Prepare(int k, int next, bool prev_sym) {
  const int n = size_[k], m = size_[next];
  const bool top = next > k;
  const std::vector<BlockRun>& b_runs = top ? L_runs_[next] : U_runs_[next];
  const bool b_full = top ? L_full_[next] : U_full_[next];
  const std::vector<BlockRun>& c_runs = top ? U_runs_[k] : L_runs_[k];
  const bool c_full = top ? U_full_[k] : L_full_[k];
  bool chol = prev_sym && (hint_symmetric_ || raw_symmetric_[k]);
  if (chol && hint_symmetric_) {
    // the lower triangle's coupling block: L_{k+1} above the middle, L_kᵀ below it
    if (top) LoadBlock(b_runs, b_full, m, n, false, &X_[k]);
    else LoadBlock(c_runs, c_full, n, m, true, &X_[k]);
  } else {
    LoadBlock(b_runs, b_full, m, n, false, &X_[k]);
    LoadBlock(c_runs, c_full, n, m, true, &H_[k]);
    chol = chol && X_[k] == H_[k];
  }
  chol_[k] = chol;
}

// Level k's elimination towards `next`: S = D_[k] factorised in place — S = C_s C_sᵀ,
// Y = B C_s⁻ᵀ (X_[k]); or P S = L_s U_s, G = B U_s⁻¹ (X_[k]), Hᵀ = (L_s⁻¹ P C)ᵀ (H_[k]) — then,
// if `update`, D_[next] (read from A and, if the sweep continues there, its method chosen first)
// −= Y Yᵀ or G H (the lower triangle only when the update is symmetric and the sweep goes on).
// A Cholesky level whose block is not positive definite (an iterate of a statics with negative
// geometric stiffness, a KKT level with its multipliers) is factorised by the LU instead, from a
// copy of the block; its Schur update B S⁻¹ Bᵀ is still symmetric (S is), so only its lower
// triangle is formed and the next level can take the Cholesky again: the negative eigenvalues
// of a symmetric matrix sit in a few levels' Schur complements, the others stay definite.
bool BlockTridiagonalLU::Eliminate(int k, int next, bool update) {
  const int n = size_[k], m = size_[next];
  Eigen::MatrixXd& S = D_[k];
  sym_update_[k] = chol_[k] != 0;
  if (chol_[k] ? !FactorizeSymmetric(k, next > k ? 0 : 1) : !dense::LU(n, S.data(), n, piv_[k].data())) return false;
  if (chol_[k]) {
    dense::TrsmRight(m, n, S.data(), n, true, false, X_[k].data(), m);
    if (chol_[k] == kSigned) H_[k] = X_[k] * Eigen::Map<const Eigen::VectorXd>(sign_[k].data(), n).asDiagonal();
  } else {
    if (sym_update_[k]) H_[k] = X_[k];  // C = Bᵀ: the coupling of a symmetric level
    dense::TrsmRight(m, n, S.data(), n, false, false, X_[k].data(), m);
    dense::PermuteColumns(m, n, piv_[k].data(), H_[k].data(), m);
    dense::TrsmRight(m, n, S.data(), n, true, true, H_[k].data(), m);
  }
  dense::InvertDiagonal(n, S.data(), n, inv_[k].data());
  if (!update) return true;
  LoadDiagonal(next);
  const bool sweep_goes_on = next != mid_;
  if (sweep_goes_on) Prepare(next, next > k ? next + 1 : next - 1, sym_update_[k]);
  const bool lower_only = sym_update_[k] && sweep_goes_on && chol_[next];
  if (chol_[k] == kCholesky && lower_only)
    D_[next].selfadjointView<Eigen::Lower>().rankUpdate(X_[k], -1.0);
  else if (chol_[k] == kCholesky)
    D_[next].noalias() -= X_[k] * X_[k].transpose();
  else if (lower_only)
    D_[next].triangularView<Eigen::Lower>() -= X_[k] * H_[k].transpose();
  else
    D_[next].noalias() -= X_[k] * H_[k].transpose();
  return true;
}

// The Cholesky of level k (chol_[k] set) or, if its block is not positive definite, the LU of
// it (chol_[k] cleared; the factors in D_[k], piv_[k]). Returns false only if the LU fails too.
// `scratch`: the copy of the block kept for that case (one per sweep: the sweeps run concurrently).
// The block's strict upper triangle may be stale (symmetric Schur updates touch the lower one):
// the LU gets the mirrored lower triangle.
bool BlockTridiagonalLU::FactorizeSymmetric(int k, int scratch) {
  const int n = size_[k];
  Eigen::MatrixXd& S = D_[k];
  Eigen::MatrixXd& copy = copy_[scratch];
  copy = S;
  int negative = 0;
  if (dense::SignedCholesky(n, S.data(), n, sign_[k].data(), &negative)) {
    chol_[k] = negative ? kSigned : kCholesky;
    return true;
  }
  chol_[k] = kLU;
  S = copy.selfadjointView<Eigen::Lower>();
  if (std::getenv("ALE_DEBUG_BLOCKLU"))
    std::fprintf(stderr, "blocklu: level %d of %d (size %d, middle %d): not positive definite, LU instead\n", k,
                 num_levels(), n, mid_);
  return dense::LU(n, S.data(), n, piv_[k].data());
}

void BlockTridiagonalLU::LoadDiagonal(int k) {
  LoadBlock(D_runs_[k], D_full_[k], size_[k], size_[k], false, &D_[k]);
  raw_symmetric_[k] = !hint_symmetric_ && ExactlySymmetric(D_[k]);
}

bool BlockTridiagonalLU::Sweep(bool from_top, int* bad) {
  const int K = num_levels();
  if (from_top) {
    if (mid_ > 0) Prepare(0, 1, true);  // (D_0 read by Factorize)
    for (int k = 0; k < mid_; ++k) {    // level mid_ is read and updated by this sweep ...
      if (!Eliminate(k, k + 1, true)) {
        *bad = k;
        return false;
      }
    }
  } else {
    if (mid_ < K - 1) Prepare(K - 1, K - 2, true);  // (D_{K−1} read by Factorize)
    for (int k = K - 1; k > mid_; --k) {             // ... and this one stops before it
      if (!Eliminate(k, k - 1, k - 1 > mid_)) {
        *bad = k;
        return false;
      }
    }
  }
  return true;
}

bool BlockTridiagonalLU::Factorize(const SparseMatrix& A, int threads, bool symmetric) {
  if (nnz_ != A.nonZeros()) return false;
  const int K = num_levels();
  values_ = A.valuePtr();
  hint_symmetric_ = symmetric;
  LoadDiagonal(0);
  if (K > 1) LoadDiagonal(K - 1);
  if (K >= kMinTwistedLevels) {
    // A sweep that starts at a block that is not symmetric (the helix's end plate, with the
    // stiffness of a moment fixed in space) takes the LU on all its levels, twice the work of a
    // Cholesky level: it gets a third of the chain, so that two threads finish together. The
    // choice depends on the values only, never on the thread count.
    const bool s0 = hint_symmetric_ || raw_symmetric_[0], s1 = hint_symmetric_ || raw_symmetric_[K - 1];
    mid_ = s0 == s1 ? K / 2 : s0 ? (2 * (K - 1) + 1) / 3 : K / 3;
  }
  const bool two = threads > 1 && mid_ > 0 && mid_ < K - 1;
  bool ok_top = true, ok_bottom = true;
  int bad_top = -1, bad_bottom = -1;
  if (two) {
#pragma omp parallel sections num_threads(2)
    {
#pragma omp section
      ok_top = Sweep(true, &bad_top);
#pragma omp section
      ok_bottom = Sweep(false, &bad_bottom);
    }
  } else {
    ok_top = Sweep(true, &bad_top);
    ok_bottom = ok_top && Sweep(false, &bad_bottom);
  }
  int bad = !ok_top ? bad_top : !ok_bottom ? bad_bottom : -1;
  if (bad < 0) {
    // The middle: its updates from both sides are whole (not only the lower triangle).
    Eigen::MatrixXd& M = D_[mid_];
    const int n = size_[mid_];
    if (mid_ + 1 < K) {
      const int j = mid_ + 1;
      if (chol_[j] == kCholesky) M.noalias() -= X_[j] * X_[j].transpose();
      else M.noalias() -= X_[j] * H_[j].transpose();
    }
    chol_[mid_] = (hint_symmetric_ || raw_symmetric_[mid_]) && (mid_ == 0 || sym_update_[mid_ - 1]) &&
                  (mid_ + 1 == K || sym_update_[mid_ + 1]);
    if (chol_[mid_] ? !FactorizeSymmetric(mid_, 0) : !dense::LU(n, M.data(), n, piv_[mid_].data())) bad = mid_;
    else dense::InvertDiagonal(n, M.data(), n, inv_[mid_].data());
  }
  if (bad < 0) return true;
  if (std::getenv("ALE_DEBUG_BLOCKLU"))
    std::fprintf(stderr, "blocklu: level %d of %d (size %d, middle %d): singular block\n", bad, K, size_[bad], mid_);
  return false;
}

int BlockTridiagonalLU::cholesky_levels() const {
  return static_cast<int>(std::count_if(chol_.begin(), chol_.end(), [](char x) { return x != kLU; }));
}

int BlockTridiagonalLU::indefinite_levels() const {
  return static_cast<int>(std::count(chol_.begin(), chol_.end(), static_cast<char>(kSigned)));
}

bool BlockTridiagonalLU::cholesky() const {
  return std::all_of(chol_.begin(), chol_.end(), [](char x) { return x == kCholesky; });
}

Eigen::VectorXd BlockTridiagonalLU::Solve(const Eigen::VectorXd& b) const {
  const int K = num_levels(), N = static_cast<int>(perm_.size());
  Eigen::VectorXd g(N);
  for (int p = 0; p < N; ++p) g[p] = b[perm_[p]];
  const auto seg = [&](int k) { return g.segment(start_[k], size_[k]); };
  // Forward from both ends towards the middle: g_k −= X_j g_j from the level j before it in its
  // sweep, then g_k ← C_k⁻¹ g_k (Cholesky), S_k C_k⁻¹ g_k (C S Cᵀ) or L_k⁻¹ P_k g_k (LU); the
  // middle level solved whole; back outwards: g_k ← C_k⁻ᵀ (g_k − Y_kᵀ g_j), C_k⁻ᵀ (g_k − S_k Y_kᵀ g_j)
  // or U_k⁻¹ (g_k − H_k g_j) with j its neighbour towards the middle (X_k = Y_k or G_k,
  // H_[k] = Y_k S_k or H_kᵀ).
  const auto forward = [&](int k) {
    const int n = size_[k];
    if (chol_[k]) dense::CholeskyForward(n, D_[k].data(), n, inv_[k].data(), seg(k).data());
    else dense::LUForward(n, D_[k].data(), n, piv_[k].data(), seg(k).data());
    if (chol_[k] == kSigned) seg(k).array() *= Eigen::Map<const Eigen::ArrayXd>(sign_[k].data(), n);
  };
  const auto backward = [&](int k) {
    const int n = size_[k];
    const double* sign = chol_[k] == kSigned ? sign_[k].data() : nullptr;
    if (chol_[k]) dense::CholeskyBackward(n, D_[k].data(), n, inv_[k].data(), sign, seg(k).data());
    else dense::LUBackward(n, D_[k].data(), n, inv_[k].data(), seg(k).data());
  };
  const auto Bk = [&](int k) -> const Eigen::MatrixXd& { return chol_[k] == kCholesky ? X_[k] : H_[k]; };  // back substitution
  for (int k = 0; k < mid_; ++k) {
    if (k > 0) seg(k).noalias() -= X_[k - 1] * seg(k - 1);
    forward(k);
  }
  for (int k = K - 1; k > mid_; --k) {
    if (k + 1 < K) seg(k).noalias() -= X_[k + 1] * seg(k + 1);
    forward(k);
  }
  if (mid_ > 0) seg(mid_).noalias() -= X_[mid_ - 1] * seg(mid_ - 1);
  if (mid_ + 1 < K) seg(mid_).noalias() -= X_[mid_ + 1] * seg(mid_ + 1);
  forward(mid_);
  backward(mid_);
  for (int k = mid_ - 1; k >= 0; --k) {
    seg(k).noalias() -= Bk(k).transpose() * seg(k + 1);
    backward(k);
  }
  for (int k = mid_ + 1; k < K; ++k) {
    seg(k).noalias() -= Bk(k).transpose() * seg(k - 1);
    backward(k);
  }
  Eigen::VectorXd x(N);
  for (int p = 0; p < N; ++p) x[perm_[p]] = g[p];
  return x;
}

}  // namespace ale::detail
