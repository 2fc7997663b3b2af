// StepperCheckpoint: everything a GeneralizedAlphaStepper needs to continue a run as if it had
// never stopped, as plain data (no Simbody types), so that a caller can store it as it likes:
//
//   const ale::bridge::StepperCheckpoint c = stepper.getCheckpoint();   // after an accepted step
//   ... write c, stop; later build the same system again, then ...
//   stepper.restore(system.realizeTopology(), c);                      // instead of initialize()
//
// It holds the Simbody State's variables (time, q, u, z of every subsystem — the flexible
// coordinates are the flexible subsystem's z — and the discrete variables of plain types, among
// them the number of flexible coordinates), the flexible model's global q, v, q̈, the node layers
// and events of every variable-length body, the coupled DAE's rigid unknowns and the attachment
// geometry its couplings were resolved with, and the generalized-α history (q̈, pseudo-
// accelerations, multipliers, the controller's next sub-step, modified Newton's kept tangent).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "ale/generalized_alpha.hpp"
#include "ale/variable_length_body.hpp"

namespace ale::bridge {

struct StepperCheckpoint {
  double t = 0.0;  ///< time of the accepted state

  // ---- the Simbody State (System-wide layout) ----
  Eigen::VectorXd q, u, z;
  /// A discrete variable of a plain type (int, bool, double): Simbody's own flags and the
  /// flexible coordinate count. Variables of other types keep the values of the State given to
  /// restore() (the system built as before gives them the same).
  struct Discrete {
    enum class Type : int { kInt = 0, kBool = 1, kReal = 2 };
    int subsystem = 0, index = 0;
    Type type = Type::kReal;
    double value = 0.0;
  };
  std::vector<Discrete> discrete;

  // ---- the flexible model ----
  Eigen::VectorXd flex_q, flex_v, flex_a;  ///< global layout of the ale::Model
  struct VariableLength {
    std::vector<double> layers;        ///< node layers' material coordinates, tip to exit
    std::vector<RemeshEvent> events;   ///< its splits and merges so far
  };
  std::vector<VariableLength> variable_length;  ///< one per variable-length body, in order

  // ---- the coupled DAE ----
  /// Rigid unknowns (free mobilities, in u-space since the couplings were last resolved), their
  /// rates and accelerations.
  Eigen::VectorXd rigid_x, rigid_u, rigid_a;
  /// The attachment geometry of the couplings as resolved at the start or the last remesh
  /// (stations and slopes in the body frames, reel origins), in coupling order.
  std::vector<double> coupling_geometry;

  // ---- the integrator ----
  Eigen::VectorXd qdd, a_pseudo, lambda;  ///< generalized-α history, unknown / multiplier space
  double next_step = 0.0;                 ///< the step controller's next sub-step (0: none)
  KeptTangent tangent;                    ///< modified Newton's kept iteration matrix (uses −1: none)

  long steps = 0, newton_iterations = 0, remeshes = 0;  ///< the stepper's counters
};

}  // namespace ale::bridge
