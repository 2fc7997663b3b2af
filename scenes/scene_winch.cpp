// winch: a payload hangs from a strip wound off a drum. The strip leaves a fixed guide (a
// fairlead at the origin) downwards (−Y, gravity −Y); its material coordinate at the guide is tied
// to the drum's angle by a reel coupling, h − h0 = r (θ − θ0) (FlexibleBodySubsystem::addReel),
// so the drum's rotation pays out or reels in the strip and the strip's axial force acts back on
// the drum as a torque. The drum is a Simbody body on a pin about Z, driven by a constant motor
// torque (positive: reeling in), held back by a brake (a linear damper on its rate), or free. The
// payload is a Simbody body on a free mobilizer welded to the strip's lower face. Boundary
// elements at the guide are split and merged inside the stepper (seed §3).
//
// Energy: the motor's work W_motor = ∫ τ θ̇ dt goes into the energies of the drum, the payload and
// the strip and into the brake (W_brake = ∫ c θ̇² dt, reported as E_damp). The strip's energy also
// changes by what the material crossing the guide carries with it (its kinetic, strain and
// gravitational energy per unit length times ḣ; in a real winch that material came from the
// drum's wound layers, which this model does not hold): the energy flux E_flux = ∫ ḣ e_exit dt.
// The sensor `energy_balance` = E_total − E_total(0) − W_motor + W_brake − E_flux is zero for the
// exact solution.
#include <cmath>
#include <memory>

#include "SimTKsimbody.h"
#include "ale/bridge/flexible_body_subsystem.hpp"
#include "ale/bridge/generalized_alpha_stepper.hpp"
#include "ale/variable_length_body.hpp"
#include "bridge_common.hpp"
#include "run_output.hpp"
#include "scene_common.hpp"

namespace ale::scenes {
namespace {

ParamSpec DriveParam() {
  ParamSpec s;
  s.name = "drive";
  s.type = ParamSpec::Type::kChoice;
  s.default_value = "brake";
  s.unit = "-";
  s.meaning = "what acts on the drum: motor (the constant torque motor_torque, positive reels in), brake (the torque "
              "-brake_damping times the drum rate) or free (nothing)";
  s.choices = {"motor", "brake", "free"};
  return s;
}

/// Energy per unit length of the strip's material at its exit section [J/m]: kinetic, strain and
/// gravitational (datum y = 0), the section's integrals at h = h_exit by Gauss quadrature.
double ExitSectionEnergy(const Model& m, int body, const Vec3& g) {
  const BoxMesh& mesh = m.mesh(body);
  const double W = mesh.spec().width, H = mesh.spec().height, h = m.q()[m.body_offset(body) + mesh.layer_coordinate(mesh.num_layers() - 1)];
  const Material& mat = m.element(body).material();
  const double lam = mat.Lambda(), mu = mat.Mu();
  const double pts[3] = {-std::sqrt(0.6), 0.0, std::sqrt(0.6)}, wts[3] = {5.0 / 9, 8.0 / 9, 5.0 / 9};
  double e = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const Vec3 X(0.5 * W * (1 + pts[i]), 0.5 * H * (1 + pts[j]), h);
      Vec3 r, v;
      Mat3 F;
      m.Interpolate(body, X, m.q(), false, &r, &F);
      m.Interpolate(body, X, m.v(), true, &v, nullptr);
      const Mat3 E = 0.5 * (F.transpose() * F - Mat3::Identity());
      const double w = 0.25 * W * H * wts[i] * wts[j];
      e += w * (0.5 * mat.rho * v.squaredNorm() + 0.5 * lam * E.trace() * E.trace() + mu * E.squaredNorm() - mat.rho * g.dot(r));
    }
  return e;
}

class WinchScene : public Scene {
 public:
  std::string name() const override { return "winch"; }
  std::string summary() const override {
    return "payload hanging from a strip wound off a drum (reel coupling) that a constant motor torque or a brake "
           "drives; boundary elements split and merged at the guide";
  }
  std::vector<ParamSpec> params() const override {
    return {
        DriveParam(),
        RealParam("motor_torque", "46.5", "N m", "drive=motor: constant torque on the drum, positive reels in", -1e9, 1e9),
        RealParam("brake_damping", "40", "N m s", "drive=brake: the brake torque is -brake_damping times the drum rate",
                  0, 1e12),
        RealParam("drum_radius", "0.2", "m", "radius of the drum: the strip pays out drum_radius per radian", 0, 100, true),
        RealParam("drum_inertia", "2", "kg m^2", "moment of inertia of the drum about its axle", 0, 1e9, true),
        RealParam("payload_mass", "20", "kg", "payload mass (a cube)", 0, 1e9, true),
        RealParam("payload_size", "0.2", "m", "payload cube side", 0, 100, true),
        RealParam("L_start", "1.5", "m", "strip length below the guide at t = 0", 0, 1e3, true),
        RealParam("L_total", "6", "m", "strip length in all (on the drum and below the guide)", 0, 1e4, true),
        RealParam("L_max", "0.9", "m", "a boundary element longer than this is split", 0, 1e3, true),
        RealParam("L_min", "0.3", "m", "a boundary element shorter than this is merged with its neighbour", 0, 1e3, true),
        RealParam("nominal", "0.6", "m", "length of the interior element a split leaves behind", 0, 1e3, true),
        RealParam("width", "0.05", "m", "strip section side along Z (the drum's axis)", 0, 10, true),
        RealParam("thickness", "0.005", "m", "strip section side along X", 0, 10, true),
        RealParam("E", "2e11", "Pa", "Young's modulus", 0, 1e15, true),
        RealParam("nu", "0", "-", "Poisson's ratio", -0.999999, 0.499999),
        RealParam("rho", "7850", "kg/m^3", "density", 0, 1e6, true),
        ElementsParam(3, 2, 1000),
        DtParam("2e-3"),
        TEndParam("3"),
        RhoInfParam("1"),
        OutputEveryParam(5),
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

  /// Upright (gravity along -Y), from the front of the drum (its axis along Z), a little above.
  ViewDefaults default_view() const override { return ViewDefaults::Upright({0, 1, 0}, {0.35f, -0.3f, -1}); }
  void Run(const ParamSet& p, Recorder& rec) override {
    const double L_min = p.real("L_min"), L_max = p.real("L_max"), nominal = p.real("nominal");
    CheckPolicyParams(L_min, nominal, L_max);
    const double L0 = p.real("L_start"), L_total = p.real("L_total");
    const int n0 = p.integer("elements");
    if (L0 > L_total)
      throw ParameterError("parameter 'L_start' = " + FormatReal(L0) + " exceeds 'L_total' = " + FormatReal(L_total) + " [m]");
    if (L0 / n0 < L_min || L0 / n0 > L_max - L_min)
      throw ParameterError("parameters 'L_start' / 'elements' = " + FormatReal(L0) + " / " + std::to_string(n0) +
                           " give elements of " + FormatReal(L0 / n0) + " m outside [L_min, L_max - L_min] = [" +
                           FormatReal(L_min) + ", " + FormatReal(L_max - L_min) +
                           "] (else a boundary element is merged or split right away) [m]");
    const std::string drive = p.choice("drive");
    const double r = p.real("drum_radius"), g = 9.81;

    SimTK::MultibodySystem system;
    SimTK::SimbodyMatterSubsystem matter(system);
    SimTK::GeneralForceSubsystem forces(system);
    SimTK::Force::Gravity gravity(forces, matter, -SimTK::YAxis, g);
    bridge::FlexibleBodySubsystem flex(system);
    // Drum: a pin about Z above the guide (its position is drawn only: the reel is kinematic).
    const double J = p.real("drum_inertia");
    SimTK::Body::Rigid drum_body(SimTK::MassProperties(10.0, SimTK::Vec3(0), SimTK::Inertia(J, J, J)));
    drum_body.addDecoration(SimTK::Transform(), SimTK::DecorativeCylinder(r, 0.05).setColor(SimTK::Gray));
    SimTK::MobilizedBody::Pin drum(matter.Ground(), SimTK::Transform(SimTK::Vec3(-r, 2 * r, 0)), drum_body,
                                   SimTK::Transform());
    std::unique_ptr<SimTK::Force::MobilityConstantForce> motor;
    std::unique_ptr<SimTK::Force::MobilityLinearDamper> brake;
    // θ grows as the strip pays out; a reeling-in torque acts against it.
    if (drive == "motor") motor = std::make_unique<SimTK::Force::MobilityConstantForce>(forces, drum, 0, -p.real("motor_torque"));
    if (drive == "brake") brake = std::make_unique<SimTK::Force::MobilityLinearDamper>(forces, drum, 0, p.real("brake_damping"));
    // Payload: a cube on a free mobilizer, welded to the strip's lower face.
    const double m_p = p.real("payload_mass"), a = p.real("payload_size");
    SimTK::Body::Rigid payload_body(SimTK::MassProperties(m_p, SimTK::Vec3(0), SimTK::UnitInertia::brick(a / 2, a / 2, a / 2)));
    payload_body.addDecoration(SimTK::Transform(), SimTK::DecorativeBrick(SimTK::Vec3(a / 2)).setColor(SimTK::Blue));
    SimTK::MobilizedBody::Free payload(matter.Ground(), SimTK::Transform(), payload_body, SimTK::Transform());

    VariableLengthBodySpec spec;
    spec.width = p.real("width");
    spec.thickness = p.real("thickness");
    spec.axis = -Vec3::UnitY();
    spec.thickness_direction = Vec3::UnitX();
    spec.options.material = Material{p.real("E"), p.real("nu"), p.real("rho")};
    spec.options.element = ElementOptionsFrom(p);
    spec.length = L0;
    spec.total_length = L_total;
    spec.elements = n0;
    spec.policy.max_length = L_max;
    spec.policy.min_length = L_min;
    spec.policy.nominal = nominal;
    spec.law = MaterialLaw::Free();  // the reel decides
    flex.updModel().SetThreads(ThreadsFrom(p));
    flex.updModel().SetGravity(Vec3(0, -g, 0));
    const int vlb = flex.addVariableLengthBody(spec, matter.Ground());  // the guide: fixed at the origin
    const int strip = flex.getVariableLengthBody(vlb).body();
    flex.addFaceClamp(strip, 0, payload);
    flex.addReel(vlb, drum, r);
    SimTK::State s = system.realizeTopology();
    payload.setQToFitTranslation(s, SimTK::Vec3(0, -L0 - a / 2, 0));

    bridge::GeneralizedAlphaStepper stepper(system, flex, StepperOptionsFrom(p));
    StartCoupled(stepper, s, rec);

    const Vec3 gv(0, -g, 0);
    double e0 = CoupledEnergyValues(system, flex, stepper.getState())[3];  // on resume: the checkpoint's
    double W_motor = 0, W_brake = 0, E_flux = 0, t_prev = stepper.getTime();
    double P_motor_prev = 0, P_brake_prev = 0, flux_prev = 0, max_balance = 0, max_energy = std::abs(e0);
    const auto powers = [&](double* pm, double* pb, double* fl) {
      const SimTK::State& st = stepper.getState();
      const double w = drum.getOneU(st, 0);
      *pm = motor ? -p.real("motor_torque") * w : 0.0;
      *pb = brake ? p.real("brake_damping") * w * w : 0.0;
      const VariableLengthBody& b = flex.getVariableLengthBody(vlb);
      *fl = b.exit_rate() * ExitSectionEnergy(flex.getModel(), strip, gv);
    };
    powers(&P_motor_prev, &P_brake_prev, &flux_prev);
    const auto sensors = [&] {
      const SimTK::State& st = stepper.getState();
      const double t = stepper.getTime();
      if (t > t_prev) {  // trapezoidal rule over the output interval's steps (called every step)
        double pm, pb, fl;
        powers(&pm, &pb, &fl);
        W_motor += 0.5 * (pm + P_motor_prev) * (t - t_prev);
        W_brake += 0.5 * (pb + P_brake_prev) * (t - t_prev);
        E_flux += 0.5 * (fl + flux_prev) * (t - t_prev);
        P_motor_prev = pm, P_brake_prev = pb, flux_prev = fl, t_prev = t;
      }
      const VariableLengthBody& b = flex.getVariableLengthBody(vlb);
      std::vector<double> e = CoupledEnergyValues(system, flex, st);
      e[4] = W_brake;
      const double balance = e[3] - e0 - W_motor + W_brake - E_flux;
      max_balance = std::max(max_balance, std::abs(balance));
      max_energy = std::max(max_energy, std::abs(e[3]));
      const SimTK::Vec3 pp = payload.getBodyOriginLocation(st);
      std::vector<double> v{b.exit_h(), b.exit_rate(), drum.getOneQ(st, 0), drum.getOneU(st, 0), pp[1],
                            double(b.num_elements()), flex.getModel().BodyMass(strip)};
      for (double x : e) v.push_back(x);
      for (double x : {W_motor, E_flux, balance, stepper.getCouplingPositionError()}) v.push_back(x);
      return v;
    };
    std::vector<std::string> names{"length", "payout_rate", "drum_angle", "drum_rate", "payload_y", "n_elements", "mass"};
    for (const auto& n : EnergyNames()) names.push_back(n);
    for (const char* n : {"W_motor", "E_flux", "energy_balance", "coupling_error"}) names.push_back(n);
    // sensors() integrates the powers: it must see every step, so rows come every step here and
    // output_every thins the recorded rows only
    RunCoupled(system, flex, stepper, p, rec, sensors, names, -1.0, /*sensors_every_step=*/true,
               {{"E_total0", &e0}, {"W_motor", &W_motor}, {"W_brake", &W_brake}, {"E_flux", &E_flux}, {"t_prev", &t_prev},
                {"P_motor_prev", &P_motor_prev}, {"P_brake_prev", &P_brake_prev}, {"flux_prev", &flux_prev},
                {"max_energy_balance_J", &max_balance}, {"max_energy_J", &max_energy}});
    rec.SetResult("max_energy_balance_J", max_balance);
    rec.SetResult("max_energy_J", max_energy);
    // the brake's terminal rate if the strip weighed nothing: c θ̇ = r m_p g
    rec.SetResult("drum_rate_brake_terminal", drive == "brake" ? r * m_p * g / p.real("brake_damping") : 0.0);
  }
};

}  // namespace

std::unique_ptr<Scene> MakeWinchScene() { return std::make_unique<WinchScene>(); }

}  // namespace ale::scenes
