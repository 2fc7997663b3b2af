// crane (issue 5): a rigid payload (a Simbody body on a free mobilizer) hangs from a flexible
// strip that is hoisted through an exit guide at the tip of a rigid boom; the boom slews about
// the vertical axis (a Simbody pin driven by a smooth spin-up law), so the payload swings out
// and lags behind. The strip's length below the guide changes at the hoisting speed; boundary
// elements at the guide are merged below L_min (hoisting) or split above L_max (lowering). The
// strip is one call of the bridge (FlexibleBodySubsystem::addVariableLengthBody) with a hoisting
// law; the library remeshes it inside the stepper.
#include <cmath>
#include <memory>

#include "SimTKsimbody.h"
#include "ale/bridge/flexible_body_subsystem.hpp"
#include "ale/bridge/generalized_alpha_stepper.hpp"
#include "bridge_common.hpp"
#include "run_output.hpp"
#include "scene_common.hpp"

namespace ale::scenes {
namespace {

struct CraneConfig {
  double L0 = 3, hoist = 0.1, ramp = 1, boom_length = 2, boom_height = 4;
  /// Hoisted length s(t), its rate and acceleration: the speed ramps up smoothly over `ramp`
  /// (v(t) = v (1 − cos(π t / ramp)) / 2), then stays at v.
  void Hoist(double t, double* s, double* sd, double* sdd) const {
    if (ramp <= 0.0 || t >= ramp) {
      *s = hoist * (t - (ramp > 0 ? ramp / 2 : 0.0));
      *sd = hoist;
      *sdd = 0.0;
      return;
    }
    const double w = M_PI / ramp;
    *s = 0.5 * hoist * (t - std::sin(w * t) / w);
    *sd = 0.5 * hoist * (1 - std::cos(w * t));
    *sdd = 0.5 * hoist * w * std::sin(w * t);
  }
};

class CraneScene : public Scene {
 public:
  std::string name() const override { return "crane"; }
  std::string summary() const override {
    return "rigid payload (Simbody free body) on a flexible strip hoisted through a guide at the tip of a slewing "
           "rigid boom; boundary elements merged/split at the guide";
  }
  std::vector<ParamSpec> params() const override {
    return {
        RealParam("hoist_speed", "0.1", "m/s", "hoisting speed (> 0 shortens the strip below the guide, < 0 lowers)",
                  -100, 100),
        RealParam("hoist_ramp", "1", "s", "time over which the hoisting speed ramps up smoothly from 0", 0, 1e6),
        RealParam("L_start", "3", "m", "strip length below the guide at t = 0", 0, 1e3, true),
        RealParam("payload_mass", "20", "kg", "payload mass (a cube)", 0, 1e9, true),
        RealParam("payload_size", "0.2", "m", "payload cube side", 0, 100, true),
        RealParam("boom_length", "2", "m", "horizontal distance from the slewing axis (Y) to the guide", 0, 1e3, true),
        RealParam("boom_height", "4", "m", "height of the guide above the ground origin", 0, 1e3, true),
        RealParam("slew_rate", "0.3", "rad/s", "final slewing rate of the boom about +Y", -100, 100),
        RealParam("slew_spin_up", "2", "s", "time of the smooth spin-up of the slewing rate (0: from t = 0)", 0, 1e6),
        RealParam("L_max", "0.9", "m", "a boundary element longer than this is split", 0, 1e3, true),
        RealParam("L_min", "0.3", "m", "a boundary element shorter than this is merged with its neighbour", 0, 1e3, true),
        RealParam("nominal", "0.6", "m", "length of the interior element a split leaves behind", 0, 1e3, true),
        RealParam("width", "0.05", "m", "strip section side along Z", 0, 10, true),
        RealParam("thickness", "0.005", "m", "strip section side along X (the swing bends it this way)", 0, 10, true),
        RealParam("E", "2e11", "Pa", "Young's modulus", 0, 1e15, true),
        RealParam("nu", "0", "-", "Poisson's ratio", -0.999999, 0.499999),
        RealParam("rho", "7850", "kg/m^3", "density", 0, 1e6, true),
        ElementsParam(5, 2, 1000),
        DtParam("5e-3"),
        TEndParam("8"),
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

  ViewDefaults default_view() const override { return ViewDefaults::Upright({0, 1, 0}, {0.35f, -0.3f, -1}); }
  void Run(const ParamSet& p, Recorder& rec) override {
    CraneConfig c;
    c.L0 = p.real("L_start");
    c.hoist = p.real("hoist_speed");
    c.ramp = p.real("hoist_ramp");
    c.boom_length = p.real("boom_length");
    c.boom_height = p.real("boom_height");
    const double L_min = p.real("L_min"), L_max = p.real("L_max"), nominal = p.real("nominal");
    CheckPolicyParams(L_min, nominal, L_max);
    const int n0 = p.integer("elements");
    const double l0 = c.L0 / n0;
    // Hoisting merges the boundary element into its neighbour, which must then not exceed L_max.
    const double hi = c.hoist > 0 ? L_max - L_min : L_max;
    if (l0 < L_min || l0 > hi)
      throw ParameterError("parameters 'L_start' / 'elements' = " + FormatReal(c.L0) + " / " + std::to_string(n0) +
                           " give elements of " + FormatReal(l0) + " m outside [L_min, " +
                           (c.hoist > 0 ? std::string("L_max - L_min") : std::string("L_max")) + "] = [" +
                           FormatReal(L_min) + ", " + FormatReal(hi) +
                           "] (else a boundary element is merged or split right away) [m]");
    const double t_end = p.real("t_end");
    double s_end, sd, sdd;
    c.Hoist(t_end, &s_end, &sd, &sdd);
    const double L_end = c.L0 - s_end;
    if (L_end < 2 * L_min)
      throw ParameterError("parameters 'hoist_speed' = " + FormatReal(c.hoist) + " m/s and 't_end' = " +
                           FormatReal(t_end) + " s hoist the strip to " + FormatReal(L_end) +
                           " m below the guide; keep at least 2 L_min = " + FormatReal(2 * L_min) + " m");
    if (L_end > c.boom_height)
      throw ParameterError("parameters 'hoist_speed', 't_end' lower the strip to " + FormatReal(L_end) +
                           " m, more than 'boom_height' = " + FormatReal(c.boom_height) + " m [m]");

    SimTK::MultibodySystem system;
    SimTK::SimbodyMatterSubsystem matter(system);
    SimTK::GeneralForceSubsystem forces(system);
    SimTK::Force::Gravity gravity(forces, matter, -SimTK::YAxis, 9.81);
    bridge::FlexibleBodySubsystem flex(system);
    // Boom: a pin about ground Y (the mobilizer's Z turned onto Y), a slender box to the guide.
    const SimTK::Rotation z_to_y(-M_PI / 2, SimTK::XAxis);
    SimTK::Body::Rigid boom_body(SimTK::MassProperties(100.0, SimTK::Vec3(0), SimTK::UnitInertia(1.0)));
    boom_body.addDecoration(SimTK::Transform(SimTK::Vec3(c.boom_length / 2, c.boom_height, 0)),
                            SimTK::DecorativeBrick(SimTK::Vec3(c.boom_length / 2, 0.05, 0.05)).setColor(SimTK::Orange));
    boom_body.addDecoration(SimTK::Transform(SimTK::Vec3(0, c.boom_height / 2, 0)),
                            SimTK::DecorativeBrick(SimTK::Vec3(0.08, c.boom_height / 2, 0.08)).setColor(SimTK::Orange));
    SimTK::MobilizedBody::Pin boom(matter.Ground(), SimTK::Transform(z_to_y), boom_body, SimTK::Transform(z_to_y));
    // Ground: a slab under the crane (drawn by --render).
    const double slab = 1.5 * (c.boom_length + 1);
    matter.Ground().addBodyDecoration(SimTK::Transform(SimTK::Vec3(0, -0.02, 0)),
                                      SimTK::DecorativeBrick(SimTK::Vec3(slab, 0.02, slab)).setColor(SimTK::Vec3(0.75)));
    SimTK::Motion::Custom slew(boom, new SmoothSpinUpMotion(p.real("slew_rate"), p.real("slew_spin_up")));
    // Payload: a cube on a free mobilizer, welded to the strip's lower face.
    const double m_p = p.real("payload_mass"), a = p.real("payload_size");
    SimTK::Body::Rigid payload_body(SimTK::MassProperties(m_p, SimTK::Vec3(0), SimTK::UnitInertia::brick(a / 2, a / 2, a / 2)));
    payload_body.addDecoration(SimTK::Transform(), SimTK::DecorativeBrick(SimTK::Vec3(a / 2)).setColor(SimTK::Blue));
    SimTK::MobilizedBody::Free payload(matter.Ground(), SimTK::Transform(), payload_body, SimTK::Transform());

    // The strip leaves the guide at the boom tip downwards (−Y), payload end at h = 0; its width
    // along Z, its thickness along X (the swing bends it this way); h below the guide is
    // L_start − s(t), s the hoisted length.
    VariableLengthBodySpec spec;
    spec.width = p.real("width");
    spec.thickness = p.real("thickness");
    spec.axis = -Vec3::UnitY();
    spec.thickness_direction = Vec3::UnitX();
    spec.options.material = Material{p.real("E"), p.real("nu"), p.real("rho")};
    spec.options.element = ElementOptionsFrom(p);
    spec.length = c.L0;
    spec.elements = n0;
    spec.policy.max_length = L_max;
    spec.policy.min_length = L_min;
    spec.policy.nominal = nominal;
    spec.law = MaterialLaw::FromFunction([c](double t, double* dh, double* dhd, double* dhdd) {
      c.Hoist(t, dh, dhd, dhdd);
      *dh = -*dh, *dhd = -*dhd, *dhdd = -*dhdd;
    });
    flex.updModel().SetThreads(ThreadsFrom(p));
    flex.updModel().SetGravity(Vec3(0, -9.81, 0));
    const int strip = flex.getVariableLengthBody(
        flex.addVariableLengthBody(spec, boom, SimTK::Transform(SimTK::Vec3(c.boom_length, c.boom_height, 0)))).body();
    flex.addFaceClamp(strip, 0, payload);  // the strip's lower face on the payload's top
    SimTK::State s = system.realizeTopology();
    payload.setQToFitTranslation(s, SimTK::Vec3(c.boom_length, c.boom_height - c.L0 - a / 2, 0));

    bridge::GeneralizedAlphaStepper stepper(system, flex, StepperOptionsFrom(p));
    StartCoupled(stepper, s, rec);
    const auto sensors = [&] {
      const SimTK::State& st = stepper.getState();
      const Model& m = flex.getModel();
      const SimTK::Vec3 pp = payload.getBodyOriginLocation(st);
      const double th = boom.getOneQ(st, 0);
      // guide position in ground, and the swing: the angle of the payload's offset from the vertical
      const SimTK::Vec3 g = boom.getBodyTransform(st) * SimTK::Vec3(c.boom_length, c.boom_height, 0);
      const SimTK::Vec3 d = pp - g;
      const double swing = std::atan2(std::sqrt(d[0] * d[0] + d[2] * d[2]), -d[1]);
      const double len = m.q()[m.mesh(0).layer_coordinate(m.mesh(0).num_layers() - 1)];
      // The guide's vertical reaction on the strip (the coupling rows of the guide's nodes: the
      // exit guide is the first coupling).
      const Eigen::VectorXd lam = stepper.getCouplingMultipliers();
      double fy = 0;
      for (int k = 0; k < m.mesh(0).nodes_per_layer(); ++k) fy -= lam[9 * k + 1];
      std::vector<double> v{pp[0], pp[1], pp[2], swing, th, len, double(m.mesh(0).num_elements()), m.BodyMass(0), fy};
      for (double x : CoupledEnergyValues(system, flex, st)) v.push_back(x);
      v.push_back(stepper.getCouplingPositionError());
      return v;
    };
    std::vector<std::string> names{"payload_x", "payload_y", "payload_z", "swing",  "boom_angle",
                                   "length",    "n_elements", "mass",     "guide_force_y"};
    for (const auto& n : EnergyNames()) names.push_back(n);
    names.push_back("coupling_error");
    RunCoupled(system, flex, stepper, p, rec, sensors, names);
    double max_jump = 0;
    for (const RemeshEvent& e : flex.getVariableLengthBody(0).events()) max_jump = std::max(max_jump, std::abs(e.energy_jump()));
    rec.SetResult("max_remesh_energy_jump_J", max_jump);
  }
};

}  // namespace

std::unique_ptr<Scene> MakeCraneScene() { return std::make_unique<CraneScene>(); }

}  // namespace ale::scenes
