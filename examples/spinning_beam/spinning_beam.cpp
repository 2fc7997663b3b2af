// A Simbody hub free on a pin about Z with a flexible ALE–ANCF beam clamped to it, spun up by a
// constant torque for 0.5 s. Prints the hub rate and the beam's tip position; exits non-zero if
// the coupling or the solver fails.
#include <cstdio>

#include "SimTKsimbody.h"
#include "ale/bridge/flexible_body_subsystem.hpp"
#include "ale/bridge/generalized_alpha_stepper.hpp"

int main() {
  using namespace SimTK;
  MultibodySystem system;
  SimbodyMatterSubsystem matter(system);
  GeneralForceSubsystem forces(system);
  ale::bridge::FlexibleBodySubsystem flex(system);

  Body::Rigid hub_body(MassProperties(5.0, Vec3(0), Inertia(0.1)));
  MobilizedBody::Pin hub(matter.Ground(), Transform(), hub_body, Transform());
  Force::MobilityConstantForce motor(forces, hub, 0, 2.0);  // 2 N m about Z

  ale::BoxMeshSpec beam;  // 1 m aluminium strip along +X, 40 mm wide (Y), 4 mm thick (Z)
  beam.length = 1.0;
  beam.width = 0.04;
  beam.height = 0.004;
  beam.elements = 4;
  beam.placement.R.col(0) = ale::Vec3::UnitY();
  beam.placement.R.col(1) = ale::Vec3::UnitZ();
  beam.placement.R.col(2) = ale::Vec3::UnitX();
  ale::BodyOptions options;
  options.material = ale::Material{7e10, 0.0, 2700};
  const int b = flex.updModel().AddBody(beam, options);
  flex.addFaceClamp(b, 0, hub);  // the root face welded to the hub

  State state = system.realizeTopology();
  ale::bridge::StepperOptions opt;
  opt.max_step = 1e-3;
  ale::bridge::GeneralizedAlphaStepper stepper(system, flex, opt);
  stepper.initialize(state);
  for (int k = 1; k <= 5; ++k) {
    const ale::StepReport r = stepper.stepTo(0.1 * k);
    if (!r.ok) {
      std::fprintf(stderr, "step failed: %s\n", r.message.c_str());
      return 1;
    }
    const ale::Vec3 tip = flex.getModel().Position(b, ale::Vec3(0.02, 0.002, 1.0));
    std::printf("t = %.1f s  hub rate %.4f rad/s  tip (%.5f, %.5f, %.5f) m  coupling error %.1e m\n", stepper.getTime(),
                hub.getOneU(stepper.getState(), 0), tip.x(), tip.y(), tip.z(), stepper.getCouplingPositionError());
  }
  return stepper.getCouplingPositionError() < 1e-8 ? 0 : 1;
}
