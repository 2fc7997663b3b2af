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
  std::vector<std::vector<int>> comp_levels;  // structure 1, level by level
  std::vector<int> comp_of_level;
  std::vector<int> mark(N, -1);
  {
    int next_root = 0, comp = 0;
    int seen = 0;
    while (seen < N) {
      while (mark[next_root] >= 0) ++next_root;
      std::vector<int> frontier{next_root};
      mark[next_root] = 0;
      while (!frontier.empty()) {
        std::sort(frontier.begin(), frontier.end());
        seen += static_cast<int>(frontier.size());
        std::vector<int> next;
        for (int i : frontier)
          for (int j : adj[i])
            if (mark[j] < 0) {
              mark[j] = 0;
              next.push_back(j);
            }
        comp_levels.push_back(std::move(frontier));
        comp_of_level.push_back(comp);
        frontier.swap(next);
      }
      ++comp;
    }
  }
  std::vector<std::vector<int>> far_levels;  // structure 2
  {
    std::fill(mark.begin(), mark.end(), -1);
    for (size_t l = 0; l < comp_levels.size(); ++l) {
      if (l + 1 < comp_levels.size() && comp_of_level[l + 1] == comp_of_level[l]) continue;  // not a component's last level
      std::vector<std::vector<int>> mine;
      std::vector<int> frontier = comp_levels[l];
      for (int i : frontier) mark[i] = 0;
      while (!frontier.empty()) {
        std::sort(frontier.begin(), frontier.end());
        std::vector<int> next;
        for (int i : frontier)
          for (int j : adj[i])
            if (mark[j] < 0) {
              mark[j] = 0;
              next.push_back(j);
            }
        mine.push_back(std::move(frontier));
        frontier.swap(next);
      }
      far_levels.insert(far_levels.end(), std::make_move_iterator(mine.rbegin()), std::make_move_iterator(mine.rend()));
    }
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
  U_.resize(K);
  L_.resize(K);
  X_.resize(K);
  lu_.resize(K);
  llt_.resize(K);
  cholesky_ = false;
  for (int k = 0; k < K; ++k) {
    D_[k].setZero(size_[k], size_[k]);
    U_[k].setZero(size_[k], k + 1 < K ? size_[k + 1] : 0);
    // X_k = S_k⁻¹ U_k above the middle, Y_k = T_k⁻¹ L_k below it.
    if (k < mid_) X_[k].setZero(size_[k], size_[k + 1]);
    else if (k > mid_) X_[k].setZero(size_[k], size_[k - 1]);
    L_[k].setZero(size_[k], k > 0 ? size_[k - 1] : 0);
    lu_[k] = Eigen::PartialPivLU<Eigen::MatrixXd>(size_[k]);
    llt_[k] = Eigen::LLT<Eigen::MatrixXd, Eigen::Lower>(size_[k]);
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

namespace {

// Cholesky factor of the lower triangle of D; false unless D is positive definite with its
// smallest pivot above 1e-13 of its largest diagonal entry.
bool CholeskyBlock(const Eigen::MatrixXd& D, Eigen::LLT<Eigen::MatrixXd, Eigen::Lower>* llt) {
  const double scale = D.diagonal().cwiseAbs().maxCoeff();
  llt->compute(D);
  if (llt->info() != Eigen::Success) return false;
  const double pivot = llt->matrixLLT().diagonal().minCoeff();
  return pivot * pivot > 1e-13 * scale;
}

}  // namespace

bool BlockTridiagonalLU::SweepCholesky(bool from_top) {
  const int K = num_levels();
  using Eigen::Lower;
  if (from_top) {
    for (int k = 0; k < mid_; ++k) {
      if (!CholeskyBlock(D_[k], &llt_[k])) return false;
      X_[k] = L_[k + 1].transpose();  // W_k = C_k⁻¹ A_{k,k+1}, A_{k,k+1} = L_{k+1}ᵀ
      llt_[k].matrixL().solveInPlace(X_[k]);
      D_[k + 1].selfadjointView<Lower>().rankUpdate(X_[k].transpose(), -1.0);
    }
  } else {
    for (int k = K - 1; k > mid_; --k) {
      if (!CholeskyBlock(D_[k], &llt_[k])) return false;
      X_[k] = L_[k];  // V_k = C_k⁻¹ L_k
      llt_[k].matrixL().solveInPlace(X_[k]);
      if (k - 1 > mid_) D_[k - 1].selfadjointView<Lower>().rankUpdate(X_[k].transpose(), -1.0);
    }
  }
  return true;
}

void BlockTridiagonalLU::LoadValues(const SparseMatrix& A) {
  // U_k and L_k hold only pattern entries (overwritten below); D_k was overwritten by S_k:
  // zeroed where the pattern does not cover it.
  for (int k = 0; k < num_levels(); ++k)
    if (zero_D_[k]) D_[k].setZero();
  const double* val = A.valuePtr();
  for (const CopyRun& r : runs_) std::copy(val + r.src, val + r.src + r.len, r.dst);
}

bool BlockTridiagonalLU::Factorize(const SparseMatrix& A, int threads, bool symmetric) {
  if (nnz_ != A.nonZeros()) return false;
  const int K = num_levels();
  const bool two = threads > 1 && mid_ > 0 && mid_ < K - 1;
  LoadValues(A);
  if (symmetric) {
    // Block Cholesky of the lower triangle (half the work of the LU); a block that is not
    // positive definite sends the whole matrix to the LU below.
    bool ok_top = true, ok_bottom = true;
    if (two) {
#pragma omp parallel sections num_threads(2)
      {
#pragma omp section
        ok_top = SweepCholesky(true);
#pragma omp section
        ok_bottom = SweepCholesky(false);
      }
    } else {
      ok_top = SweepCholesky(true);
      ok_bottom = ok_top && SweepCholesky(false);
    }
    if (ok_top && ok_bottom) {
      if (mid_ + 1 < K) D_[mid_].selfadjointView<Eigen::Lower>().rankUpdate(X_[mid_ + 1].transpose(), -1.0);
      if (CholeskyBlock(D_[mid_], &llt_[mid_])) {
        cholesky_ = true;
        return true;
      }
    }
    if (std::getenv("ALE_DEBUG_BLOCKLU")) std::fprintf(stderr, "blocklu: not positive definite, LU instead\n");
    LoadValues(A);
  }
  cholesky_ = false;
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
  if (cholesky_) {
    // A = C Cᵀ in the twisted order: forward y_k = C_k⁻¹ (b_k − W_{k−1}ᵀ y_{k−1}) above the
    // middle, y_k = C_k⁻¹ (b_k − V_{k+1}ᵀ y_{k+1}) below it; the middle solved whole; back
    // x_k = C_k⁻ᵀ (y_k − W_k x_{k+1}) above, x_k = C_k⁻ᵀ (y_k − V_k x_{k−1}) below.
    for (int k = 0; k < mid_; ++k) {
      if (k > 0) seg(k).noalias() -= X_[k - 1].transpose() * seg(k - 1);
      llt_[k].matrixL().solveInPlace(seg(k));
    }
    for (int k = K - 1; k > mid_; --k) {
      if (k + 1 < K) seg(k).noalias() -= X_[k + 1].transpose() * seg(k + 1);
      llt_[k].matrixL().solveInPlace(seg(k));
    }
    if (mid_ > 0) seg(mid_).noalias() -= X_[mid_ - 1].transpose() * seg(mid_ - 1);
    if (mid_ + 1 < K) seg(mid_).noalias() -= X_[mid_ + 1].transpose() * seg(mid_ + 1);
    llt_[mid_].solveInPlace(seg(mid_));
    for (int k = mid_ - 1; k >= 0; --k) {
      seg(k).noalias() -= X_[k] * seg(k + 1);
      llt_[k].matrixU().solveInPlace(seg(k));
    }
    for (int k = mid_ + 1; k < K; ++k) {
      seg(k).noalias() -= X_[k] * seg(k - 1);
      llt_[k].matrixU().solveInPlace(seg(k));
    }
  } else {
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
  }
  Eigen::VectorXd x(N);
  for (int p = 0; p < N; ++p) x[perm_[p]] = g[p];
  return x;
}

}  // namespace ale::detail
