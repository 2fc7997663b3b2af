// Generalized-α time integration of the index-3 DAE M q̈ + f(q, q̇, t) + Φ_qᵀλ = 0, Φ = 0
// (Chung & Hulbert 1993 in the form of Arnold & Brüls 2007; notes §7), with Newton on the
// accelerations and multipliers, a scaled iteration matrix, convergence on residual and
// increment, and step rejection with retry at half the step.
//
// Step control. A step whose Newton iteration fails (or whose state the system reports as
// unhealthy: non-finite, inverted element) is retried with half the sub-step, at most
// `max_halvings` times; after two consecutive accepted sub-steps the sub-step doubles again, and
// every call of Step(h) starts from h (or, with error control, from the controller's last size).
//
// Optional local-error control (`error_control.enabled`, off by default so that fixed-step
// results stay as they were): the local truncation error of the Newmark-type displacement update
// is estimated from the difference between the corrected displacement and its second-order
// Taylor predictor, e = q_{n+1} − (q_n + h q̇_n + h²/2 q̈_n) minus the part the method integrates
// exactly, which gives (Géradin & Cardona 2001, §7.4; Zienkiewicz & Xie 1991)
//     e ≈ (β − 1/6) h² (q̈_{n+1} − q̈_n),
// measured as ε = max_i |e_i| / (abs_tol + rel_tol |q_i|). A sub-step with ε > 1 is rejected;
// the next size is h · min(max_growth, max(min_shrink, safety · ε^(−1/3))) (e = O(h³)), never
// larger than the h given to Step (an output interval) and never below h / 2^max_halvings.
#pragma once

#include <functional>
#include <string>

#include "ale/dae_system.hpp"
#include "ale/newton.hpp"

namespace ale {

/// Local-error-based step-size control (see the file comment). Off by default.
struct StepSizeControl {
  bool enabled = false;
  double rel_tol = 1e-4;    ///< relative to |q_i|
  double abs_tol = 1e-7;    ///< [units of q: m, or 1 for slopes]
  double safety = 0.9;      ///< factor on the optimal size
  double max_growth = 2.0;  ///< the sub-step grows by at most this factor per accepted sub-step
  double min_shrink = 0.2;  ///< and shrinks by at most this factor per rejection
  void Validate() const;
};

struct GeneralizedAlphaOptions {
  double rho_inf = 0.9;  ///< spectral radius at infinite frequency, in [0, 1]; 1 = no numerical dissipation
  NewtonOptions newton;
  int max_halvings = 10;  ///< a failing step is retried with h/2 up to this many times
  StepSizeControl error_control;
  /// Ask the system to check every accepted sub-step (DaeSystem::DiagnoseState: non-finite
  /// values, inverted elements); an unhealthy state is rejected like a Newton failure.
  bool check_health = true;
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
  int rejections = 0;        ///< sub-steps rejected (Newton failure, unhealthy state or local error)
  int error_rejections = 0;  ///< of which rejected by the local-error test
  double max_error = 0.0;    ///< largest accepted local-error ratio ε (error control only)
  std::string message;      ///< failure reason
};

/// The iterate at which modified Newton formed the iteration matrix it keeps factorised
/// (newton.reuse_tangent > 1), so that a checkpoint can carry it: RestoreTangent re-forms the
/// same matrix and a resumed run repeats the uninterrupted one.
struct KeptTangent {
  int uses = -1;  ///< Newton solves made with it so far; −1: none kept
  double t = 0.0, h = 0.0;  ///< the sub-step's end time and size (the matrix depends on h)
  Eigen::VectorXd q, v, qdd, lambda;  ///< the iterate, in unknown space
  /// The back-off of the reuse across steps (kept whether or not a matrix is): sub-steps that
  /// still start with a fresh matrix, and the length of the next back-off.
  int backoff_steps = 0, backoff_length = 1;
  /// The contraction rate θ = |Δ_k| / |Δ_{k−1}| last measured with a kept matrix (0: none yet;
  /// kept whether or not a matrix is). The first increment of a carried matrix in the next
  /// sub-step is judged with it (Hairer & Wanner's η_old^0.8), so that a step can end after one
  /// solve when that increment is small enough.
  double theta = 0.0;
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
  const GeneralizedAlphaOptions& options() const { return opt_; }
  /// Modified Newton (newton.reuse_tangent = k > 1) keeps a factorised iteration matrix for up
  /// to k solves, across steps of the same size too (the matrix depends on h); it is renewed
  /// when the residual does not halve, h or the pattern changes, and after Initialize/Reset.
  /// A matrix carried into a sub-step that then stalls (or fails) was out of date for the motion
  /// (a spinning body turns it by a step's rotation): the next `backoff` sub-steps start with a
  /// fresh one, the back-off doubling (up to 256) each time a carried matrix stalls again and
  /// halving when one serves. Slow motion thus keeps the reuse; fast rotation tends to full
  /// Newton at the start of each step (modified Newton within it).
  /// This drops the matrix (not the back-off).
  void InvalidateTangent() { kept_.uses = -1; }
  /// The kept iteration matrix's iterate (uses = −1: none, or none valid for the system's
  /// present pattern).
  KeptTangent kept_tangent() const;
  /// After Reset: re-forms the iteration matrix at k's iterate and factorises it, so that the
  /// next steps reuse it as the run that saved k would have. Nothing is kept when k.uses < 0,
  /// or when modified Newton is off. Throws ale::InvalidArgument for vectors of the wrong size;
  /// returns false (nothing kept) if the matrix cannot be factorised.
  bool RestoreTangent(const KeptTangent& k);
  /// The sub-step size the error controller will try next (0: none yet, Step(h) tries h).
  double next_step_size() const { return h_next_; }
  /// Restores the controller's next size (checkpoints: resuming gives the same step sequence).
  void set_next_step_size(double h) { h_next_ = h; }

 private:
  /// One sub-step of size h; commits the state and returns true on success. `error` receives
  /// ε (error control; 0 otherwise); a converged sub-step with ε > 1 is not committed.
  bool TryStep(double h, int* iterations, std::string* why, double* error);

  DaeSystem& sys_;
  GeneralizedAlphaOptions opt_;
  GeneralizedAlphaParameters p_;
  KktSolver kkt_;
  double t_ = 0.0;
  Eigen::VectorXd q_, v_, qdd_, a_, lambda_;
  SparseMatrix A_;
  Eigen::VectorXd diag_;
  double h_next_ = 0.0;
  /// Forms A_ (and diag_) at an iterate of a sub-step of size h ending at t1 and factorises it,
  /// recording the iterate in kept_ (uses = 0); false if the matrix is singular.
  bool FactorizeAt(double t1, double h, const Eigen::VectorXd& q, const Eigen::VectorXd& v, const Eigen::VectorXd& qdd,
                   const Eigen::VectorXd& lam, bool assemble);
  // The factorisation kept for modified Newton (kept_.uses = −1: none valid) and the pattern
  // version it was made for.
  KeptTangent kept_;
  int factor_pattern_ = -1;
};

}  // namespace ale
