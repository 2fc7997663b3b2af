// The axially moving beam of seed example 4.3: a strip leaving (deploy) or entering (retract) a
// rigid hub at its exit, boundary elements split and merged as the length outside changes, and
// a strip pulled out of a frictionless guide (slide). Every scene is a composition of the
// library's ale::VariableLengthBody (plugin/include/ale/variable_length_body.hpp): the body,
// its exit frame (fixed, or rotating about +Z through the exit centre with `hub_omega`), the law
// of the material coordinate at the exit, and the split/merge policy all live there.
//
// Layout: h runs from the tip (h = 0) to the hub exit (h = length outside); the beam leaves the
// hub along +X, its thin side (`thickness`) along Z, so it bends along Z.
#include <cmath>
#include <memory>
#include <sstream>

#include <Eigen/Dense>

#include "ale/exit_frame.hpp"
#include "ale/generalized_alpha.hpp"
#include "ale/loads.hpp"
#include "ale/static_solver.hpp"
#include "ale/variable_length_body.hpp"
#include "checkpoint.hpp"
#include "run_output.hpp"
#include "scene_common.hpp"

namespace ale::scenes {
namespace {

struct DeployConfig {
  VariableLengthBodySpec spec;  // the beam, its law and policy
  double hub_omega = 0.0;       // hub rate about +Z through the exit centre [rad/s]; 0: fixed hub
  double hub_spin_up = 0.0;     // time to ramp the hub rate up from 0 [s]; 0: full rate at t = 0
  int threads = 1;              // of the element loop (scene parameter `threads`)
  ExitFrame Hub() const {
    return hub_omega == 0.0 ? ExitFrame::Constant()
                            : ExitFrame::Rotating(Vec3::Zero(), Vec3::UnitZ(), hub_omega, hub_spin_up);
  }
};

ParamSpec LawParam() {
  ParamSpec s;
  s.name = "law";
  s.type = ParamSpec::Type::kChoice;
  s.default_value = "constant";
  s.unit = "-";
  s.meaning =
      "deployment law of the material at the exit: constant (h_hub = L_start +/- speed t) or oscillating "
      "(h_hub = L_start + law_amplitude sin(2 pi t / law_period); `speed` unused; needs t_end > 0)";
  s.choices = {"constant", "oscillating"};
  return s;
}

class MovingBeamScene : public Scene {
 public:
  explicit MovingBeamScene(bool deploy) : deploy_(deploy) {}
  std::string name() const override { return deploy_ ? "deploy" : "retract"; }
  std::string summary() const override {
    return deploy_ ? "seed example 4.3 case 1: beam deploying from a rigid hub at 0.1 m/s, boundary elements split at L_max"
                   : "seed example 4.3 case 2: beam retracting into a rigid hub at 0.1 m/s, boundary elements merged at L_min";
  }
  std::vector<ParamSpec> params() const override {
    std::vector<ParamSpec> p = {
        RealParam("speed", "0.1", "m/s", deploy_ ? "deployment speed" : "retraction speed", 0, 100, true),
        RealParam("L_total", "3.657", "m", "total length of the beam (hub side included)", 0, 1e3, true),
        RealParam("L_start", deploy_ ? "1.8" : "3", "m", "length outside the hub at t = 0", 0, 1e3, true),
        RealParam("L_max", "0.9", "m", "a boundary element longer than this is split", 0, 1e3, true),
        RealParam("L_min", "0.3", "m", "a boundary element shorter than this is merged with its neighbour", 0, 1e3, true),
        RealParam("nominal", "0.6", "m", "length of the interior element a split leaves behind", 0, 1e3, true),
        RealParam("delta0", deploy_ ? "0.005" : "0.01", "m", "initial static tip deflection along -Z", -1, 1),
        RealParam("width", "0.154", "m", "section side along Y", 0, 10, true),
        RealParam("thickness", "0.00952", "m", "section side along Z (the bending direction)", 0, 10, true),
        RealParam("E", "6.8335e10", "Pa", "Young's modulus", 0, 1e15, true),
        RealParam("nu", "0.3", "-", "Poisson's ratio", -0.999999, 0.499999),
        RealParam("rho", "2738.6", "kg/m^3", "density", 0, 1e6, true),
        ElementsParam(deploy_ ? 3 : 5, 1, 1000),
        DtParam("2e-3"),
        RealParam("t_end", "0", "s", "end time; 0: until the whole beam is out (deploy) or L_max is left outside (retract)", 0, 1e6),
        RhoInfParam("0.9"),
        OutputEveryParam(5),
        QuadratureParam(),
        ElasticPathParam(),
        LinearSolverParam("blocklu"),
        ReuseTangentParam(),
        ThreadsParam(),
        RealParam("hub_omega", "0", "rad/s",
                  "rate of the hub's rotation about +Z through the exit centre (the beam sweeps the XY plane, "
                  "bends along Z); 0: fixed hub",
                  -1e4, 1e4),
        RealParam("hub_spin_up", "0", "s",
                  "time over which the hub rate ramps smoothly from 0 to hub_omega; 0: hub_omega from t = 0 "
                  "(the beam starts with the rigid rotation v = omega x r)",
                  0, 1e6),
        LawParam(),
        RealParam("law_amplitude", "0.6", "m", "law=oscillating: amplitude A of h_hub(t) = L_start + A sin(2 pi t / law_period)",
                  0, 1e3, true),
        RealParam("law_period", "2", "s", "law=oscillating: period of the oscillation", 0, 1e6, true),
        CheckpointEveryParam(),
        TangentParam("standard"),
        LockingParam("decoupled"),  // the thin strip locks with the plain element (docs/locking.md)
    };
    return p;
  }
  bool SupportsCheckpoints(const ParamSet&) const override { return true; }

  ViewDefaults default_view() const override { return ViewDefaults::SideOfBeamAlongX(deploy_ ? 40 : 20); }
  void Run(const ParamSet& p, Recorder& rec) override {
    DeployConfig c;
    VariableLengthBodySpec& spec = c.spec;
    spec.thickness = p.real("thickness");  // along Z: the bending direction
    spec.width = p.real("width");          // along Y
    spec.axis = Vec3::UnitX();
    spec.thickness_direction = Vec3::UnitZ();
    spec.options.material = Material{p.real("E"), p.real("nu"), p.real("rho")};
    spec.options.element = ElementOptionsFrom(p);
    spec.length = p.real("L_start");
    spec.total_length = p.real("L_total");
    spec.policy.max_length = p.real("L_max");
    spec.policy.min_length = p.real("L_min");
    spec.policy.nominal = p.real("nominal");
    const double speed = deploy_ ? p.real("speed") : -p.real("speed");
    const bool oscillating = p.choice("law") == "oscillating";
    spec.law = oscillating ? MaterialLaw::Oscillating(p.real("law_amplitude"), p.real("law_period"))
                           : MaterialLaw::ConstantSpeed(speed);
    c.hub_omega = p.real("hub_omega");
    c.hub_spin_up = p.real("hub_spin_up");
    c.threads = ThreadsFrom(p);
    const double L0 = spec.length, L_total = spec.total_length;
    const double L_max = spec.policy.max_length, L_min = spec.policy.min_length, nominal = spec.policy.nominal;
    if (L0 > L_total)
      throw ParameterError("parameter 'L_start' = " + FormatReal(L0) + " exceeds 'L_total' = " + FormatReal(L_total) +
                           " [m]");
    CheckPolicyParams(L_min, nominal, L_max);
    const int n0 = p.integer("elements");
    spec.elements = n0;
    {
      // The initial boundary element L_start / elements must not be merged at once (below L_min),
      // and a merge of it with its neighbour must not be split again at once (retract: above
      // L_max - L_min).
      const double l0 = L0 / n0;
      const double hi = deploy_ ? 1e300 : L_max - L_min;
      if (l0 < L_min * (1 - 1e-12) || l0 > hi * (1 + 1e-12)) {
        throw ParameterError("parameters 'L_start' / 'elements' = " + FormatReal(L0) + " / " + std::to_string(n0) +
                             " give elements of " + FormatReal(l0) + " m, which must lie in [L_min, " +
                             (deploy_ ? std::string("inf") : std::string("L_max - L_min")) + "] = [" +
                             FormatReal(L_min) + ", " + (deploy_ ? std::string("inf") : FormatReal(hi)) +
                             "] (else a boundary element is merged or split right away) [m]");
      }
    }
    if (oscillating) {
      // The length stays in [L_start - A, L_start + A]: at most L_total, and at least the tip
      // element (never merged) plus a boundary element of L_min.
      const double A = p.real("law_amplitude"), lo = L0 / n0 + L_min;
      if (p.real("t_end") == 0.0)
        throw ParameterError("parameter 't_end' = '0' with law=oscillating: the oscillation has no natural end, set t_end > 0 [s]");
      if (L0 + A > L_total * (1 + 1e-12) || L0 - A < lo * (1 - 1e-12)) {
        throw ParameterError("parameters 'L_start' = " + FormatReal(L0) + ", 'law_amplitude' = " + FormatReal(A) +
                             " move the length through [" + FormatReal(L0 - A) + ", " + FormatReal(L0 + A) +
                             "], which must lie in [L_start / elements + L_min, L_total] = [" + FormatReal(lo) + ", " +
                             FormatReal(L_total) + "] [m]");
      }
    }
    const double dt = p.real("dt");
    double t_end = p.real("t_end");
    if (t_end == 0.0) t_end = deploy_ ? (L_total - L0) / speed : (L0 - L_max) / (-speed);
    if (!(t_end > 0.0)) {
      throw ParameterError(deploy_ ? "parameters 'L_start' = " + FormatReal(L0) + ", 'L_total' = " + FormatReal(L_total) +
                                         ": nothing left to deploy with t_end = 0 (set L_start < L_total or t_end > 0) [m]"
                                   : "parameters 'L_start' = " + FormatReal(L0) + ", 'L_max' = " + FormatReal(L_max) +
                                         ": nothing to retract with t_end = 0 (set L_start > L_max or t_end > 0) [m]");
    }
    const Checkpoint* resume = rec.resume_from();
    if (resume && resume->layers.size() < 3)
      throw CheckpointError("checkpoint of scene '" + name() + "' has " + std::to_string(resume->layers.size()) +
                            " node layers (at least 3 expected)");
    Model model;
    model.SetThreads(c.threads);
    std::unique_ptr<VariableLengthBody> beam =
        resume ? std::make_unique<VariableLengthBody>(model, spec, resume->layers, c.Hub())
               : std::make_unique<VariableLengthBody>(model, spec, c.Hub());
    const Vec3 tip = beam->TipPoint();
    // Static pre-load: a tip force along -Z, first from beam theory (P = 3 E I δ0 / L³), then
    // rescaled once by the ratio of the wanted to the obtained deflection (the response is linear
    // at these amplitudes), so the dynamics starts from the static shape with tip deflection δ0.
    // The pre-load is static: the hub at rest in its t = 0 pose.
    const double I = spec.width * std::pow(spec.thickness, 3) / 12.0;
    const double delta0 = p.real("delta0");
    const double P_theory = 3.0 * spec.options.material.E * I * delta0 / (L0 * L0 * L0);
    double P = P_theory;
    for (int pass = 0; pass < 2 && delta0 != 0.0 && !resume; ++pass) {  // resume: the state is the checkpoint's
      Model pm;
      VariableLengthBody pre(pm, spec, ExitFrame::Constant());
      pm.AddLoad(std::make_unique<PointForce>(pm, pre.body(), tip, Vec3(0, 0, -P)));
      pm.Finalize();
      StaticOptions so;
      so.load_steps = 1;
      so.newton = NewtonOptionsFrom(p);
      const StaticResult sr = SolveStatic(pm, so);
      if (!sr.converged) throw std::runtime_error("static pre-load failed: " + sr.message);
      rec.AddNewtonIterations(sr.newton_iterations);
      const double got = -pm.Position(pre.body(), tip).z();
      model.upd_q() = pm.q();
      if (pass == 0) P *= delta0 / got;
    }
    rec.SetResult("preload_force_beam_theory", P_theory);
    if (resume) {
      model.upd_q() = resume->q;
    } else {
      beam->SetFlowVelocities(0.0);  // material layers move with the material (and the hub)
    }
    model.Finalize();
    GeneralizedAlphaOptions go;
    go.rho_inf = p.real("rho_inf");
    go.newton = NewtonOptionsFrom(p);
    GeneralizedAlpha ga(model, go);
    if (resume)
      RestoreState(*resume, &model, &ga);
    else
      ga.Initialize(0.0);
    if (!resume) {  // on resume these results come with the checkpoint
      rec.SetResult("static_tip_deflection", model.Position(beam->body(), tip).z());
      rec.SetResult("preload_force", P);  // P / P_beam_theory = the model's static stiffness ratio
    }
    std::vector<std::string> cols{"t"};
    for (const auto& s : BeamSensors::TipNames()) cols.push_back(s);
    for (const auto& s : EnergyNames()) cols.push_back(s);
    cols.insert(cols.end(), {"tip_transverse", "length", "n_elements", "mass"});
    rec.SetColumns(cols);
    BeamSensors bs;
    bs.width = spec.thickness;
    bs.height = spec.width;
    bs.axis0 = -Vec3::UnitX();  // r,h points toward the hub
    bs.d1_0 = Vec3::UnitZ();
    const auto row = [&](double t) {
      std::vector<double> r{t};
      for (double x : bs.Tip(model, 0.0)) r.push_back(x);
      for (double x : EnergyValues(model)) r.push_back(x);
      r.push_back(r[3]);  // tip_transverse = tip_z
      r.push_back(beam->exit_h());
      r.push_back(beam->num_elements());
      r.push_back(model.BodyMass(beam->body()));
      rec.Row(r);
    };
    if (!resume) row(0.0);
    // Frames: the beam measured from its undeformed shape at the current flow (the material at
    // the exit h_hub(t) sits at the exit), the hub as a grey box behind the exit, the world axes.
    const auto frame = [&](double t) {
      if (!rec.WantsFrame(t)) return;
      const Placement flow = beam->UndeformedPlacement(t);
      FrameSource src;
      src.flexible.push_back({&model, beam->body(), &flow});
      render::RigidPrimitive hub;
      hub.kind = render::RigidPrimitive::Kind::kBox;
      hub.pose.origin = {-0.2f, 0, 0};
      hub.half_extents = {0.2f, static_cast<float>(0.75 * spec.width), static_cast<float>(4 * spec.thickness)};
      src.rigid.push_back(hub);
      render::RigidPrimitive axes;
      axes.kind = render::RigidPrimitive::Kind::kFrame;
      axes.pose.origin = {-0.4f, 0, -static_cast<float>(4 * spec.thickness)};
      axes.length = 0.3f;
      src.rigid.push_back(axes);
      src.has_focus = true;
      src.focus = model.Position(beam->body(), tip);
      rec.Frame(t, src);
    };
    if (!resume) frame(0.0);
    const long nsteps = StepCount(t_end, dt);
    const int every = p.integer("output_every");
    double max_jump = resume ? resume->value("max_energy_jump") : 0.0;
    double max_p = resume ? resume->value("max_momentum_jump") : 0.0;
    double max_L = resume ? resume->value("max_angular_momentum_jump") : 0.0;
    const auto checkpoint = [&](long step) {
      Checkpoint ck;
      CaptureState(model, ga, step, &ck);
      ck.layers = beam->layers();
      ck.values = {{"max_energy_jump", max_jump}, {"max_momentum_jump", max_p}, {"max_angular_momentum_jump", max_L}};
      rec.SaveCheckpoint(ck);
    };
    for (long k = resume ? resume->step + 1 : 1; k <= nsteps; ++k) {
      if (rec.StopRequested()) {
        checkpoint(k - 1);
        return;
      }
      const double t_target = t_end * static_cast<double>(k) / nsteps;
      const StepReport sr = ga.Step(t_target - ga.time());
      rec.AddSteps(sr.substeps);
      rec.AddNewtonIterations(sr.newton_iterations);
      if (!sr.ok) {
        row(ga.time());
        throw std::runtime_error(sr.message);
      }
      // Boundary element events (split at L_max, merge at L_min: the library's policy).
      const Vec3 tip_before = model.Position(beam->body(), tip);
      const std::optional<RemeshEvent> ev = beam->Update(ga);
      if (ev) {
        Event e;
        e.t = ev->t;
        e.kind = ev->name();
        e.n_elements = ev->elements;
        std::ostringstream os;
        os.precision(6);
        os << "boundary element " << ev->boundary_length << " m; energy jump " << ev->energy_jump()
           << " J; tip moved " << (model.Position(beam->body(), tip) - tip_before).norm() << " m; momentum jump "
           << ev->momentum_jump.norm() << " N s; angular momentum jump " << ev->angular_momentum_jump.norm() << " N m s";
        e.detail = os.str();
        rec.AddEvent(e);
        max_jump = std::max(max_jump, std::abs(ev->energy_jump()));
        max_p = std::max(max_p, ev->momentum_jump.norm());
        max_L = std::max(max_L, ev->angular_momentum_jump.norm());
        rec.SetResult("max_energy_jump", max_jump);
        rec.SetResult("max_momentum_jump", max_p);
        rec.SetResult("max_angular_momentum_jump", max_L);
      }
      if (k % every == 0 || k == nsteps || ev) row(ga.time());
      frame(ga.time());
      rec.Progress(ga.time() / t_end, "t = " + std::to_string(ga.time()));
      if (rec.CheckpointDue(ga.time())) checkpoint(k);
    }
  }

 private:
  bool deploy_;
};

// A strip pulled out of a frictionless guide by an axial tip force, the guide layer's material
// coordinate free (computed from the dynamics). Analytic result, the momentum balance of the
// material outside the guide (its inflow already moves at the strip's speed u):
// ρ A L u̇ = F, L̇ = u; the scene integrates it alongside with RK4 as sensors `length_ref`,
// `speed_ref`.
class SlideScene : public Scene {
 public:
  std::string name() const override { return "slide"; }
  std::string summary() const override {
    return "strip pulled out of a frictionless guide by a tip force; the exit material coordinate is free";
  }
  std::vector<ParamSpec> params() const override {
    return {RealParam("force", "10", "N", "axial pull at the tip centroid", 0, 1e9, true),
            RealParam("L_start", "1.8", "m", "length outside the guide at t = 0", 0, 1e3, true),
            RealParam("width", "0.154", "m", "section side along Y", 0, 10, true),
            RealParam("thickness", "0.00952", "m", "section side along Z", 0, 10, true),
            RealParam("E", "6.8335e10", "Pa", "Young's modulus", 0, 1e15, true),
            RealParam("nu", "0.3", "-", "Poisson's ratio", -0.999999, 0.499999),
            RealParam("rho", "2738.6", "kg/m^3", "density", 0, 1e6, true),
            ElementsParam(3, 1, 1000),
            DtParam("1e-3"),
            TEndParam("1"),
            RhoInfParam("0.8"),
            OutputEveryParam(10),
            QuadratureParam(),
            ElasticPathParam(),
            LinearSolverParam("blocklu"),
            ReuseTangentParam(),
            ThreadsParam(),
            TangentParam("standard"),
            LockingParam("decoupled"),
            CheckpointEveryParam()};
  }
  bool SupportsCheckpoints(const ParamSet&) const override { return true; }
  void Run(const ParamSet& p, Recorder& rec) override {
    const double W = p.real("thickness"), H = p.real("width"), L0 = p.real("L_start"), F = p.real("force");
    const Material mat{p.real("E"), p.real("nu"), p.real("rho")};
    Model m;
    VariableLengthBodySpec spec;
    spec.thickness = W;
    spec.width = H;
    spec.axis = Vec3::UnitX();
    spec.thickness_direction = Vec3::UnitZ();
    spec.length = L0;
    spec.elements = p.integer("elements");
    spec.options.material = mat;
    spec.options.element = ElementOptionsFrom(p);
    spec.law = MaterialLaw::Free();  // the guide is frictionless: the momentum balance decides
    const Checkpoint* resume = rec.resume_from();
    if (resume && resume->layers.size() != static_cast<size_t>(spec.elements + 1))
      throw CheckpointError("checkpoint of scene 'slide' has " + std::to_string(resume->layers.size()) +
                            " node layers (" + std::to_string(spec.elements + 1) + " expected)");
    VariableLengthBody strip = resume ? VariableLengthBody(m, spec, resume->layers, ExitFrame::Constant())
                                      : VariableLengthBody(m, spec, ExitFrame::Constant());
    const int guide = strip.exit_layer();
    const BoxMesh& mesh = m.mesh(0);
    m.AddLoad(std::make_unique<PointForce>(m, 0, strip.TipPoint(), Vec3(F, 0, 0)));
    m.Finalize();
    GeneralizedAlphaOptions go;
    go.rho_inf = p.real("rho_inf");
    go.newton = NewtonOptionsFrom(p);
    m.SetThreads(ThreadsFrom(p));
    GeneralizedAlpha ga(m, go);
    if (resume)
      RestoreState(*resume, &m, &ga);
    else
      ga.Initialize(0.0);
    rec.SetColumns({"t", "tip_x", "tip_y", "tip_z", "length", "speed", "length_ref", "speed_ref", "E_kin", "E_strain",
                    "mass"});
    // the reference solution's state and the largest error so far come with a checkpoint
    double L = resume ? resume->value("length_ref") : L0, u = resume ? resume->value("speed_ref") : 0.0;
    double worst = resume ? resume->value("max_length_error") : 0.0;
    const double k = F / (mat.rho * W * H);
    const auto row = [&](double t) {
      const Vec3 tip = m.Position(0, Vec3(0.5 * W, 0.5 * H, 0.0));
      const Energies e = m.CalcEnergies();
      const double Lm = m.q()[mesh.layer_coordinate(guide)], um = m.v()[mesh.layer_coordinate(guide)];
      worst = std::max(worst, std::abs(Lm - L) / L);
      rec.Row({t, tip.x(), tip.y(), tip.z(), Lm, um, L, u, e.kinetic, e.strain, m.BodyMass(0)});
    };
    if (!resume) row(0.0);
    const double dt = p.real("dt"), t_end = p.real("t_end");
    const long nsteps = StepCount(t_end, dt);
    const int every = p.integer("output_every");
    const auto checkpoint = [&](long step) {
      Checkpoint ck;
      CaptureState(m, ga, step, &ck);
      ck.layers = strip.layers();
      ck.values = {{"length_ref", L}, {"speed_ref", u}, {"max_length_error", worst}};
      rec.SaveCheckpoint(ck);
    };
    for (long s = resume ? resume->step + 1 : 1; s <= nsteps; ++s) {
      if (rec.StopRequested()) {
        checkpoint(s - 1);
        return;
      }
      const double h = t_end / nsteps;
      const StepReport sr = ga.Step(h);
      rec.AddSteps(sr.substeps);
      rec.AddNewtonIterations(sr.newton_iterations);
      if (!sr.ok) throw std::runtime_error(sr.message);
      for (int j = 0; j < 10; ++j) {  // RK4 of the momentum balance at h/10
        const double hh = h / 10;
        const auto f = [k](double LL, double uu, double* dL, double* du) { *dL = uu, *du = k / LL; };
        double a1, b1, a2, b2, a3, b3, a4, b4;
        f(L, u, &a1, &b1);
        f(L + 0.5 * hh * a1, u + 0.5 * hh * b1, &a2, &b2);
        f(L + 0.5 * hh * a2, u + 0.5 * hh * b2, &a3, &b3);
        f(L + hh * a3, u + hh * b3, &a4, &b4);
        L += hh / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
        u += hh / 6 * (b1 + 2 * b2 + 2 * b3 + b4);
      }
      if (s % every == 0 || s == nsteps) row(ga.time());
      rec.SetResult("max_length_error_vs_momentum_balance", worst);
      rec.Progress(ga.time() / t_end, "t = " + std::to_string(ga.time()));
      if (rec.CheckpointDue(ga.time())) checkpoint(s);
    }
    rec.SetResult("max_length_error_vs_momentum_balance", worst);
  }
};

}  // namespace

std::vector<std::unique_ptr<Scene>> MakeMovingBeamScenes() {
  std::vector<std::unique_ptr<Scene>> v;
  v.push_back(std::make_unique<MovingBeamScene>(true));
  v.push_back(std::make_unique<MovingBeamScene>(false));
  v.push_back(std::make_unique<SlideScene>());
  return v;
}

}  // namespace ale::scenes
