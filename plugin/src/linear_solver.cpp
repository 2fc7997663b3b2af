#include "ale/linear_solver.hpp"

#include <Eigen/CholmodSupport>
#include <Eigen/KLUSupport>
#include <Eigen/SparseLU>
#include <Eigen/UmfPackSupport>

#include "ale/errors.hpp"

namespace ale {

LinearSolverKind ParseLinearSolverKind(const std::string& name) {
  if (name == "umfpack") return LinearSolverKind::kUmfpack;
  if (name == "klu") return LinearSolverKind::kKlu;
  if (name == "sparselu") return LinearSolverKind::kSparseLU;
  if (name == "cholmod") return LinearSolverKind::kCholmod;
  throw InvalidArgument("ale::ParseLinearSolverKind: linear solver '" + name +
                        "' is unknown (use umfpack, klu, sparselu or cholmod)");
}

const char* LinearSolverName(LinearSolverKind kind) {
  switch (kind) {
    case LinearSolverKind::kUmfpack: return "umfpack";
    case LinearSolverKind::kKlu: return "klu";
    case LinearSolverKind::kSparseLU: return "sparselu";
    case LinearSolverKind::kCholmod: return "cholmod";
  }
  return "?";
}

struct LinearSolver::Impl {
  Eigen::UmfPackLU<SparseMatrix> umf;
  Eigen::KLU<SparseMatrix> klu;
  Eigen::SparseLU<SparseMatrix, Eigen::COLAMDOrdering<int>> slu;
  Eigen::CholmodSimplicialLDLT<SparseMatrix, Eigen::Lower> chol;
};

LinearSolver::LinearSolver(LinearSolverKind kind) : kind_(kind), impl_(std::make_unique<Impl>()) {}
LinearSolver::~LinearSolver() = default;

bool LinearSolver::Factorize(const SparseMatrix& A, int pattern_version) {
  const bool analyse = pattern_version != version_;
  version_ = pattern_version;
  if (analyse) ++symbolic_count_;
  ++numeric_count_;
  switch (kind_) {
    case LinearSolverKind::kUmfpack:
      if (analyse) impl_->umf.analyzePattern(A);
      impl_->umf.factorize(A);
      return impl_->umf.info() == Eigen::Success;
    case LinearSolverKind::kKlu:
      if (analyse) impl_->klu.analyzePattern(A);
      impl_->klu.factorize(A);
      return impl_->klu.info() == Eigen::Success;
    case LinearSolverKind::kSparseLU:
      if (analyse) impl_->slu.analyzePattern(A);
      impl_->slu.factorize(A);
      return impl_->slu.info() == Eigen::Success;
    case LinearSolverKind::kCholmod:
      if (analyse) impl_->chol.analyzePattern(A);
      impl_->chol.factorize(A);
      return impl_->chol.info() == Eigen::Success;
  }
  return false;
}

Eigen::VectorXd LinearSolver::Solve(const Eigen::VectorXd& b) const {
  switch (kind_) {
    case LinearSolverKind::kUmfpack: return impl_->umf.solve(b);
    case LinearSolverKind::kKlu: return impl_->klu.solve(b);
    case LinearSolverKind::kSparseLU: return impl_->slu.solve(b);
    case LinearSolverKind::kCholmod: return impl_->chol.solve(b);
  }
  return {};
}

}  // namespace ale
