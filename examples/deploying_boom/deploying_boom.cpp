// A deploying boom on an existing Simbody model: a hub on a pin about Z, driven by a constant
// motor torque, pays out an aluminium strip at 0.5 m/s through an exit 0.2 m from its axis. The
// library splits the boom's boundary element as it grows, inside the stepper. Prints the hub rate,
// the boom's length and element count; exits non-zero if a step fails, the exit coupling is
// violated, or the boom did not grow as its law says.
#include <cmath>
#include <cstdio>

#include "SimTKsimbody.h"
#include "ale/bridge/flexible_body_subsystem.hpp"
#include "ale/bridge/generalized_alpha_stepper.hpp"

int main() {
  using namespace SimTK;
  // ---- the rigid model, as the user already has it ----
  MultibodySystem system;
  SimbodyMatterSubsystem matter(system);
  GeneralForceSubsystem forces(system);
  Body::Rigid hub_body(MassProperties(20.0, Vec3(0), Inertia(0.5)));
  MobilizedBody::Pin hub(matter.Ground(), Transform(), hub_body, Transform());
  Force::MobilityConstantForce motor(forces, hub, 0, 1.0);  // 1 N m about Z

  // ---- the deploying boom: set-up beyond the rigid model ----
  ale::bridge::FlexibleBodySubsystem flex(system);
  ale::VariableLengthBodySpec boom;                   // 50 mm x 2 mm strip, thin along Z
  boom.width = 0.05;
  boom.thickness = 0.002;
  boom.axis = ale::Vec3::UnitX();                     // leaves the exit along the hub's X
  boom.thickness_direction = ale::Vec3::UnitZ();
  boom.length = 0.8;                                  // 0.8 m out at t = 0, in 2 elements
  boom.options.material = ale::Material{7e10, 0.0, 2700};
  boom.law = ale::MaterialLaw::ConstantSpeed(0.5);    // pays out 0.5 m/s
  flex.addVariableLengthBody(boom, hub, Transform(Vec3(0.2, 0, 0)));  // exit 0.2 m off the axis
  State state = system.realizeTopology();
  ale::bridge::StepperOptions options;
  options.max_step = 2e-3;
  ale::bridge::GeneralizedAlphaStepper stepper(system, flex, options);
  stepper.initialize(state);
  // ---- end of the set-up ----

  const ale::VariableLengthBody& b = flex.getVariableLengthBody(0);
  for (int k = 1; k <= 8; ++k) {
    const ale::StepReport r = stepper.stepTo(0.25 * k);
    if (!r.ok) {
      std::fprintf(stderr, "step failed: %s\n", r.message.c_str());
      return 1;
    }
    std::printf("t = %.2f s  hub rate %.4f rad/s  boom %.3f m in %d elements  coupling error %.1e m\n",
                stepper.getTime(), hub.getOneU(stepper.getState(), 0), b.exit_h(), b.num_elements(),
                stepper.getCouplingPositionError());
  }
  for (const ale::RemeshEvent& e : b.events()) std::printf("  %s\n", e.Describe().c_str());
  const bool grew = std::abs(b.exit_h() - 1.8) < 1e-9 && !b.events().empty();
  return grew && stepper.getCouplingPositionError() < 1e-8 ? 0 : 1;
}
