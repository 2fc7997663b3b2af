#include "block_tridiagonal_lu.hpp"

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
  std::vector<int> level(N, -1);
  perm_.clear();
  start_.assign(1, 0);
  // Breadth-first search, level by level; a disconnected part starts a new level chain at its
  // lowest index (its blocks then have no coupling to the previous level).
  int next_root = 0, lev = 0;
  std::vector<int> frontier;
  while (static_cast<int>(perm_.size()) < N) {
    if (frontier.empty()) {
      while (level[next_root] >= 0) ++next_root;
      level[next_root] = lev;
      frontier.push_back(next_root);
    }
    std::sort(frontier.begin(), frontier.end());  // deterministic order inside a level
    perm_.insert(perm_.end(), frontier.begin(), frontier.end());
    start_.push_back(static_cast<int>(perm_.size()));
    std::vector<int> next;
    for (int i : frontier)
      for (int j : adj[i])
        if (level[j] < 0) {
          level[j] = lev + 1;
          next.push_back(j);
        }
    frontier.swap(next);
    ++lev;
  }
  // A level with a (numerically) zero diagonal entry — Lagrange multipliers, massless plate
  // coordinates — is merged into the level before it: then the constraint rows are pivoted
  // together with the coordinates they hold (a dense partial-pivoting LU of [K Bᵀ; B 0] at the
  // end of the chain) instead of eliminating an indefinite block on its own, which measured
  // unstable on the helix. Merging neighbours keeps the form block tridiagonal.
  {
    double dmax = 0.0;
    std::vector<double> diag(N, 0.0);
    for (int j = 0; j < N; ++j)
      for (long p = A.outerIndexPtr()[j]; p < A.outerIndexPtr()[j + 1]; ++p)
        if (A.innerIndexPtr()[p] == j) diag[j] = std::abs(A.valuePtr()[p]);
    for (double d : diag) dmax = std::max(dmax, d);
    std::vector<int> merged(1, 0);
    for (int k = 0; k + 1 < static_cast<int>(start_.size()); ++k) {
      bool weak = false;
      for (int p = start_[k]; p < start_[k + 1]; ++p) weak = weak || !(diag[perm_[p]] > 1e-12 * dmax);
      if (weak && k > 0) merged.back() = start_[k + 1];
      else merged.push_back(start_[k + 1]);
    }
    start_.swap(merged);
  }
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
  U_.resize(K);
  L_.resize(K);
  X_.resize(K);
  lu_.resize(K);
  for (int k = 0; k < K; ++k) {
    D_[k].setZero(size_[k], size_[k]);
    U_[k].setZero(size_[k], k + 1 < K ? size_[k + 1] : 0);
    // X_k = S_k⁻¹ U_k above the middle, Y_k = T_k⁻¹ L_k below it.
    if (k < mid_) X_[k].setZero(size_[k], size_[k + 1]);
    else if (k > mid_) X_[k].setZero(size_[k], size_[k - 1]);
    L_[k].setZero(size_[k], k > 0 ? size_[k - 1] : 0);
    lu_[k] = Eigen::PartialPivLU<Eigen::MatrixXd>(size_[k]);
  }
  // Each non-zero's place in the blocks, grouped into runs of consecutive places.
  runs_.clear();
  std::vector<long> covered(K, 0);
  // (A is compressed: Model and KktSolver keep it so.)
  for (int j = 0; j < N; ++j)
    for (long p = A.outerIndexPtr()[j]; p < A.outerIndexPtr()[j + 1]; ++p) {
      const int i = A.innerIndexPtr()[p];
      const int li = level[i], lj = level[j];
      double* dest;
      if (li == lj) {
        dest = &D_[li](pos[i], pos[j]);
        ++covered[li];
      } else if (lj == li + 1) {
        dest = &U_[li](pos[i], pos[j]);
      } else {
        dest = &L_[li](pos[i], pos[j]);  // lj == li − 1 (BFS levels)
      }
      if (!runs_.empty() && runs_.back().src + runs_.back().len == p && runs_.back().dst + runs_.back().len == dest)
        ++runs_.back().len;
      else
        runs_.push_back({p, dest, 1});
    }
  zero_D_.resize(K);
  for (int k = 0; k < K; ++k) zero_D_[k] = covered[k] < static_cast<long>(size_[k]) * size_[k];
  nnz_ = A.nonZeros();
  if (std::getenv("ALE_DEBUG_BLOCKLU")) {
    std::fprintf(stderr, "blocklu: %d levels:", K);
    for (int k = 0; k < K; ++k) std::fprintf(stderr, " %d", size_[k]);
    std::fprintf(stderr, "\n");
  }
  return true;
}

namespace {

// Factorises block D (partial pivoting) into lu; false if its smallest pivot is below 1e-13
// of its largest entry.
bool FactorBlock(const Eigen::MatrixXd& D, Eigen::PartialPivLU<Eigen::MatrixXd>* lu) {
  const double scale = D.cwiseAbs().maxCoeff();
  lu->compute(D);
  const double pivot = lu->matrixLU().diagonal().cwiseAbs().minCoeff();
  return pivot > 1e-13 * scale;
}

}  // namespace

bool BlockTridiagonalLU::Sweep(bool from_top, int* bad) {
  const int K = num_levels();
  if (from_top) {
    for (int k = 0; k < mid_; ++k) {
      if (!FactorBlock(D_[k], &lu_[k])) {
        *bad = k;
        return false;
      }
      X_[k] = lu_[k].solve(U_[k]);
      D_[k + 1].noalias() -= L_[k + 1] * X_[k];  // level mid_ is only touched by this sweep ...
    }
  } else {
    for (int k = K - 1; k > mid_; --k) {
      if (!FactorBlock(D_[k], &lu_[k])) {
        *bad = k;
        return false;
      }
      X_[k] = lu_[k].solve(L_[k]);
      if (k - 1 > mid_) D_[k - 1].noalias() -= U_[k - 1] * X_[k];  // ... and this one stops before it
    }
  }
  return true;
}

bool BlockTridiagonalLU::Factorize(const SparseMatrix& A, int threads) {
  if (nnz_ != A.nonZeros()) return false;
  const int K = num_levels();
  // U_k and L_k hold only pattern entries (overwritten below); D_k was overwritten by S_k:
  // zeroed where the pattern does not cover it.
  for (int k = 0; k < K; ++k)
    if (zero_D_[k]) D_[k].setZero();
  const double* val = A.valuePtr();
  for (const CopyRun& r : runs_) std::copy(val + r.src, val + r.src + r.len, r.dst);
  bool ok_top = true, ok_bottom = true;
  int bad_top = -1, bad_bottom = -1;
  if (threads > 1 && mid_ > 0 && mid_ < K - 1) {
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
    if (mid_ + 1 < K) D_[mid_].noalias() -= U_[mid_] * X_[mid_ + 1];
    if (!FactorBlock(D_[mid_], &lu_[mid_])) bad = mid_;
  }
  if (bad >= 0) {
    if (std::getenv("ALE_DEBUG_BLOCKLU"))
      std::fprintf(stderr, "blocklu: level %d of %d (size %d, middle %d): singular block\n", bad, K, size_[bad], mid_);
    return false;
  }
  return true;
}

Eigen::VectorXd BlockTridiagonalLU::Solve(const Eigen::VectorXd& b) const {
  const int K = num_levels(), N = static_cast<int>(perm_.size());
  Eigen::VectorXd g(N), t;
  for (int p = 0; p < N; ++p) g[p] = b[perm_[p]];
  const auto seg = [&](int k) { return g.segment(start_[k], size_[k]); };
  // Forward elimination from both ends: g_k ← S_k⁻¹ (g_k − L_k g_{k−1}) above the middle,
  // g_k ← T_k⁻¹ (g_k − U_k g_{k+1}) below it; then the middle level.
  for (int k = 0; k < mid_; ++k) {
    t = seg(k);
    if (k > 0) t.noalias() -= L_[k] * seg(k - 1);
    seg(k) = lu_[k].solve(t);
  }
  for (int k = K - 1; k > mid_; --k) {
    t = seg(k);
    if (k + 1 < K) t.noalias() -= U_[k] * seg(k + 1);
    seg(k) = lu_[k].solve(t);
  }
  t = seg(mid_);
  if (mid_ > 0) t.noalias() -= L_[mid_] * seg(mid_ - 1);
  if (mid_ + 1 < K) t.noalias() -= U_[mid_] * seg(mid_ + 1);
  seg(mid_) = lu_[mid_].solve(t);
  // Back substitution outwards from the middle.
  for (int k = mid_ - 1; k >= 0; --k) seg(k).noalias() -= X_[k] * seg(k + 1);
  for (int k = mid_ + 1; k < K; ++k) seg(k).noalias() -= X_[k] * seg(k - 1);
  Eigen::VectorXd x(N);
  for (int p = 0; p < N; ++p) x[perm_[p]] = g[p];
  return x;
}

}  // namespace ale::detail
