// The Simbody bridge: a flexible link clamped to a rigid hub on a pin, integrated by the coupled
// generalized-α stepper, against the same pendulum built from Simbody rigid bodies (the rigid
// limit), the coupling constraints at every step, and the State bookkeeping.
#include <gtest/gtest.h>

#include <cmath>

#include "SimTKsimbody.h"
#include "ale/bridge/flexible_body_subsystem.hpp"
#include "ale/bridge/generalized_alpha_stepper.hpp"
#include "ale/errors.hpp"

namespace {

using namespace SimTK;

constexpr double kL = 1.0, kW = 0.05, kH = 0.05, kRho = 7850.0, kG = 9.81;
constexpr double kHubMass = 2.0;
const SimTK::Inertia kHubInertia(0.01, 0.01, 0.02);

ale::BoxMeshSpec BeamMesh(int elements) {
  ale::BoxMeshSpec ms;
  ms.length = kL;
  ms.width = kW;
  ms.height = kH;
  ms.elements = elements;
  ms.placement.R.col(0) = ale::Vec3::UnitY();
  ms.placement.R.col(1) = ale::Vec3::UnitZ();
  ms.placement.R.col(2) = ale::Vec3::UnitX();  // along +X from the pin
  return ms;
}

// θ(t) of the hub of the flexible pendulum (stiff link, E) at the times `ts`; also returns the
// largest coupling violations seen after any step.
std::vector<double> FlexiblePendulum(double E, const std::vector<double>& ts, double* max_pos_err, double* max_slope_err,
                                     double h = 2e-3) {
  MultibodySystem system;
  SimbodyMatterSubsystem matter(system);
  GeneralForceSubsystem forces(system);
  Force::Gravity gravity(forces, matter, -YAxis, kG);
  ale::bridge::FlexibleBodySubsystem flex(system);
  Body::Rigid hub_body(MassProperties(kHubMass, Vec3(0), kHubInertia));
  MobilizedBody::Pin hub(matter.Ground(), Transform(), hub_body, Transform());
  ale::BodyOptions bo;
  bo.material = ale::Material{E, 0.3, kRho};
  ale::Model& model = flex.updModel();
  const int beam = model.AddBody(BeamMesh(4), bo);
  model.SetGravity(ale::Vec3(0, -kG, 0));
  flex.addFaceClamp(beam, 0, hub);
  State s = system.realizeTopology();
  ale::bridge::StepperOptions opt;
  opt.max_step = h;
  opt.integrator.rho_inf = 0.8;
  ale::bridge::GeneralizedAlphaStepper stepper(system, flex, opt);
  stepper.initialize(s);
  std::vector<double> theta;
  *max_pos_err = 0;
  *max_slope_err = 0;
  for (double t : ts) {
    while (stepper.getTime() < t - 1e-12) {
      const ale::StepReport r = stepper.stepTo(std::min(t, stepper.getTime() + h));
      EXPECT_TRUE(r.ok) << r.message;
      if (!r.ok) return theta;
      *max_pos_err = std::max(*max_pos_err, stepper.getCouplingPositionError());
      *max_slope_err = std::max(*max_slope_err, stepper.getCouplingSlopeError());
    }
    theta.push_back(hub.getOneQ(stepper.getState(), 0));
  }
  return theta;
}

// The same pendulum with the link as a rigid body of the beam's mass and inertia (Simbody only).
std::vector<double> RigidPendulum(const std::vector<double>& ts) {
  MultibodySystem system;
  SimbodyMatterSubsystem matter(system);
  GeneralForceSubsystem forces(system);
  Force::Gravity gravity(forces, matter, -YAxis, kG);
  const double m = kRho * kL * kW * kH;
  // Box inertia about its centre: axes X (length L), Y (width W), Z (height H).
  const Inertia I_c(m * (kW * kW + kH * kH) / 12, m * (kL * kL + kH * kH) / 12, m * (kL * kL + kW * kW) / 12);
  MassProperties beam_mp(m, Vec3(kL / 2, 0, 0), I_c.shiftFromMassCenter(Vec3(-kL / 2, 0, 0), m));
  Body::Rigid hub_body(MassProperties(kHubMass, Vec3(0), kHubInertia));
  MobilizedBody::Pin hub(matter.Ground(), Transform(), hub_body, Transform());
  Body::Rigid link_body(beam_mp);
  MobilizedBody::Weld link(hub, Transform(), link_body, Transform());
  State s = system.realizeTopology();
  RungeKuttaMersonIntegrator integ(system);
  integ.setAccuracy(1e-10);
  TimeStepper ts_(system, integ);
  ts_.initialize(s);
  std::vector<double> theta;
  for (double t : ts) {
    ts_.stepTo(t);
    theta.push_back(hub.getOneQ(integ.getState(), 0));
  }
  return theta;
}

TEST(BridgeCoupling, StiffFlexibleLinkMatchesTheRigidPendulum) {
  // E = 2e13 Pa: the static self-weight tip deflection qL⁴/(8EI) is 2.3e-6 m, so the flexible
  // pendulum differs from the rigid one by O(1e-6) rad; the step error of generalized-α at
  // h = 2 ms is O((ωh)²) ≈ 1e-5 relative. Tolerance 2e-4 rad on a swing of π/2.
  const std::vector<double> ts{0.25, 0.5, 0.75, 1.0};
  double pos_err = 0, slope_err = 0;
  const std::vector<double> flex = FlexiblePendulum(2e13, ts, &pos_err, &slope_err);
  const std::vector<double> rigid = RigidPendulum(ts);
  ASSERT_EQ(flex.size(), ts.size());
  double worst = 0;
  for (size_t i = 0; i < ts.size(); ++i) {
    EXPECT_NEAR(flex[i], rigid[i], 2e-4) << "t = " << ts[i];
    worst = std::max(worst, std::abs(flex[i] - rigid[i]));
  }
  std::printf("theta(1 s): flexible %.9f, rigid %.9f; max |diff| %.2e rad; coupling errors %.1e m, %.1e\n",
              flex.back(), rigid.back(), worst, pos_err, slope_err);
  EXPECT_LT(rigid.back(), -0.5);  // it did swing (released horizontal, gravity −Y)
  // The couplings are solved with Newton to the residual tolerance: violations ≤ 1e-9 m / 1e-9.
  EXPECT_LT(pos_err, 1e-9);
  EXPECT_LT(slope_err, 1e-9);
}

TEST(BridgeCoupling, StateHoldsTheFlexibleCoordinates) {
  MultibodySystem system;
  SimbodyMatterSubsystem matter(system);
  ale::bridge::FlexibleBodySubsystem flex(system);
  ale::BodyOptions bo;
  bo.material = ale::Material{2e11, 0.3, kRho};
  const int beam = flex.updModel().AddBody(BeamMesh(2), bo);
  (void)beam;
  State s = system.realizeTopology();
  system.realizeModel(s);
  const int n = flex.getModel().num_coordinates();
  EXPECT_EQ(flex.getNumFlexCoordinates(s), n);
  EXPECT_EQ(flex.getFlexQ(s).size(), n);
  EXPECT_LT((flex.getFlexQ(s) - flex.getModel().q()).norm(), 1e-15);
  Eigen::VectorXd v = Eigen::VectorXd::LinSpaced(n, 0.0, 1.0);
  flex.setFlexQDot(s, v);
  EXPECT_LT((flex.getFlexQDot(s) - v).norm(), 1e-15);
  EXPECT_THROW(flex.setFlexQ(s, Eigen::VectorXd::Zero(n + 1)), ale::InvalidArgument);
  EXPECT_THROW(flex.addFaceClamp(5, 0, matter.Ground()), ale::InvalidArgument);
  EXPECT_THROW(flex.addFaceClamp(0, 7, matter.Ground()), ale::InvalidArgument);
  EXPECT_THROW(flex.addNodeBall(0, 1000, matter.Ground(), Vec3(0)), ale::InvalidArgument);
}

}  // namespace
