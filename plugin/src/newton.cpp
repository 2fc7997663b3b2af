#include "ale/newton.hpp"

#include <algorithm>
#include <cmath>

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

bool KktSolver::Factorize(SparseMatrix* A, int n, int pattern_version, bool symmetric) {
  n_ = n;
  const int N = static_cast<int>(A->rows());
  s_ = 1.0;
  if (N > n && n > 0) {
    double sum = 0.0;
    for (int i = 0; i < n; ++i) sum += std::abs(A->coeff(i, i));
    s_ = sum > 0.0 ? sum / n : 1.0;
    for (int col = 0; col < N; ++col)
      for (SparseMatrix::InnerIterator it(*A, col); it; ++it) {
        if (col >= n) it.valueRef() *= s_;
        if (it.row() >= n) it.valueRef() *= s_;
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
  for (int i = 0; i < n; ++i) d[i] = A.coeff(i, i);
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
