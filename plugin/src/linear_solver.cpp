#include "ale/linear_solver.hpp"

#include <Eigen/CholmodSupport>
#include <Eigen/KLUSupport>
#include <Eigen/SparseLU>
#include <Eigen/UmfPackSupport>

#include "ale/errors.hpp"
#include "block_tridiagonal_lu.hpp"

namespace ale {

LinearSolverKind ParseLinearSolverKind(const std::string& name) {
  if (name == "auto") return LinearSolverKind::kAuto;
  if (name == "umfpack") return LinearSolverKind::kUmfpack;
  if (name == "klu") return LinearSolverKind::kKlu;
  if (name == "sparselu") return LinearSolverKind::kSparseLU;
  if (name == "cholmod") return LinearSolverKind::kCholmod;
  if (name == "blocklu") return LinearSolverKind::kBlockLU;
  throw InvalidArgument("ale::ParseLinearSolverKind: linear solver '" + name +
                        "' is unknown (use auto, umfpack, klu, sparselu, cholmod or blocklu)");
}

const char* LinearSolverName(LinearSolverKind kind) {
  switch (kind) {
    case LinearSolverKind::kAuto: return "auto";
    case LinearSolverKind::kUmfpack: return "umfpack";
    case LinearSolverKind::kKlu: return "klu";
    case LinearSolverKind::kSparseLU: return "sparselu";
    case LinearSolverKind::kCholmod: return "cholmod";
    case LinearSolverKind::kBlockLU: return "blocklu";
  }
  return "?";
}

struct LinearSolver::Impl {
  Eigen::UmfPackLU<SparseMatrix> umf;
  Eigen::KLU<SparseMatrix> klu;
  Eigen::SparseLU<SparseMatrix, Eigen::COLAMDOrdering<int>> slu;
  Eigen::CholmodSimplicialLDLT<SparseMatrix, Eigen::Lower> chol;
  Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> llt;
  detail::BlockTridiagonalLU block;
  int block_version = -1;
  bool block_ok = false;  // the analysed pattern has narrow enough levels
};

LinearSolver::LinearSolver(LinearSolverKind kind) : kind_(kind), impl_(std::make_unique<Impl>()) {}
LinearSolver::~LinearSolver() = default;

bool LinearSolver::Factorize(const SparseMatrix& A, int pattern_version, bool symmetric) {
  ++numeric_count_;
  used_cholesky_ = false;
  if (kind_ == LinearSolverKind::kAuto && symmetric) {
    if (chol_version_ != pattern_version) {
      impl_->llt.analyzePattern(A);
      chol_version_ = pattern_version;
      ++symbolic_count_;
    }
    impl_->llt.factorize(A);
    if (impl_->llt.info() == Eigen::Success) {
      used_cholesky_ = true;
      last_backend_ = "cholmod-llt";
      return true;
    }
    // not positive definite: LU below
  }
  used_block_ = false;
  if (kind_ == LinearSolverKind::kBlockLU) {
    if (impl_->block_version != pattern_version) {
      impl_->block_ok = impl_->block.Analyze(A);
      impl_->block_version = pattern_version;
      ++symbolic_count_;
    }
    if (impl_->block_ok && impl_->block.Factorize(A, threads_, symmetric)) {
      used_block_ = true;
      last_backend_ = impl_->block.cholesky() ? "blocklu-cholesky" : "blocklu";
      return true;
    }
    // levels too wide or a singular diagonal block: general sparse LU below
  }
  const bool analyse = pattern_version != version_;
  version_ = pattern_version;
  if (analyse) ++symbolic_count_;
  const bool lu_fallback = kind_ == LinearSolverKind::kAuto || kind_ == LinearSolverKind::kBlockLU;
  last_backend_ = LinearSolverName(lu_fallback ? LinearSolverKind::kSparseLU : kind_);
  switch (kind_) {
    case LinearSolverKind::kUmfpack:
      if (analyse) impl_->umf.analyzePattern(A);
      impl_->umf.factorize(A);
      return impl_->umf.info() == Eigen::Success;
    case LinearSolverKind::kKlu:
      if (analyse) impl_->klu.analyzePattern(A);
      impl_->klu.factorize(A);
      return impl_->klu.info() == Eigen::Success;
    case LinearSolverKind::kAuto:
    case LinearSolverKind::kBlockLU:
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
  if (used_cholesky_) return impl_->llt.solve(b);
  if (used_block_) return impl_->block.Solve(b);
  switch (kind_) {
    case LinearSolverKind::kUmfpack: return impl_->umf.solve(b);
    case LinearSolverKind::kKlu: return impl_->klu.solve(b);
    case LinearSolverKind::kAuto:
    case LinearSolverKind::kBlockLU:
    case LinearSolverKind::kSparseLU: return impl_->slu.solve(b);
    case LinearSolverKind::kCholmod: return impl_->chol.solve(b);
  }
  return {};
}

}  // namespace ale
