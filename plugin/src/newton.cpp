#include "ale/newton.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "ale/errors.hpp"

namespace ale {

void NewtonOptions::Validate() const {
  ThrowIfNot(max_iterations >= 1 && max_iterations <= 1000, "ale::NewtonOptions", "max_iterations", max_iterations,
             "must be in 1..1000");
  ThrowIfNotPositive("ale::NewtonOptions", "residual_tol", residual_tol);
  ThrowIfNotPositive("ale::NewtonOptions", "increment_tol", increment_tol);
  ThrowIfNotPositive("ale::NewtonOptions", "constraint_tol", constraint_tol);
  ThrowIfNot(reuse_tangent >= 1 && reuse_tangent <= 1000, "ale::NewtonOptions", "reuse_tangent", reuse_tangent,
             "must be in 1..1000");
}

namespace {

// Where A(i, i) is stored, for i < n, in the value array of a compressed matrix (−1: not
// stored). The columns are walked in order, and the diagonal of column i is first looked for
// where the previous column's diagonal suggests (a column's rows above the diagonal are
// usually those of the column before, plus its diagonal row): one cache line per column instead
// of a binary search's scattered loads; a binary search where the guess misses.
void DiagonalPositions(const SparseMatrix& A, int n, std::vector<long>* pos) {
  pos->resize(n);
  const int* outer = A.outerIndexPtr();
  const int* inner = A.innerIndexPtr();
  long above = 0;  // rows above the diagonal in the previous column
  for (int i = 0; i < n; ++i) {
    const long b = outer[i], e = outer[i + 1];
    long p = b + above + 1;
    if (i == 0) p = b;
    if (!(p < e && inner[p] == i)) {
      const int* it = std::lower_bound(inner + b, inner + e, i);
      p = it != inner + e && *it == i ? it - inner : -1;
    }
    (*pos)[i] = p;
    if (p >= 0) above = p - b;
  }
}

double DiagonalValue(const SparseMatrix& A, long p) { return p >= 0 ? A.valuePtr()[p] : 0.0; }

}  // namespace

bool KktSolver::Factorize(SparseMatrix* A, int n, int pattern_version, bool symmetric) {
  n_ = n;
  const int N = static_cast<int>(A->rows());
  s_ = 1.0;
  if (N > n && n > 0) {
    double sum = 0.0;
    if (A->isCompressed()) {
      std::vector<long> pos;
      DiagonalPositions(*A, n, &pos);
      for (int i = 0; i < n; ++i) sum += std::abs(DiagonalValue(*A, pos[i]));
    } else {
      for (int i = 0; i < n; ++i) sum += std::abs(A->coeff(i, i));
    }
    s_ = sum > 0.0 ? sum / n : 1.0;
    if (A->isCompressed()) {
      // Only the multiplier rows and columns change: in a column of the unknowns the multiplier
      // rows are its last entries (rows sorted); a multiplier column is scaled whole, and its
      // multiplier rows once more (s² there, as below).
      const int* outer = A->outerIndexPtr();
      const int* inner = A->innerIndexPtr();
      double* val = A->valuePtr();
      for (int col = 0; col < N; ++col) {
        if (col >= n) {
          for (int p = outer[col]; p < outer[col + 1]; ++p) {
            val[p] *= s_;
            if (inner[p] >= n) val[p] *= s_;
          }
        } else {
          for (int p = outer[col + 1] - 1; p >= outer[col] && inner[p] >= n; --p) val[p] *= s_;
        }
      }
    } else {
      for (int col = 0; col < N; ++col)
        for (SparseMatrix::InnerIterator it(*A, col); it; ++it) {
          if (col >= n) it.valueRef() *= s_;
          if (it.row() >= n) it.valueRef() *= s_;
        }
    }
  }
  return solver_.Factorize(*A, pattern_version, symmetric && N == n);
}

Eigen::VectorXd KktSolver::Solve(const Eigen::VectorXd& b) const {
  Eigen::VectorXd rhs = b;
  const int N = static_cast<int>(b.size());
  rhs.tail(N - n_) *= s_;
  Eigen::VectorXd x = solver_.Solve(rhs);
  x.tail(N - n_) *= s_;
  return x;
}

bool NewtonCheck::Converged(const NewtonOptions& o, int it) const {
  if (constraint > o.constraint_tol) return false;
  const bool res_ok = force_residual <= o.residual_tol || jacobi_residual <= o.residual_tol;
  if (force_residual <= 1e-3 * o.residual_tol) return true;
  if (it == 0) return false;
  return (res_ok && increment <= o.increment_tol) || (fresh_matrix && increment <= 1e-6 * o.increment_tol);
}

Eigen::VectorXd Diagonal(const SparseMatrix& A, int n) {
  Eigen::VectorXd d(n);
  if (A.isCompressed()) {
    std::vector<long> pos;
    DiagonalPositions(A, n, &pos);
    for (int i = 0; i < n; ++i) d[i] = DiagonalValue(A, pos[i]);
  } else {
    for (int i = 0; i < n; ++i) d[i] = A.coeff(i, i);
  }
  return d;
}

double JacobiScaledResidual(const Eigen::VectorXd& diag, const Eigen::VectorXd& r, double scale) {
  const int n = static_cast<int>(r.size());
  if (n == 0 || diag.size() != n) return 0.0;
  const double mean = diag.cwiseAbs().sum() / n;
  double m = 0.0;
  for (int i = 0; i < n; ++i) {
    const double d = std::abs(diag[i]) > 1e-12 * mean ? std::abs(diag[i]) : mean;
    m = std::max(m, std::abs(scale * r[i]) / d);
  }
  return m;
}

bool AllFinite(const Eigen::VectorXd& x) { return x.allFinite(); }

}  // namespace ale
