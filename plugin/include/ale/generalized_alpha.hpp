// Generalized-α time integration of the index-3 DAE M q̈ + f(q, q̇, t) + Φ_qᵀλ = 0, Φ = 0
// (Chung & Hulbert 1993 in the form of Arnold & Brüls 2007; notes §7), with Newton on the
// accelerations and multipliers, a scaled iteration matrix, convergence on residual and
// increment, and step rejection with retry at half the step.
#pragma once

#include <functional>
#include <string>

#include "ale/dae_system.hpp"
#include "ale/newton.hpp"

namespace ale {

struct GeneralizedAlphaOptions {
  double rho_inf = 0.9;  ///< spectral radius at infinite frequency, in [0, 1]; 1 = no numerical dissipation
  NewtonOptions newton;
  int max_halvings = 10;  ///< a failing step is retried with h/2 up to this many times
  void Validate() const;
};

/// The method's parameters for ρ∞ (notes §7).
struct GeneralizedAlphaParameters {
  double alpha_m, alpha_f, beta, gamma;
  static GeneralizedAlphaParameters FromRhoInf(double rho_inf);
};

struct StepReport {
  bool ok = false;
  double h_used = 0.0;      ///< the smallest sub-step that was needed
  int substeps = 0;         ///< sub-steps taken to cover the step
  int newton_iterations = 0;
  int rejections = 0;
  std::string message;      ///< failure reason
};

class GeneralizedAlpha {
 public:
  GeneralizedAlpha(DaeSystem& system, const GeneralizedAlphaOptions& options);

  /// Reads the system's state at t0 and computes consistent initial accelerations and
  /// multipliers from [M Φ_qᵀ; Φ_q 0][q̈; λ] = [−f; 0] (exact when the constraints are
  /// scleronomic and linear in q, or q̇0 = 0).
  void Initialize(double t0);

  /// Advances by h (in sub-steps of h/2^k if Newton fails); on failure the state is left at
  /// the last accepted sub-step and `ok` is false.
  StepReport Step(double h);

  /// Re-reads the system state after the caller changed it (element insertion, ...),
  /// keeping the integrator's acceleration-like history given in unknown space.
  void Reset(double t, const Eigen::VectorXd& qdd, const Eigen::VectorXd& a_pseudo, const Eigen::VectorXd& lambda);

  double time() const { return t_; }
  const Eigen::VectorXd& lambda() const { return lambda_; }
  const Eigen::VectorXd& accelerations() const { return qdd_; }
  const Eigen::VectorXd& pseudo_accelerations() const { return a_; }
  long factorizations() const { return kkt_.linear_solver().numeric_count(); }
  long symbolic_factorizations() const { return kkt_.linear_solver().symbolic_count(); }
  const GeneralizedAlphaParameters& parameters() const { return p_; }

 private:
  bool TryStep(double h, int* iterations, std::string* why);

  DaeSystem& sys_;
  GeneralizedAlphaOptions opt_;
  GeneralizedAlphaParameters p_;
  KktSolver kkt_;
  double t_ = 0.0;
  Eigen::VectorXd q_, v_, qdd_, a_, lambda_;
  SparseMatrix A_;
  Eigen::VectorXd diag_;
};

}  // namespace ale
