// hub_deploy (issue 5): the first stage of a spinning deployment — a beam deploys at a prescribed
// speed through an exit guide on a Simbody hub that rotates about +Z, either driven (a smooth
// spin-up law to hub_omega, a Simbody Motion) or free on its pin (started at hub_omega; the hub
// slows down as mass moves out, with the angular momentum about the pin conserved). Boundary
// elements are split at L_max as in `deploy` (seed §3), through the stepper's event hook.
#include <cmath>
#include <limits>
#include <memory>

#include "SimTKsimbody.h"
#include "ale/bridge/flexible_body_subsystem.hpp"
#include "ale/bridge/generalized_alpha_stepper.hpp"
#include "ale/momentum.hpp"
#include "ale/variable_length_body.hpp"
#include "bridge_common.hpp"
#include "run_output.hpp"
#include "scene_common.hpp"

namespace ale::scenes {
namespace {

class HubDeployScene : public Scene {
 public:
  std::string name() const override { return "hub_deploy"; }
  std::string summary() const override {
    return "beam deploying at a prescribed speed through an exit guide on a Simbody hub spinning about +Z (driven or "
           "free); boundary elements split at L_max";
  }
  std::vector<ParamSpec> params() const override {
    ParamSpec mode;
    mode.name = "hub_mode";
    mode.type = ParamSpec::Type::kChoice;
    mode.default_value = "free";
    mode.choices = {"free", "driven"};
    mode.unit = "-";
    mode.meaning = "free: the hub turns freely on its pin, started at hub_omega; driven: the hub angle is prescribed "
                   "(smooth spin-up from rest to hub_omega over hub_spin_up, then constant)";
    return {
        mode,
        RealParam("hub_omega", "1", "rad/s", "hub rate: initial (free) or final (driven)", -1e3, 1e3),
        RealParam("hub_spin_up", "2", "s", "driven: spin-up time (0: constant rate from t = 0)", 0, 1e6),
        RealParam("hub_inertia", "5", "kg m^2", "hub moment of inertia about the pin", 0, 1e9, true),
        RealParam("speed", "0.1", "m/s", "deployment speed", 0, 100, true),
        RealParam("L_total", "3.657", "m", "total length of the beam (hub side included)", 0, 1e3, true),
        RealParam("L_start", "1.8", "m", "length outside the hub at t = 0", 0, 1e3, true),
        RealParam("L_max", "0.9", "m", "a boundary element longer than this is split", 0, 1e3, true),
        RealParam("nominal", "0.6", "m", "length of the interior element a split leaves behind", 0, 1e3, true),
        RealParam("width", "0.154", "m", "section side along the pin axis Z", 0, 10, true),
        RealParam("thickness", "0.00952", "m", "section side in the plane of rotation (Y at t = 0)", 0, 10, true),
        RealParam("E", "6.8335e10", "Pa", "Young's modulus", 0, 1e15, true),
        RealParam("nu", "0", "-", "Poisson's ratio", -0.999999, 0.499999),
        RealParam("rho", "2738.6", "kg/m^3", "density", 0, 1e6, true),
        ElementsParam(3, 1, 1000),
        DtParam("5e-3"),
        RealParam("t_end", "0", "s", "end time; 0: until the whole beam is out", 0, 1e6),
        RhoInfParam("0.8"),
        OutputEveryParam(10),
        QuadratureParam(),
        ElasticPathParam(),
        LockingParam("decoupled"),
        LinearSolverParam(),
        ReuseTangentParam(),
        ThreadsParam(),
        CheckpointEveryParam(),
    };
  }
  bool SupportsCheckpoints(const ParamSet&) const override { return true; }

  ViewDefaults default_view() const override { return ViewDefaults::DownTheSpinAxis(); }
  void Run(const ParamSet& p, Recorder& rec) override {
    VariableLengthBodySpec spec;
    spec.width = p.real("width");          // along the pin axis Z
    spec.thickness = p.real("thickness");  // in the plane of rotation
    spec.axis = Vec3::UnitX();
    spec.thickness_direction = Vec3::UnitY();
    spec.options.material = Material{p.real("E"), p.real("nu"), p.real("rho")};
    spec.options.element = ElementOptionsFrom(p);
    spec.length = p.real("L_start");
    spec.total_length = p.real("L_total");
    spec.elements = p.integer("elements");
    const double speed = p.real("speed");
    spec.law = MaterialLaw::ConstantSpeed(speed);
    spec.policy.max_length = p.real("L_max");
    spec.policy.nominal = p.real("nominal");
    const double L0 = spec.length, L_total = spec.total_length, L_max = spec.policy.max_length;
    const double nominal = spec.policy.nominal;
    const int n0 = spec.elements;
    if (L0 > L_total)
      throw ParameterError("parameter 'L_start' = " + FormatReal(L0) + " exceeds 'L_total' = " + FormatReal(L_total) +
                           " [m]");
    if (nominal >= L_max)
      throw ParameterError("parameters 'nominal' = " + FormatReal(nominal) + " and 'L_max' = " + FormatReal(L_max) +
                           " must satisfy nominal < L_max (else a split leaves an element that splits again) [m]");
    if (L0 / n0 > L_max)
      throw ParameterError("parameters 'L_start' / 'elements' = " + FormatReal(L0) + " / " + std::to_string(n0) +
                           " give elements longer than 'L_max' = " + FormatReal(L_max) + " [m]");
    spec.policy.min_length = 1e-6 * std::min(nominal, L_max - nominal);  // deploying: no merges
    double t_end = p.real("t_end");
    if (t_end == 0.0) t_end = (L_total - L0) / speed;

    SimTK::MultibodySystem system;
    SimTK::SimbodyMatterSubsystem matter(system);
    bridge::FlexibleBodySubsystem flex(system);
    const double J = p.real("hub_inertia"), w0 = p.real("hub_omega");
    const bool driven = p.choice("hub_mode") == "driven";
    SimTK::Body::Rigid hub_body(SimTK::MassProperties(1.0, SimTK::Vec3(0), SimTK::Inertia(J, J, J)));
    hub_body.addDecoration(SimTK::Transform(SimTK::Rotation(M_PI / 2, SimTK::XAxis)),
                           SimTK::DecorativeCylinder(0.15, 0.08).setColor(SimTK::Gray));
    SimTK::MobilizedBody::Pin hub(matter.Ground(), SimTK::Transform(), hub_body, SimTK::Transform());
    AddPedestal(matter);
    std::unique_ptr<SimTK::Motion::Custom> motion;
    if (driven) motion = std::make_unique<SimTK::Motion::Custom>(hub, new SmoothSpinUpMotion(w0, p.real("hub_spin_up")));

    flex.updModel().SetThreads(ThreadsFrom(p));
    flex.addVariableLengthBody(spec, hub);  // exit at the hub's origin, along +X
    SimTK::State s = system.realizeTopology();
    if (!driven) hub.setOneU(s, 0, w0);

    bridge::GeneralizedAlphaStepper stepper(system, flex, StepperOptionsFrom(p));
    StartCoupled(stepper, s, rec);
    const double rhoA = spec.options.material.rho * spec.width * spec.thickness;
    double max_mass_err = 0;

    BeamSensors tip;  // the mesh's local x is the thickness direction (+Y at t = 0)
    tip.width = spec.thickness;
    tip.height = spec.width;
    tip.axis0 = -Vec3::UnitX();
    tip.d1_0 = Vec3::UnitY();
    const auto Lz = [&] {
      const SimTK::SpatialVec mom = matter.calcSystemMomentumAboutGroundOrigin(stepper.getState());
      return mom[0][2] + CalcAngularMomentum(flex.getModel(), Vec3::Zero()).z();
    };
    double Lz0 = Lz();  // on resume: the checkpoint's (RunCoupled)
    double max_dL = 0;
    const auto sensors = [&] {
      const Model& m = flex.getModel();
      std::vector<double> v = tip.Tip(m, 0.0);
      const double th = hub.getOneQ(stepper.getState(), 0);
      const double len = m.q()[m.mesh(0).layer_coordinate(m.mesh(0).num_layers() - 1)];
      const double mass = m.BodyMass(0);
      max_mass_err = std::max(max_mass_err, std::abs(mass - rhoA * len));
      const double L = Lz();
      max_dL = std::max(max_dL, std::abs(L - Lz0));
      for (double x : {th, hub.getOneU(stepper.getState(), 0), -std::sin(th) * v[0] + std::cos(th) * v[1], len,
                       double(m.mesh(0).num_elements()), mass, L})
        v.push_back(x);
      for (double x : CoupledEnergyValues(system, flex, stepper.getState())) v.push_back(x);
      v.push_back(stepper.getCouplingPositionError());
      return v;
    };
    std::vector<std::string> names = BeamSensors::TipNames();
    for (const char* n : {"hub_angle", "hub_rate", "tip_chordwise", "length", "n_elements", "mass", "Lz"}) names.push_back(n);
    for (const auto& n : EnergyNames()) names.push_back(n);
    names.push_back("coupling_error");
    RunCoupled(system, flex, stepper, p, rec, sensors, names, t_end, false,
               {{"Lz0", &Lz0}, {"max_Lz_drift", &max_dL}, {"max_mass_error_kg", &max_mass_err}});
    rec.SetResult("Lz0", Lz0);
    rec.SetResult("max_Lz_drift_rel", max_dL / std::max(std::abs(Lz0), 1e-300));
    double max_jump = 0;
    for (const RemeshEvent& e : flex.getVariableLengthBody(0).events()) max_jump = std::max(max_jump, std::abs(e.energy_jump()));
    rec.SetResult("max_remesh_energy_jump_J", max_jump);
    rec.SetResult("max_mass_error_kg", max_mass_err);
  }
};

}  // namespace

std::unique_ptr<Scene> MakeHubDeployScene() { return std::make_unique<HubDeployScene>(); }

}  // namespace ale::scenes
