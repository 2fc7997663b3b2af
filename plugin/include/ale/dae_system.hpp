// The interface the Newton-based solvers (statics, generalized-α) see: an index-3 DAE
//   M(q) q̈ + f(q, q̇, t) + Φ_qᵀ λ = 0,   Φ(q, t) = 0        (seed Eq. 26)
// over the unknown coordinates (fixed and prescribed coordinates are the system's business).
#pragma once

#include <string>

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace ale {

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

class DaeSystem {
 public:
  virtual ~DaeSystem() = default;
  virtual int num_unknowns() const = 0;
  virtual int num_multipliers() const = 0;

  /// At time t with unknown-space q, v = q̇, a = q̈ and multipliers λ:
  ///   r   = M a + f(q, v, t) + Φ_qᵀ λ     (num_unknowns)
  ///   phi = Φ(q, t)                        (num_multipliers)
  /// and, if A is non-null, the (n + m) square iteration matrix
  ///   A = [ cM M + cC ∂f/∂v + cK ∂(M a + f + Φ_qᵀλ)/∂q ,  Φ_qᵀ ;  Φ_q , 0 ]
  /// whose sparsity pattern stays the same while pattern_version() does.
  /// `force_scale` (optional) receives a magnitude of the forces in r, for relative tolerances.
  virtual void Evaluate(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v, const Eigen::VectorXd& a,
                        const Eigen::VectorXd& lambda, double cM, double cC, double cK, Eigen::VectorXd* r,
                        Eigen::VectorXd* phi, SparseMatrix* A, double* force_scale) = 0;

  /// Changes whenever the structure (unknowns, multipliers, pattern) changes.
  virtual int pattern_version() const = 0;

  /// Current unknown-space state (coordinates, velocities, accelerations).
  virtual void GetState(Eigen::VectorXd* q, Eigen::VectorXd* v, Eigen::VectorXd* a) const = 0;
  /// Stores a state at time t (prescribed coordinates follow t).
  virtual void SetState(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v, const Eigen::VectorXd& a) = 0;

  /// True if the iteration matrix is symmetric (no ALE terms, no Kelvin–Voigt damping, no
  /// non-symmetric load stiffness): lets the solvers use a Cholesky factorisation.
  virtual bool symmetric_tangent() const { return false; }

  /// Health of the state last passed to Evaluate or SetState, at time t: empty if healthy,
  /// else the cause and where (non-finite coordinate, inverted element, ...). The integrators
  /// call it on every accepted step and after a failed one. Default: no check.
  virtual std::string DiagnoseState(double t) const {
    (void)t;
    return {};
  }

  /// Mixed-stress ("MIP") Newton of Magisano, Leonetti & Garcea (CMAME 2017): `dq` is the
  /// increment (unknown space) that led to the next iterate; the tangents assembled until the
  /// next call then take their geometric stiffness from the stress of the strain linearised
  /// along dq instead of the strain itself. Residuals are unchanged, so the converged solution
  /// is too. nullptr returns to the standard tangent. Returns false if the system has no such
  /// tangent (default), in which case the call has no effect.
  virtual bool SetTangentIncrement(const Eigen::VectorXd* dq) {
    (void)dq;
    return false;
  }

  /// Threads the solvers may use for the factorisation of this system's iteration matrix
  /// (the system's own thread count: Model::SetThreads). Default 1.
  virtual int threads() const { return 1; }

  /// Scales every external load (statics: the load factor λ of the load stepping).
  virtual void SetLoadFactor(double factor) = 0;
};

}  // namespace ale
