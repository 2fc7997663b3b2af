// GeneralizedAlphaStepper: integrates a MultibodySystem with ALE–ANCF bodies by the
// generalized-α method for index-3 DAEs (ale::GeneralizedAlpha), the Simbody matter through its
// public API and the flexible part sparse, with the rigid–flexible couplings of the
// FlexibleBodySubsystem enforced exactly by Lagrange multipliers.
//
//   GeneralizedAlphaStepper stepper(system, flex, options);
//   stepper.initialize(state);            // consistent accelerations and multipliers
//   while (stepper.getTime() < t_end) stepper.stepTo(stepper.getTime() + report_interval);
//   const SimTK::State& s = stepper.getState();   // rigid q, u and flexible z at that time
//
// Element insertion and removal: an event hook runs after every accepted step; it may replace
// the flexible model (e.g. with a split boundary element) and return the new model's
// pseudo-accelerations; the stepper then re-sizes the State's flexible variables (Model stage)
// keeping every other variable of the State, rebuilds the couplings and continues with the
// integrator's history transferred.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "SimTKsimbody.h"
#include "ale/bridge/flexible_body_subsystem.hpp"
#include "ale/bridge/stepper_checkpoint.hpp"
#include "ale/generalized_alpha.hpp"

namespace ale::bridge {

struct StepperOptions {
  GeneralizedAlphaOptions integrator;  ///< ρ∞, Newton tolerances, halvings
  double max_step = 1e-3;              ///< h [s]: stepTo takes steps of at most this size
  void Validate() const;
};

/// What an event hook sees and may change after an accepted step.
struct RemeshRequest {
  double t = 0.0;
  const Model* model = nullptr;              ///< the current flexible model (accepted state)
  Eigen::VectorXd qdd, a_pseudo;             ///< its accelerations and pseudo-accelerations (global layout)
  std::unique_ptr<Model> new_model;          ///< set by the hook to replace the model
  Eigen::VectorXd new_qdd, new_a_pseudo;     ///< the new model's history (global layout)
  std::string kind, detail;                  ///< for the event log ("insert", "remove")
};

class GeneralizedAlphaStepper {
 public:
  using EventHook = std::function<void(RemeshRequest&)>;

  GeneralizedAlphaStepper(const SimTK::MultibodySystem& system, FlexibleBodySubsystem& flex,
                          const StepperOptions& options = StepperOptions());
  ~GeneralizedAlphaStepper();

  /// Starts from `s` (time, rigid q and u, flexible z; realized or not): resolves the couplings
  /// at the poses of `s`, and computes consistent accelerations and multipliers.
  void initialize(const SimTK::State& s);
  /// Advances to time t in steps of at most max_step. On failure the state stays at the last
  /// accepted step and the report says why (ok = false).
  StepReport stepTo(double t);

  /// The accepted state and everything the stepper carries from step to step (checkpoints,
  /// stepper_checkpoint.hpp). Call after initialize()/restore(), between stepTo() calls.
  StepperCheckpoint getCheckpoint() const;
  /// Instead of initialize(): continues from checkpoint `c` of a stepper on the same system
  /// (built again the same way: the same bodies, couplings, forces and options; its
  /// variable-length bodies still as built). `s` is a State of that system (realizeTopology()'s):
  /// its discrete variables, time, q, u and z are replaced by the checkpoint's, the
  /// variable-length bodies are remeshed to the checkpoint's layers with its events, and the
  /// couplings and the integrator's history are those of the checkpoint, so that stepTo() then
  /// repeats the run that wrote it bit for bit. Throws ale::InvalidArgument naming what does not
  /// fit (sizes of the state, bodies, couplings).
  void restore(const SimTK::State& s, const StepperCheckpoint& c);

  const SimTK::State& getState() const;  ///< realized to Velocity
  double getTime() const;
  void setEventHook(EventHook hook);

  /// Coupling violations of the current state: positions [m] and slopes [-] (max abs).
  double getCouplingPositionError() const;
  double getCouplingSlopeError() const;
  /// Simbody's own holonomic constraint errors (max abs).
  double getSimbodyConstraintError() const;
  /// The multipliers of the coupling rows (reactions on the flexible nodes, N).
  Eigen::VectorXd getCouplingMultipliers() const;
  long getNumSteps() const;
  long getNumNewtonIterations() const;
  long getNumRemeshes() const;
  int getNumRigidUnknowns() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ale::bridge
