// The Simbody bridge: a flexible link clamped to a rigid hub on a pin, integrated by the coupled
// generalized-α stepper, against the same pendulum built from Simbody rigid bodies (the rigid
// limit), the coupling constraints at every step, and the State bookkeeping.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "SimTKsimbody.h"
#include "ale/bridge/flexible_body_subsystem.hpp"
#include "ale/bridge/generalized_alpha_stepper.hpp"
#include "ale/errors.hpp"
#include "ale/generalized_alpha.hpp"
#include "ale/momentum.hpp"
#include "ale/remesh.hpp"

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
                                     double h = 2e-3, bool welded_free_body = false) {
  MultibodySystem system;
  SimbodyMatterSubsystem matter(system);
  GeneralForceSubsystem forces(system);
  Force::Gravity gravity(forces, matter, -YAxis, kG);
  ale::bridge::FlexibleBodySubsystem flex(system);
  // welded_free_body: the hub's mass is split between the pin body and a second body on a free
  // mobilizer (quaternions) held to it by a Simbody Constraint::Weld; the beam is clamped to the
  // second one. Same mechanism, now through Simbody's own constraints and a q̇ ≠ u mobilizer.
  const double share = welded_free_body ? 0.5 : 1.0;
  Body::Rigid hub_body(MassProperties(share * kHubMass, Vec3(0), kHubInertia * share));
  MobilizedBody::Pin hub(matter.Ground(), Transform(), hub_body, Transform());
  std::unique_ptr<MobilizedBody::Free> carrier;
  std::unique_ptr<Constraint::Weld> weld;
  if (welded_free_body) {
    carrier = std::make_unique<MobilizedBody::Free>(matter.Ground(), Transform(), hub_body, Transform());
    weld = std::make_unique<Constraint::Weld>(hub, Transform(), *carrier, Transform());
  }
  ale::BodyOptions bo;
  bo.material = ale::Material{E, 0.3, kRho};
  ale::Model& model = flex.updModel();
  const int beam = model.AddBody(BeamMesh(4), bo);
  model.SetGravity(ale::Vec3(0, -kG, 0));
  if (welded_free_body)
    flex.addFaceClamp(beam, 0, *carrier);
  else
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
      *max_pos_err = std::max({*max_pos_err, stepper.getCouplingPositionError(), stepper.getSimbodyConstraintError()});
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

TEST(BridgeCoupling, SimbodyConstraintsAndFreeMobilizersWork) {
  // The same stiff pendulum with the beam clamped to a free-floating body that a Simbody
  // Constraint::Weld holds to the pin body: the motion is the rigid pendulum's (tolerance as
  // above; measured in the same range) and the weld holds to the Newton tolerance.
  const std::vector<double> ts{0.25, 0.5};
  double pos_err = 0, slope_err = 0;
  const std::vector<double> flex = FlexiblePendulum(2e13, ts, &pos_err, &slope_err, 2e-3, true);
  const std::vector<double> rigid = RigidPendulum(ts);
  ASSERT_EQ(flex.size(), ts.size());
  for (size_t i = 0; i < ts.size(); ++i) EXPECT_NEAR(flex[i], rigid[i], 2e-4) << "t = " << ts[i];
  std::printf("welded free carrier: theta(0.5 s) %.9f vs rigid %.9f\n", flex.back(), rigid.back());
  EXPECT_LT(pos_err, 1e-9);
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

// A beam deploying through an exit guide on a free hub; after 0.3 s the event hook splits the
// boundary element. The State's layout changes (more flexible z), while the time, the rigid q
// and u, and a z variable of another subsystem (a Measure::Integrate in the force subsystem,
// which the coupled stepper does not integrate) survive unchanged, and the couplings hold.
TEST(BridgeCoupling, RemeshKeepsTheRestOfTheState) {
  MultibodySystem system;
  SimbodyMatterSubsystem matter(system);
  GeneralForceSubsystem forces(system);
  ale::bridge::FlexibleBodySubsystem flex(system);
  Measure::Integrate other(forces, Measure::Constant(forces, 0.0), Measure::Constant(forces, 42.0));
  Body::Rigid hub_body(MassProperties(kHubMass, Vec3(0), kHubInertia));
  MobilizedBody::Pin hub(matter.Ground(), Transform(), hub_body, Transform());
  ale::BodyOptions bo;
  bo.material = ale::Material{7e10, 0.0, 2700};
  const auto build = [&](const std::vector<double>& layers) {
    auto m = std::make_unique<ale::Model>();
    ale::BoxMeshSpec ms = BeamMesh(static_cast<int>(layers.size()) - 1);
    ms.length = layers.back();
    ms.layer_h = layers;
    ms.placement.origin = ale::Vec3(layers.back(), 0, 0);  // tip (h = 0) at x = L, exit layer at x = 0
    ms.placement.R.col(0) = ale::Vec3::UnitZ();
    ms.placement.R.col(1) = ale::Vec3::UnitY();
    ms.placement.R.col(2) = -ale::Vec3::UnitX();
    m->AddBody(ms, bo);
    m->Prescribe(m->mesh(0).layer_coordinate(m->mesh(0).num_layers() - 1), [](double t, double* q, double* v, double* a) {
      *q = 1.0 + 0.5 * t;
      *v = 0.5;
      *a = 0.0;
    });
    return m;
  };
  flex.replaceModel(std::shared_ptr<ale::Model>(build({0.0, 0.5, 1.0})));
  flex.addExitGuide(0, -1, hub);
  {  // the beam starts turning with the hub (v = ω × r on every nodal vector): consistent velocities
    ale::Model& m = flex.updModel();
    for (int n = 0; n < m.mesh(0).num_nodes(); ++n)
      for (int c = 0; c < 4; ++c) {
        const int k = m.mesh(0).node_coordinate(n, 3 * c);
        m.upd_v().segment<3>(k) = ale::Vec3(0, 0, 0.5).cross(ale::Vec3(m.q().segment<3>(k)));
      }
  }
  State s = system.realizeTopology();
  system.realizeModel(s);
  hub.setOneU(s, 0, 0.5);
  other.setValue(s, 42.0);
  ale::bridge::StepperOptions opt;
  opt.max_step = 2.5e-3;
  ale::bridge::GeneralizedAlphaStepper stepper(system, flex, opt);
  bool split = false;
  stepper.setEventHook([&](ale::bridge::RemeshRequest& req) {
    if (split || req.t < 0.3 - 1e-9) return;
    const ale::Model& m = *req.model;
    const double h_exit = m.q()[m.mesh(0).layer_coordinate(2)];
    auto next = build({0.0, 0.5, 1.0, h_exit});
    const ale::TransferHistory th = ale::TransferBodyState(m, {req.qdd, req.a_pseudo}, 0, {0, 1, -1, 2}, next.get());
    req.new_model = std::move(next);
    req.new_qdd = th.qdd;
    req.new_a_pseudo = th.a_pseudo;
    split = true;
  });
  stepper.initialize(s);
  const int n_before = flex.getNumFlexCoordinates(stepper.getState());
  const double L_start = matter.calcSystemMomentumAboutGroundOrigin(stepper.getState())[0][2] +
                         ale::CalcAngularMomentum(flex.getModel(), ale::Vec3::Zero()).z();
  ASSERT_TRUE(stepper.stepTo(0.3).ok);
  ASSERT_TRUE(split);
  const State& after = stepper.getState();
  EXPECT_GT(flex.getNumFlexCoordinates(after), n_before);
  EXPECT_EQ(flex.getFlexQ(after).size(), flex.getModel().num_coordinates());
  EXPECT_NEAR(after.getTime(), 0.3, 1e-12);
  EXPECT_DOUBLE_EQ(other.getValue(after), 42.0);  // the other subsystem's z survived
  const double theta = hub.getOneQ(after, 0);
  EXPECT_GT(theta, 0.1);  // the hub kept turning
  // Nothing acts about the pin: L_z after the split equals L_z at the start and later on (the
  // hub slows down as the beam deploys). The difference is the integrator's (the same without the
  // split: 5.0e-3, 5.3e-4, 2.3e-4 relative at h = 10, 5, 2.5 ms); bound 1e-3 at h = 2.5 ms.
  const auto Lz = [&](const State& st) {
    return matter.calcSystemMomentumAboutGroundOrigin(st)[0][2] + ale::CalcAngularMomentum(flex.getModel(), ale::Vec3::Zero()).z();
  };
  const double L_after = Lz(after);
  ASSERT_TRUE(stepper.stepTo(0.5).ok);
  EXPECT_GT(hub.getOneQ(stepper.getState(), 0), theta);
  EXPECT_NEAR(Lz(stepper.getState()), L_after, 1e-3 * std::abs(L_after));
  EXPECT_NEAR(L_after, L_start, 1e-3 * std::abs(L_start));
  EXPECT_EQ(stepper.getNumRemeshes(), 1);
  EXPECT_LT(stepper.getCouplingPositionError(), 1e-9);
}

// The ball coupling against the plug-in's own spherical joint: a beam whose root corner node is
// tied by a ball to Simbody's Ground swings exactly like the same beam with that node pinned in
// the model (Model::PinNode) — two independent implementations of one constraint.
TEST(BridgeCoupling, BallToGroundMatchesThePluginsPinnedNode) {
  ale::BodyOptions bo;
  bo.material = ale::Material{2e11, 0.3, kRho};
  const double h = 2e-3, t_end = 0.2;
  // (a) the plug-in alone
  ale::Model ref;
  ref.AddBody(BeamMesh(2), bo);
  ref.SetGravity(ale::Vec3(0, 0, -kG));
  ref.PinNode(0, 0);
  ref.PinNode(0, 1);  // two root nodes on a line along Y: a hinge about Y; gravity −Z swings it
  ref.Finalize();
  ale::GeneralizedAlphaOptions go;
  go.rho_inf = 0.8;
  ale::GeneralizedAlpha ga(ref, go);
  ga.Initialize(0.0);
  while (ga.time() < t_end - 1e-12) ASSERT_TRUE(ga.Step(h).ok);
  // (b) the same two nodes held by ball couplings to Ground
  MultibodySystem system;
  SimbodyMatterSubsystem matter(system);
  ale::bridge::FlexibleBodySubsystem flex(system);
  flex.updModel().AddBody(BeamMesh(2), bo);
  flex.updModel().SetGravity(ale::Vec3(0, 0, -kG));
  for (int node : {0, 1}) {
    const ale::Vec3 p = flex.getModel().q().segment<3>(flex.getModel().mesh(0).node_coordinate(node, 0));
    flex.addNodeBall(0, node, matter.Ground(), Vec3(p.x(), p.y(), p.z()));
  }
  State s = system.realizeTopology();
  ale::bridge::StepperOptions opt;
  opt.max_step = h;
  opt.integrator = go;
  ale::bridge::GeneralizedAlphaStepper stepper(system, flex, opt);
  stepper.initialize(s);
  ASSERT_TRUE(stepper.stepTo(t_end).ok);
  const double diff = (flex.getModel().q() - ref.q()).lpNorm<Eigen::Infinity>();
  const double tip_drop = -ref.Position(0, ale::Vec3(kW / 2, kH / 2, kL)).z();
  std::printf("ball vs PinNode after %.1f s: max coordinate difference %.2e (tip dropped %.3f m)\n", t_end, diff, tip_drop);
  EXPECT_GT(tip_drop, 0.05);
  EXPECT_LT(diff, 1e-8);
  EXPECT_LT(stepper.getCouplingPositionError(), 1e-12);
}

}  // namespace
