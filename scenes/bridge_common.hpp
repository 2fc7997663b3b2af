// Shared pieces of the Simbody-bridge scenes: beam set-up, initial conditions, energies of the
// coupled system, the time loop with recording and frames, and Simbody decorations as render
// primitives.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "SimTKsimbody.h"
#include "ale/bridge/flexible_body_subsystem.hpp"
#include "ale/bridge/generalized_alpha_stepper.hpp"
#include "scene.hpp"
#include "scene_common.hpp"

namespace ale::scenes {

struct BeamSpec {
  double length = 1, width = 0.1, height = 0.1;
  int elements = 4;
  Material material;
  Vec3 root = Vec3::Zero();  ///< centroid of the root face (layer 0); the beam runs along +X
};
/// From the parameters length, width, height, E, nu, rho, elements.
BeamSpec BeamSpecFrom(const ParamSet& p);
/// Adds the beam (width along Y, height along Z) to the model; returns its body index.
int AddBeamAlongX(Model& model, const BeamSpec& b, const ElementOptions& eo);
/// Bends a beam added by AddBeamAlongX (still in its reference configuration) into the static
/// equilibrium of the same beam clamped at its root under the tip force F_y = 3 EI δ / L³ (the
/// force that gives tip deflection δ by linear theory; EI about Z, width along Y).
void PreloadChordwise(Model* model, int body, const BeamSpec& b, const ElementOptions& eo, double delta);
/// Velocities of a rigid rotation ω about the origin: every nodal vector coordinate gets ω × (it).
void SetRigidRotationVelocity(Model* model, int body, const Vec3& omega);

bridge::StepperOptions StepperOptionsFrom(const ParamSet& p);

/// The smooth spin-up law of Kane, Ryan & Banerjee (1987), a mobilizer angle prescribed at
/// position level (a Simbody Motion::Custom implementation, exact first and second derivatives):
///   θ = (Ω/T)(t²/2 + (T/2π)²(cos(2πt/T) − 1))  for t ≤ T,   θ = Ω(t − T/2)  after;
/// T = 0 gives the constant rate θ = Ω t.
class SmoothSpinUpMotion : public SimTK::Motion::Custom::Implementation {
 public:
  SmoothSpinUpMotion(double omega, double T) : omega_(omega), T_(T) {}
  Implementation* clone() const override { return new SmoothSpinUpMotion(*this); }
  SimTK::Motion::Level getLevel(const SimTK::State&) const override { return SimTK::Motion::Position; }
  void calcPrescribedPosition(const SimTK::State& s, int, SimTK::Real* q) const override { *q = Eval(s.getTime(), 0); }
  void calcPrescribedPositionDot(const SimTK::State& s, int, SimTK::Real* q) const override { *q = Eval(s.getTime(), 1); }
  void calcPrescribedPositionDotDot(const SimTK::State& s, int, SimTK::Real* q) const override { *q = Eval(s.getTime(), 2); }
  /// θ (k = 0), θ̇ (k = 1), θ̈ (k = 2) at t.
  double Eval(double t, int k) const;

 private:
  double omega_, T_;
};

/// E_kin, E_strain, E_grav, E_total, E_damp of the coupled system (rigid kinetic and potential
/// energies from Simbody, flexible ones from the model; E_damp = 0: these scenes have no damping).
std::vector<double> CoupledEnergyValues(const SimTK::MultibodySystem& system, const bridge::FlexibleBodySubsystem& flex,
                                        const SimTK::State& s);

/// Ground decoration for the hub scenes: a grey post below the pin (along −Z) and a base plate.
void AddPedestal(SimTK::SimbodyMatterSubsystem& matter);

/// The rigid bodies' decorations at the poses of `s` as render primitives.
std::vector<render::RigidPrimitive> RigidPrimitives(const SimTK::SimbodyMatterSubsystem& matter, const SimTK::State& s);

/// Starts the stepper from `s` (stepper.initialize), or, when the run resumes
/// (rec.resume_from()), from the checkpoint's stepper state (stepper.restore on `s`, a State of
/// the system built again as for a fresh run). Throws CheckpointError for a checkpoint without
/// a stepper state.
void StartCoupled(bridge::GeneralizedAlphaStepper& stepper, const SimTK::State& s, Recorder& rec);

/// Steps from the stepper's time to t_end in steps of dt, with a row every output_every steps,
/// frames when the recorder wants them, step-cut events and interrupt checks. Records the largest
/// coupling violation (summary: max_coupling_error_m, max_coupling_slope_error). Checkpoints:
/// writes one when the recorder says one is due and when it stops on an interrupt (the stepper's
/// state and `values`, a scene's running values); on resume (the stepper started by
/// StartCoupled) it takes `values` from the checkpoint and continues after its step.
void RunCoupled(const SimTK::MultibodySystem& system, const bridge::FlexibleBodySubsystem& flex,
                bridge::GeneralizedAlphaStepper& stepper, const ParamSet& p, Recorder& rec,
                const std::function<std::vector<double>()>& sensors, const std::vector<std::string>& names,
                double t_end = -1.0,  ///< −1: the parameter t_end
                bool sensors_every_step = false,  ///< call sensors() after every step (rows still every output_every)
                const RunningValues& values = {});

}  // namespace ale::scenes
