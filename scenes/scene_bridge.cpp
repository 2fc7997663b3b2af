// Scenes on the Simbody bridge (issue 5): flexible beams coupled to Simbody rigid bodies.
//   spinup    — Kane, Ryan & Banerjee (1987): a cantilever on a hub driven by a prescribed spin-up law
//   free_spin — a hub free on its pin with a bent beam clamped to it, nothing external acting
#include <cmath>
#include <limits>
#include <memory>

#include "SimTKsimbody.h"
#include "ale/bridge/flexible_body_subsystem.hpp"
#include "ale/bridge/generalized_alpha_stepper.hpp"
#include "ale/momentum.hpp"
#include "bridge_common.hpp"
#include "scene_common.hpp"

namespace ale::scenes {
namespace {

using SimTK::MobilizedBody;

std::vector<ParamSpec> BeamParams(const std::string& L, const std::string& W, const std::string& H, const std::string& E,
                                  const std::string& rho) {
  return {
      RealParam("length", L, "m", "beam length outside the hub (along X at t = 0)", 0, 1e4, true),
      RealParam("width", W, "m", "section side in the plane of rotation (Y at t = 0)", 0, 1e3, true),
      RealParam("height", H, "m", "section side along the pin axis Z", 0, 1e3, true),
      RealParam("E", E, "Pa", "Young's modulus", 0, 1e15, true),
      RealParam("nu", "0", "-", "Poisson's ratio (0 avoids Poisson locking of the ANCF solid)", -0.999999, 0.499999),
      RealParam("rho", rho, "kg/m^3", "density", 0, 1e6, true),
  };
}

class SpinUpScene : public Scene {
 public:
  std::string name() const override { return "spinup"; }
  std::string summary() const override {
    return "cantilever on a rigid hub (Simbody pin about +Z) spun up by a prescribed law, Kane, Ryan & Banerjee 1987";
  }
  std::vector<ParamSpec> params() const override {
    std::vector<ParamSpec> p = BeamParams("10", "0.0775", "0.00516", "7e10", "3000");
    const std::vector<ParamSpec> more = {
        RealParam("omega_s", "6", "rad/s", "final hub angular velocity Omega_s", -1e3, 1e3),
        RealParam("T", "15", "s", "spin-up time: theta = (Omega_s/T)(t^2/2 + (T/2pi)^2 (cos(2pi t/T) - 1)) for t <= T, "
                  "Omega_s (t - T/2) after", 0, 1e6, true),
        RealParam("hub_radius", "0", "m", "distance from the pin axis to the beam root (along X)", 0, 1e3),
        ElementsParam(10),
        QuadratureParam(),
        ElasticPathParam(),
        LockingParam("decoupled"),
        LinearSolverParam(),
        ReuseTangentParam(),
        DtParam("0.01"),
        TEndParam("20"),
        RhoInfParam("0.8"),
        OutputEveryParam(5),
        ThreadsParam(),
        CheckpointEveryParam(),
    };
    p.insert(p.end(), more.begin(), more.end());
    return p;
  }
  bool SupportsCheckpoints(const ParamSet&) const override { return true; }

  ViewDefaults default_view() const override { return ViewDefaults::DownTheSpinAxis(); }
  void Run(const ParamSet& p, Recorder& rec) override {
    SimTK::MultibodySystem system;
    SimTK::SimbodyMatterSubsystem matter(system);
    bridge::FlexibleBodySubsystem flex(system);
    const double R = p.real("hub_radius");
    SimTK::Body::Rigid hub_body(SimTK::MassProperties(1.0, SimTK::Vec3(0), SimTK::UnitInertia(1.0)));
    hub_body.addDecoration(SimTK::Transform(SimTK::Rotation(M_PI / 2, SimTK::XAxis)),
                           SimTK::DecorativeCylinder(std::max(0.05, R), 0.05).setColor(SimTK::Gray));
    MobilizedBody::Pin hub(matter.Ground(), SimTK::Transform(), hub_body, SimTK::Transform());
    AddPedestal(matter);
    SimTK::Motion::Custom motion(hub, new SmoothSpinUpMotion(p.real("omega_s"), p.real("T")));

    BeamSpec bs = BeamSpecFrom(p);
    bs.root = Vec3(R, 0, 0);
    const int beam = AddBeamAlongX(flex.updModel(), bs, ElementOptionsFrom(p));
    flex.updModel().SetThreads(ThreadsFrom(p));
    flex.addFaceClamp(beam, 0, hub);
    SimTK::State s = system.realizeTopology();

    bridge::GeneralizedAlphaStepper stepper(system, flex, StepperOptionsFrom(p));
    StartCoupled(stepper, s, rec);
    BeamSensors tip;
    tip.width = bs.width;
    tip.height = bs.height;
    double chord_min = 0, chord_max = 0;
    const auto sensors = [&] {
      const Model& m = flex.getModel();
      std::vector<double> v = tip.Tip(m, bs.length);
      const double th = hub.getOneQ(stepper.getState(), 0);
      const double chord = -std::sin(th) * v[0] + std::cos(th) * v[1];
      chord_min = std::min(chord_min, chord);
      chord_max = std::max(chord_max, chord);
      v.push_back(th);
      v.push_back(chord);
      for (double e : CoupledEnergyValues(system, flex, stepper.getState())) v.push_back(e);
      v.push_back(stepper.getCouplingPositionError());
      return v;
    };
    std::vector<std::string> names = BeamSensors::TipNames();
    for (const char* n : {"hub_angle", "tip_chordwise"}) names.push_back(n);
    for (const auto& n : EnergyNames()) names.push_back(n);
    names.push_back("coupling_error");
    RunCoupled(system, flex, stepper, p, rec, sensors, names, -1.0, false,
               {{"tip_chordwise_min", &chord_min}, {"tip_chordwise_max", &chord_max}});
    rec.SetResult("tip_chordwise_min", chord_min);
    rec.SetResult("tip_chordwise_max", chord_max);
  }
};

class FreeSpinScene : public Scene {
 public:
  std::string name() const override { return "free_spin"; }
  std::string summary() const override {
    return "rigid hub free on a pin about +Z with a bent beam clamped to it, spinning; nothing external acts "
           "(angular momentum and energy are conserved)";
  }
  std::vector<ParamSpec> params() const override {
    std::vector<ParamSpec> p = BeamParams("2", "0.05", "0.01", "7e10", "3000");
    const std::vector<ParamSpec> more = {
        RealParam("omega0", "2", "rad/s", "initial angular velocity of hub and beam (rigid rotation)", -1e3, 1e3),
        RealParam("hub_inertia", "1", "kg m^2", "hub moment of inertia about the pin", 0, 1e9, true),
        RealParam("delta0", "0.05", "m",
                  "initial chordwise bend: static deflection under the tip force 3 EI delta0 / L^3 (along +Y) of the "
                  "beam clamped to the hub; released at t = 0 rotating rigidly with the hub",
                  -1e3, 1e3),
        ElementsParam(4),
        QuadratureParam(),
        ElasticPathParam(),
        LockingParam("decoupled"),
        LinearSolverParam(),
        ReuseTangentParam(),
        DtParam("1e-3"),
        TEndParam("2"),
        RhoInfParam("1"),
        OutputEveryParam(10),
        ThreadsParam(),
        CheckpointEveryParam(),
    };
    p.insert(p.end(), more.begin(), more.end());
    return p;
  }
  bool SupportsCheckpoints(const ParamSet&) const override { return true; }

  ViewDefaults default_view() const override { return ViewDefaults::DownTheSpinAxis(); }
  void Run(const ParamSet& p, Recorder& rec) override {
    SimTK::MultibodySystem system;
    SimTK::SimbodyMatterSubsystem matter(system);
    bridge::FlexibleBodySubsystem flex(system);
    const double J = p.real("hub_inertia");
    SimTK::Body::Rigid hub_body(SimTK::MassProperties(1.0, SimTK::Vec3(0), SimTK::Inertia(J, J, J)));
    hub_body.addDecoration(SimTK::Transform(SimTK::Rotation(M_PI / 2, SimTK::XAxis)),
                           SimTK::DecorativeCylinder(0.05, 0.03).setColor(SimTK::Gray));
    MobilizedBody::Pin hub(matter.Ground(), SimTK::Transform(), hub_body, SimTK::Transform());
    AddPedestal(matter);
    BeamSpec bs = BeamSpecFrom(p);
    Model& model = flex.updModel();
    const int beam = AddBeamAlongX(model, bs, ElementOptionsFrom(p));
    model.SetThreads(ThreadsFrom(p));
    PreloadChordwise(&model, beam, bs, ElementOptionsFrom(p), p.real("delta0"));
    const double w0 = p.real("omega0");
    SetRigidRotationVelocity(&model, beam, Vec3(0, 0, w0));
    flex.addFaceClamp(beam, 0, hub);
    SimTK::State s = system.realizeTopology();
    hub.setOneU(s, 0, w0);

    bridge::GeneralizedAlphaStepper stepper(system, flex, StepperOptionsFrom(p));
    StartCoupled(stepper, s, rec);
    BeamSensors tip;
    tip.width = bs.width;
    tip.height = bs.height;
    const auto Lz = [&] {
      const SimTK::SpatialVec mom = matter.calcSystemMomentumAboutGroundOrigin(stepper.getState());
      return mom[0][2] + CalcAngularMomentum(flex.getModel(), Vec3::Zero()).z();
    };
    double Lz0 = Lz();  // on resume: the checkpoint's (RunCoupled)
    double E0 = std::numeric_limits<double>::quiet_NaN(), max_dE = 0, max_dL = 0;
    const auto sensors = [&] {
      const Model& m = flex.getModel();
      std::vector<double> v = tip.Tip(m, bs.length);
      const double th = hub.getOneQ(stepper.getState(), 0);
      v.push_back(th);
      v.push_back(hub.getOneU(stepper.getState(), 0));
      v.push_back(-std::sin(th) * v[0] + std::cos(th) * v[1]);
      const double L = Lz();
      v.push_back(L);
      const std::vector<double> e = CoupledEnergyValues(system, flex, stepper.getState());
      if (E0 != E0) E0 = e[3];
      max_dE = std::max(max_dE, std::abs(e[3] - E0));
      max_dL = std::max(max_dL, std::abs(L - Lz0));
      for (double x : e) v.push_back(x);
      v.push_back(stepper.getCouplingPositionError());
      return v;
    };
    std::vector<std::string> names = BeamSensors::TipNames();
    for (const char* n : {"hub_angle", "hub_rate", "tip_chordwise", "Lz"}) names.push_back(n);
    for (const auto& n : EnergyNames()) names.push_back(n);
    names.push_back("coupling_error");
    RunCoupled(system, flex, stepper, p, rec, sensors, names, -1.0, false,
               {{"Lz0", &Lz0}, {"E_total0", &E0}, {"max_E_total_drift_J", &max_dE}, {"max_Lz_drift", &max_dL}});
    rec.SetResult("Lz0", Lz0);
    rec.SetResult("max_Lz_drift_rel", max_dL / std::max(std::abs(Lz0), 1e-300));
    rec.SetResult("E_total0", E0);
    rec.SetResult("max_E_total_drift_J", max_dE);
  }
};

}  // namespace

std::unique_ptr<Scene> MakeHubDeployScene();  // scene_bridge_deploy.cpp
std::unique_ptr<Scene> MakeCraneScene();      // scene_crane.cpp
std::unique_ptr<Scene> MakeWinchScene();      // scene_winch.cpp

std::vector<std::unique_ptr<Scene>> MakeBridgeScenes() {
  std::vector<std::unique_ptr<Scene>> v;
  v.push_back(std::make_unique<SpinUpScene>());
  v.push_back(std::make_unique<FreeSpinScene>());
  v.push_back(MakeHubDeployScene());
  v.push_back(MakeCraneScene());
  v.push_back(MakeWinchScene());
  return v;
}

}  // namespace ale::scenes
