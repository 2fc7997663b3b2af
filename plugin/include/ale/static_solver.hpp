// Statics with load stepping: F^e(q) − λ Q(q) + Φ_qᵀ μ = 0, Φ(q) = 0 for λ from 0 to 1.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "ale/dae_system.hpp"
#include "ale/newton.hpp"

namespace ale {

/// Where a load stepping stands after a converged increment: what SolveStatic needs to continue
/// it as if it had never stopped (checkpoints). Vectors in unknown / multiplier space.
struct StaticProgress {
  double lambda = 0.0;     ///< load factor reached
  double increment = 0.0;  ///< the increment the next step tries (before the grid and 1 − λ cap it)
  double last_step = 0.0;  ///< the last converged increment (secant predictor)
  int steps = 0;           ///< converged increments so far
  long newton_iterations = 0;
  int cuts = 0;
  Eigen::VectorXd mu;              ///< multipliers of the converged state
  Eigen::VectorXd q_prev, mu_prev;  ///< the converged state before it (secant predictor)
  /// Earlier converged states for the polynomial predictor (StaticOptions::predictor_order),
  /// oldest first, the most recent (q_prev) last; empty for the secant predictor.
  std::vector<double> history_lambda;
  std::vector<Eigen::VectorXd> history_q, history_mu;
};

struct StaticOptions {
  int load_steps = 10;        ///< number of equal increments (fixed stepping), or initial count (adaptive)
  bool adaptive = false;      ///< grow the increment when Newton converges easily, cut it on failure
  double min_increment = 1e-7;
  double max_increment = 0.25;
  int target_iterations = 8;  ///< adaptive: grow the increment after steps needing at most this many iterations
  int max_cuts = 40;          ///< halvings of a failing increment before giving up
  /// Predictor of an increment: 1 extrapolates the last two converged states linearly (secant);
  /// p = 2 … 4 the Lagrange polynomial through the last p + 1 (fewer at the start of the path).
  int predictor_order = 1;
  /// Stations: every `station_every`-th converged increment (counted from λ = 0, as on_step
  /// sees them; a scene writes its output there) and the one reaching λ = 1 converge to
  /// newton's tolerances. The increments between, stepping stones of the path, stop at residual
  /// and increment tolerances multiplied by this factor. The states at the stations are the same
  /// to newton's tolerances (an equilibrium at λ does not depend on how λ was reached; the looser
  /// stones only change the predictors); 1 converges every increment fully.
  double intermediate_loosening = 1.0;
  int station_every = 1;
  /// True if the `increment`-th converged increment (1-based), ending at `lambda`, is a station.
  bool IsStation(long increment, double lambda) const;
  NewtonOptions newton;
  /// Called after every converged increment with the load factor reached and Newton iterations.
  std::function<void(double lambda, int iterations)> on_step;
  std::function<bool()> stop_requested;
  /// Called after every converged increment (after on_step) with the stepping's progress.
  std::function<void(const StaticProgress&)> on_progress;
  /// Continue a stepping from `resume` (the system's state is its converged one at resume->lambda)
  /// instead of starting at λ = 0. With modified Newton (newton.reuse_tangent > 1) the first
  /// increment forms a fresh iteration matrix, so only full Newton repeats the uninterrupted run.
  const StaticProgress* resume = nullptr;
  void Validate() const;
};

struct StaticResult {
  bool converged = false;
  double lambda = 0.0;  ///< load factor reached
  int steps = 0;
  long newton_iterations = 0;
  int cuts = 0;
  std::string message;
};

/// Runs the load stepping from the system's current state (which must be in equilibrium at λ = 0,
/// or at options.resume->lambda).
/// On failure the state of the last converged increment is kept.
StaticResult SolveStatic(DaeSystem& system, const StaticOptions& options);

}  // namespace ale
