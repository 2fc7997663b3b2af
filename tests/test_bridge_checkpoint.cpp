// GeneralizedAlphaStepper::getCheckpoint()/restore() (ale/bridge/stepper_checkpoint.hpp): a run
// continued from a checkpoint in a system built anew repeats the uninterrupted run bit for bit —
// the Simbody State's q, u, z, the flexible mesh and its events, the counters — before and
// after a boundary-element split; a checkpoint that does not fit the system is refused with a
// message naming what differs.
#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "SimTKsimbody.h"
#include "ale/bridge/flexible_body_subsystem.hpp"
#include "ale/bridge/generalized_alpha_stepper.hpp"
#include "ale/errors.hpp"
#include "ale/variable_length_body.hpp"

namespace {

using ale::bridge::GeneralizedAlphaStepper;
using ale::bridge::StepperCheckpoint;

// A hub free on a pin about Z, spinning at 1 rad/s, with a beam deploying at 1 m/s through an
// exit guide at its origin: 2 elements of 0.6 m outside, split when the exit element exceeds
// L_max = 0.9 m (t = 0.3 s).
struct Rig {
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter;
  ale::bridge::FlexibleBodySubsystem flex;
  SimTK::MobilizedBody::Pin hub;
  SimTK::State state;
  Rig() : matter(system), flex(system) {
    SimTK::Body::Rigid body(SimTK::MassProperties(1.0, SimTK::Vec3(0), SimTK::Inertia(5, 5, 5)));
    hub = SimTK::MobilizedBody::Pin(matter.Ground(), SimTK::Transform(), body, SimTK::Transform());
    ale::VariableLengthBodySpec spec;
    spec.width = 0.154;
    spec.thickness = 0.00952;
    spec.axis = ale::Vec3::UnitX();
    spec.thickness_direction = ale::Vec3::UnitY();
    spec.options.material = ale::Material{6.8335e10, 0.0, 2738.6};
    spec.length = 1.2;
    spec.elements = 2;
    spec.law = ale::MaterialLaw::ConstantSpeed(1.0);
    spec.policy.max_length = 0.9;
    spec.policy.nominal = 0.6;
    spec.policy.min_length = 0.01;
    flex.addVariableLengthBody(spec, hub);
    state = system.realizeTopology();
    hub.setOneU(state, 0, 1.0);
  }
  static ale::bridge::StepperOptions Options() {
    ale::bridge::StepperOptions o;
    o.max_step = 5e-3;
    o.integrator.rho_inf = 0.8;
    return o;
  }
};

void ExpectSameVector(const SimTK::Vector& a, const SimTK::Vector& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (int i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]) << what << "[" << i << "]";
}

void ExpectSameRun(Rig& a, const GeneralizedAlphaStepper& sa, Rig& b, const GeneralizedAlphaStepper& sb) {
  EXPECT_EQ(sa.getTime(), sb.getTime());
  ExpectSameVector(sa.getState().getQ(), sb.getState().getQ(), "q");
  ExpectSameVector(sa.getState().getU(), sb.getState().getU(), "u");
  ExpectSameVector(sa.getState().getZ(), sb.getState().getZ(), "z");
  EXPECT_EQ(a.flex.getModel().q(), b.flex.getModel().q());
  EXPECT_EQ(a.flex.getModel().v(), b.flex.getModel().v());
  const auto& ea = a.flex.getVariableLengthBody(0).events();
  const auto& eb = b.flex.getVariableLengthBody(0).events();
  ASSERT_EQ(ea.size(), eb.size());
  for (size_t i = 0; i < ea.size(); ++i) {
    EXPECT_EQ(ea[i].t, eb[i].t);
    EXPECT_EQ(ea[i].energy_after, eb[i].energy_after);
    EXPECT_EQ(ea[i].angular_momentum_jump, eb[i].angular_momentum_jump);
  }
  EXPECT_EQ(sa.getNumSteps(), sb.getNumSteps());
  EXPECT_EQ(sa.getNumNewtonIterations(), sb.getNumNewtonIterations());
  EXPECT_EQ(sa.getNumRemeshes(), sb.getNumRemeshes());
}

TEST(BridgeCheckpoint, RestoredStepperRepeatsTheRunBitForBitAcrossASplit) {
  Rig a;
  GeneralizedAlphaStepper sa(a.system, a.flex, Rig::Options());
  sa.initialize(a.state);
  ASSERT_TRUE(sa.stepTo(0.2).ok);
  const StepperCheckpoint before = sa.getCheckpoint();  // 2 elements, no event yet
  EXPECT_TRUE(before.variable_length.at(0).events.empty());
  ASSERT_TRUE(sa.stepTo(0.35).ok);
  const StepperCheckpoint after = sa.getCheckpoint();  // 3 elements, one split
  ASSERT_EQ(after.variable_length.at(0).events.size(), 1u);
  EXPECT_EQ(after.variable_length[0].layers.size(), 4u);
  EXPECT_EQ(after.flex_q.size(), a.flex.getModel().num_coordinates());
  ASSERT_TRUE(sa.stepTo(0.4).ok);

  {  // from before the split: the restored run splits itself
    Rig b;
    GeneralizedAlphaStepper sb(b.system, b.flex, Rig::Options());
    sb.restore(b.state, before);
    EXPECT_EQ(sb.getTime(), before.t);
    EXPECT_EQ(b.flex.getNumFlexCoordinates(sb.getState()), b.flex.getModel().num_coordinates());
    ASSERT_TRUE(sb.stepTo(0.35).ok);
    ASSERT_TRUE(sb.stepTo(0.4).ok);
    ExpectSameRun(a, sa, b, sb);
  }
  {  // from after it: the mesh (4 layers) and the event list are rebuilt
    Rig b;
    GeneralizedAlphaStepper sb(b.system, b.flex, Rig::Options());
    sb.restore(b.state, after);
    EXPECT_EQ(b.flex.getVariableLengthBody(0).num_elements(), 3);
    EXPECT_EQ(b.flex.getVariableLengthBody(0).events().size(), 1u);
    ASSERT_TRUE(sb.stepTo(0.4).ok);
    ExpectSameRun(a, sa, b, sb);
  }
}

TEST(BridgeCheckpoint, CheckpointThatDoesNotFitIsRefusedNamingWhat) {
  Rig a;
  GeneralizedAlphaStepper sa(a.system, a.flex, Rig::Options());
  sa.initialize(a.state);
  ASSERT_TRUE(sa.stepTo(0.02).ok);
  const StepperCheckpoint good = sa.getCheckpoint();
  const auto message = [](StepperCheckpoint c) {
    Rig b;
    GeneralizedAlphaStepper sb(b.system, b.flex, Rig::Options());
    try {
      sb.restore(b.state, c);
    } catch (const ale::InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  StepperCheckpoint c = good;
  c.variable_length.clear();
  EXPECT_NE(message(c).find("variable-length bodies"), std::string::npos) << message(c);
  c = good;
  c.rigid_x.resize(2);
  EXPECT_NE(message(c).find("rigid unknowns"), std::string::npos) << message(c);
  c = good;
  c.coupling_geometry.pop_back();
  EXPECT_NE(message(c).find("coupling geometry"), std::string::npos) << message(c);
  c = good;
  c.u.resize(3);
  EXPECT_NE(message(c).find("generalized speeds"), std::string::npos) << message(c);
  c = good;
  c.t = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message(c).find("not finite"), std::string::npos) << message(c);
  EXPECT_EQ(message(good), "no error");
  GeneralizedAlphaStepper fresh(a.system, a.flex, Rig::Options());
  EXPECT_THROW(fresh.getCheckpoint(), ale::InvalidArgument);  // nothing to save before initialize()
}

}  // namespace
