// Scenes of issue 4: an axially moving beam leaving (deploy) or entering (retract) a rigid hub
// fixed in space — seed example 4.3 — with boundary elements split and merged as the length
// outside the hub changes.
//
// Layout: the material coordinate h runs from the tip (the head face, h = 0) to the hub; the
// last node layer is the hub exit, held at x = 0 (positions and in-face slopes fixed, the axial
// slopes free as at a clamp) while its material coordinate is prescribed,
// h_hub(t) = L0 ± v t, so material flows through it. Every other layer is a material layer
// (fixed h). The beam leaves the hub along +X; its thin side is Z; transverse motion along Z.
// With `hub_omega` != 0 the exit layer is not fixed but held in a frame rotating about +Z through
// the exit centre (ale::ExitFrame, HoldLayerInFrame), so the beam sweeps the XY plane.
//
// Boundary elements (seed §3, Fig. 2; notes §8): when the element at the hub grows past L_max it
// is split at h_prev + `nominal`, leaving an interior element of the nominal length and a short
// boundary element; when it shrinks below L_min, the layer between it and its neighbour is
// removed (the two merge). The model is rebuilt with the new layers; surviving nodes keep their
// coordinates, velocities and the integrator's acceleration-like history, new nodes take them
// from the current interpolation at their material coordinate.
#include <cmath>
#include <memory>
#include <sstream>

#include <Eigen/Dense>

#include "ale/exit_frame.hpp"
#include "ale/generalized_alpha.hpp"
#include "ale/quadrature.hpp"
#include "ale/remesh.hpp"
#include "ale/shape_functions.hpp"
#include "ale/loads.hpp"
#include "ale/static_solver.hpp"
#include "checkpoint.hpp"
#include "run_output.hpp"
#include "scene_common.hpp"

namespace ale::scenes {
namespace {

struct DeployConfig {
  double W = 0.00952;  // local x = global Z (thin side)
  double H = 0.154;    // local y = global Y
  Material mat{6.8335e10, 0.3, 2738.6};
  ElementOptions element;
  double L0 = 1.8;      // outside the hub at t = 0
  double speed = 0.1;   // > 0 deploy, < 0 retract [m/s]
  double L_max = 0.9, L_min = 0.3, nominal = 0.6;
  double hub_omega = 0.0;    // hub rate about +Z through the exit centre [rad/s]; 0: fixed hub
  double hub_spin_up = 0.0;  // time to ramp the hub rate up from 0 [s]; 0: full rate at t = 0
  int threads = 1;           // of the element loop of every model built (scene parameter `threads`)
  // Deployment law of the exit's material coordinate: constant rate h = L0 + speed t, or
  // oscillating h = L0 + A sin(2 pi t / T) (repeated insertion and removal).
  bool oscillating = false;
  double law_amplitude = 0.0, law_period = 1.0;
};

/// h_hub(t) and its first two time derivatives for the deployment law of `c`.
void HubLaw(const DeployConfig& c, double t, double* h, double* hd, double* hdd) {
  if (!c.oscillating) {
    *h = c.L0 + c.speed * t;
    *hd = c.speed;
    *hdd = 0.0;
    return;
  }
  const double w = 2.0 * M_PI / c.law_period, s = std::sin(w * t);
  *h = c.L0 + c.law_amplitude * s;
  *hd = c.law_amplitude * w * std::cos(w * t);
  *hdd = -c.law_amplitude * w * w * s;
}

class MovingBeam {
 public:
  MovingBeam(const DeployConfig& c, std::vector<double> layers) : c_(c) { Build(std::move(layers)); }

  Model& model() { return *model_; }
  const std::vector<double>& layers() const { return layers_; }
  int hub_layer() const { return static_cast<int>(layers_.size()) - 1; }
  double HubH(double t) const {
    double h, hd, hdd;
    HubLaw(c_, t, &h, &hd, &hdd);
    return h;
  }
  double HubRate(double t) const {
    double h, hd, hdd;
    HubLaw(c_, t, &h, &hd, &hdd);
    return hd;
  }
  /// The exit frame: pose I at t = 0 (the exit centre at the origin), turning about +Z.
  ExitFrame HubFrame() const { return ExitFrame::Rotating(Vec3::Zero(), Vec3::UnitZ(), c_.hub_omega, c_.hub_spin_up); }

  /// Builds a fresh model with these layers (reference configuration, at rest).
  void Build(std::vector<double> layers) {
    layers_ = std::move(layers);
    model_ = std::make_unique<Model>();
    model_->SetThreads(c_.threads);
    BoxMeshSpec ms;
    ms.width = c_.W;
    ms.height = c_.H;
    ms.elements = static_cast<int>(layers_.size()) - 1;
    ms.h0 = 0.0;
    ms.length = layers_.back();
    ms.layer_h = layers_;
    ms.placement.origin = Vec3(layers_.back(), 0, 0);  // tip at x = L, hub at x = 0
    ms.placement.R.col(0) = Vec3::UnitZ();
    ms.placement.R.col(1) = Vec3::UnitY();
    ms.placement.R.col(2) = -Vec3::UnitX();  // h grows toward the hub
    BodyOptions bo;
    bo.material = c_.mat;
    bo.element = c_.element;
    model_->AddBody(ms, bo);
    const BoxMesh& mesh = model_->mesh(0);
    if (c_.hub_omega == 0.0) {  // fixed hub
      for (int n : mesh.LayerNodes(hub_layer()))
        for (int k = 0; k < 9; ++k) model_->SetKind(mesh.node_coordinate(n, k), CoordinateKind::kFixed);
    } else {  // rotating hub: the reference exit layer is the layer's pose in the frame
      HoldLayerInFrame(*model_, 0, hub_layer(), HubFrame(), 0.0);
    }
    const DeployConfig c = c_;
    model_->Prescribe(mesh.layer_coordinate(hub_layer()),
                      [c](double t, double* q, double* qd, double* qdd) { HubLaw(c, t, q, qd, qdd); });
  }

  double BoundaryLength() const { return layers_[hub_layer()] - layers_[hub_layer() - 1]; }

  /// Rebuilds the model with `new_layers` (the hub layer's h is the current one) and transfers the
  /// state and the integrator history; returns the new integrator.
  std::unique_ptr<GeneralizedAlpha> Remesh(std::vector<double> new_layers, double t, const GeneralizedAlpha& ga,
                                           const GeneralizedAlphaOptions& go) {
    Model& old = *model_;
    Eigen::VectorXd qdd_old = old.a(), apseudo_old = Eigen::VectorXd::Zero(old.num_coordinates());
    old.ScatterUnknowns(ga.pseudo_accelerations(), &apseudo_old);
    auto keep = std::move(model_);
    const std::vector<double> old_layers = layers_;
    Build(std::move(new_layers));
    Model& m = *model_;
    const BoxMesh& mesh = m.mesh(0);
    const BoxMesh& om = keep->mesh(0);
    // Surviving layers continue their old layer (the hub's h has moved on: it continues the old
    // hub layer); new layers take the current interpolation (ale::TransferBodyState).
    std::vector<int> src(mesh.num_layers(), -1);
    for (int l = 0; l < mesh.num_layers(); ++l) {
      for (int k = 0; k + 1 < om.num_layers(); ++k)
        if (std::abs(old_layers[k] - layers_[l]) < 1e-12) src[l] = k;
      if (l == hub_layer()) src[l] = om.num_layers() - 1;
    }
    const TransferHistory th = TransferBodyState(*keep, TransferHistory{qdd_old, apseudo_old}, 0, src, &m);
    const Eigen::VectorXd& qdd = th.qdd;
    const Eigen::VectorXd& ap = th.a_pseudo;
    m.Finalize();
    if (mesh.num_layers() < om.num_layers()) RelaxMerge(t);
    auto next = std::make_unique<GeneralizedAlpha>(m, go);
    next->Reset(t, m.GatherUnknowns(qdd), m.GatherUnknowns(ap), Eigen::VectorXd::Zero(m.num_multipliers()));
    return next;
  }

 private:
  // Merge: the surviving nodes describe the old two-element field only approximately, and the
  // stiff axial direction turns the ~1e-5 m mismatch into a strain-energy spike. Relax it: one
  // or two Newton steps of statics on the free coordinates of the layer before the hub and the
  // hub's axial slopes only (every other coordinate held), which removes the local, spurious
  // strain and leaves the global shape and all velocities as they were.
  void RelaxMerge(double t) {
    Model& m = *model_;
    const BoxMesh& mesh = m.mesh(0);
    std::vector<int> coords;
    for (int n : mesh.LayerNodes(hub_layer() - 1))
      for (int k = 0; k < 12; ++k) coords.push_back(mesh.node_coordinate(n, k));
    for (int n : mesh.LayerNodes(hub_layer()))
      for (int k = 9; k < 12; ++k) coords.push_back(mesh.node_coordinate(n, k));
    RelaxCoordinates(&m, t, coords, 2);
  }

  DeployConfig c_;
  std::vector<double> layers_;
  std::unique_ptr<Model> model_;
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
    };
    return p;
  }
  bool SupportsCheckpoints(const ParamSet&) const override { return true; }

  void Run(const ParamSet& p, Recorder& rec) override {
    DeployConfig c;
    c.W = p.real("thickness");
    c.H = p.real("width");
    c.mat = Material{p.real("E"), p.real("nu"), p.real("rho")};
    c.element = ElementOptionsFrom(p);
    c.L0 = p.real("L_start");
    c.speed = deploy_ ? p.real("speed") : -p.real("speed");
    c.L_max = p.real("L_max");
    c.L_min = p.real("L_min");
    c.nominal = p.real("nominal");
    c.hub_omega = p.real("hub_omega");
    c.threads = ThreadsFrom(p);
    c.hub_spin_up = p.real("hub_spin_up");
    c.oscillating = p.choice("law") == "oscillating";
    c.law_amplitude = p.real("law_amplitude");
    c.law_period = p.real("law_period");
    const double L_total = p.real("L_total");
    if (c.L0 > L_total)
      throw ParameterError("parameter 'L_start' = " + FormatReal(c.L0) + " exceeds 'L_total' = " + FormatReal(L_total) +
                           " [m]");
    if (c.L_min >= c.nominal || c.nominal >= c.L_max || c.L_max - c.nominal < c.L_min) {
      throw ParameterError("parameters 'L_min', 'nominal', 'L_max' = " + FormatReal(c.L_min) + ", " +
                           FormatReal(c.nominal) + ", " + FormatReal(c.L_max) +
                           " must satisfy L_min < nominal < L_max and L_max - nominal >= L_min (else a split is "
                           "undone by a merge at once)");
    }
    const int n0 = p.integer("elements");
    {
      // The initial boundary element L_start / elements must not be merged at once (below L_min),
      // and a merge of it with its neighbour must not be split again at once (retract: above
      // L_max - L_min).
      const double l0 = c.L0 / n0;
      const double hi = deploy_ ? 1e300 : c.L_max - c.L_min;
      if (l0 < c.L_min * (1 - 1e-12) || l0 > hi * (1 + 1e-12)) {
        throw ParameterError("parameters 'L_start' / 'elements' = " + FormatReal(c.L0) + " / " + std::to_string(n0) +
                             " give elements of " + FormatReal(l0) + " m, which must lie in [L_min, " +
                             (deploy_ ? std::string("inf") : std::string("L_max - L_min")) + "] = [" +
                             FormatReal(c.L_min) + ", " + (deploy_ ? std::string("inf") : FormatReal(hi)) +
                             "] (else a boundary element is merged or split right away) [m]");
      }
    }
    if (c.oscillating) {
      // The length stays in [L_start - A, L_start + A]: at most L_total, and at least the tip
      // element (never merged) plus a boundary element of L_min.
      const double A = c.law_amplitude, lo = c.L0 / n0 + c.L_min;
      if (p.real("t_end") == 0.0)
        throw ParameterError("parameter 't_end' = '0' with law=oscillating: the oscillation has no natural end, set t_end > 0 [s]");
      if (c.L0 + A > L_total * (1 + 1e-12) || c.L0 - A < lo * (1 - 1e-12)) {
        throw ParameterError("parameters 'L_start' = " + FormatReal(c.L0) + ", 'law_amplitude' = " + FormatReal(A) +
                             " move the length through [" + FormatReal(c.L0 - A) + ", " + FormatReal(c.L0 + A) +
                             "], which must lie in [L_start / elements + L_min, L_total] = [" + FormatReal(lo) + ", " +
                             FormatReal(L_total) + "] [m]");
      }
    }
    const Checkpoint* resume = rec.resume_from();
    std::vector<double> layers(n0 + 1);
    for (int l = 0; l <= n0; ++l) layers[l] = c.L0 * l / n0;
    if (resume && resume->layers.size() < 3)
      throw CheckpointError("checkpoint of scene '" + name() + "' has " + std::to_string(resume->layers.size()) +
                            " node layers (at least 3 expected)");
    MovingBeam beam(c, resume ? resume->layers : layers);
    // Static pre-load: a tip force along -Z, first from beam theory (P = 3 E I δ0 / L³), then
    // rescaled once by the ratio of the wanted to the obtained deflection (the response is linear
    // at these amplitudes), so the dynamics starts from the static shape with tip deflection δ0.
    const double I = c.H * c.W * c.W * c.W / 12.0;
    const double delta0 = p.real("delta0");
    const double P_theory = 3.0 * c.mat.E * I * delta0 / (c.L0 * c.L0 * c.L0);
    double P = P_theory;
    for (int pass = 0; pass < 2 && delta0 != 0.0 && !resume; ++pass) {  // resume: the state is the checkpoint's
      DeployConfig c_static = c;  // the pre-load is static: hub at rest in its t = 0 pose
      c_static.hub_omega = 0.0;
      MovingBeam pre(c_static, layers);
      Model& pm = pre.model();
      pm.AddLoad(std::make_unique<PointForce>(pm, 0, Vec3(0.5 * c.W, 0.5 * c.H, 0.0), Vec3(0, 0, -P)));
      pm.Finalize();
      StaticOptions so;
      so.load_steps = 1;
      so.newton = NewtonOptionsFrom(p);
      const StaticResult sr = SolveStatic(pm, so);
      if (!sr.converged) throw std::runtime_error("static pre-load failed: " + sr.message);
      rec.AddNewtonIterations(sr.newton_iterations);
      const double got = -pm.Position(0, Vec3(0.5 * c.W, 0.5 * c.H, 0.0)).z();
      beam.model().upd_q() = pm.q();
      if (pass == 0) P *= delta0 / got;
    }
    rec.SetResult("preload_force_beam_theory", P_theory);
    // Material layers move with the material along the beam: velocity speed · (−r,h/|r,h|).
    if (resume) {
      beam.model().upd_q() = resume->q;
      beam.model().Finalize();
    } else {
      Model& m = beam.model();
      const BoxMesh& mesh = m.mesh(0);
      for (int l = 0; l < beam.hub_layer(); ++l)
        for (int n : mesh.LayerNodes(l)) {
          const Vec3 rh = m.q().segment<3>(mesh.node_coordinate(n, 9));
          m.upd_v().segment<3>(mesh.node_coordinate(n, 0)) = -beam.HubRate(0.0) * rh.normalized();
        }
      if (c.hub_omega != 0.0) {
        // Rotating hub: plus the rigid rotation at the hub's initial rate, r' += w x r and
        // r,k' = w x r,k, on every coordinate the exit layer does not prescribe.
        const Vec3 w = beam.HubFrame().At(0.0).omega;
        for (int l = 0; l <= beam.hub_layer(); ++l)
          for (int n : mesh.LayerNodes(l))
            for (int k = (l == beam.hub_layer() ? 3 : 0); k < 4; ++k) {
              const int i = mesh.node_coordinate(n, 3 * k);
              m.upd_v().segment<3>(i) += w.cross(Vec3(m.q().segment<3>(i)));
            }
      }
      m.Finalize();
    }
    GeneralizedAlphaOptions go;
    go.rho_inf = p.real("rho_inf");
    go.newton = NewtonOptionsFrom(p);
    auto ga = std::make_unique<GeneralizedAlpha>(beam.model(), go);
    if (resume)
      RestoreState(*resume, &beam.model(), ga.get());
    else
      ga->Initialize(0.0);
    const double dt = p.real("dt");
    double t_end = p.real("t_end");
    if (t_end == 0.0) t_end = deploy_ ? (L_total - c.L0) / c.speed : (c.L0 - c.L_max) / (-c.speed);
    if (!(t_end > 0.0)) {
      throw ParameterError(deploy_ ? "parameters 'L_start' = " + FormatReal(c.L0) + ", 'L_total' = " + FormatReal(L_total) +
                                         ": nothing left to deploy with t_end = 0 (set L_start < L_total or t_end > 0) [m]"
                                   : "parameters 'L_start' = " + FormatReal(c.L0) + ", 'L_max' = " + FormatReal(c.L_max) +
                                         ": nothing to retract with t_end = 0 (set L_start > L_max or t_end > 0) [m]");
    }
    if (!resume) {  // on resume these results come with the checkpoint
      const double tip_z0 = beam.model().Position(0, Vec3(0.5 * c.W, 0.5 * c.H, 0.0)).z();
      rec.SetResult("static_tip_deflection", tip_z0);
      rec.SetResult("preload_force", P);  // P / P_beam_theory = the model's static stiffness ratio
    }
    std::vector<std::string> cols{"t"};
    for (const auto& s : BeamSensors::TipNames()) cols.push_back(s);
    for (const auto& s : EnergyNames()) cols.push_back(s);
    cols.insert(cols.end(), {"tip_transverse", "length", "n_elements", "mass"});
    rec.SetColumns(cols);
    BeamSensors bs;
    bs.width = c.W;
    bs.height = c.H;
    bs.axis0 = -Vec3::UnitX();  // r,h points toward the hub
    bs.d1_0 = Vec3::UnitZ();
    const auto row = [&](double t) {
      Model& m = beam.model();
      std::vector<double> r{t};
      for (double x : bs.Tip(m, 0.0)) r.push_back(x);
      for (double x : EnergyValues(m)) r.push_back(x);
      r.push_back(r[3]);  // tip_transverse = tip_z
      r.push_back(m.q()[m.mesh(0).layer_coordinate(beam.hub_layer())]);
      r.push_back(m.mesh(0).num_elements());
      r.push_back(m.BodyMass(0));
      rec.Row(r);
    };
    if (!resume) row(0.0);
    // Frames: the beam measured from its undeformed shape at the current flow (the material at
    // the exit h_hub(t) sits at x = 0), the hub as a grey box behind the exit, the world axes.
    const auto frame = [&](double t) {
      if (!rec.WantsFrame(t)) return;
      Placement flow;
      flow.origin = Vec3(beam.HubH(t), 0, 0);
      flow.R.col(0) = Vec3::UnitZ();
      flow.R.col(1) = Vec3::UnitY();
      flow.R.col(2) = -Vec3::UnitX();
      FrameSource src;
      src.flexible.push_back({&beam.model(), 0, &flow});
      render::RigidPrimitive hub;
      hub.kind = render::RigidPrimitive::Kind::kBox;
      hub.pose.origin = {-0.2f, 0, 0};
      hub.half_extents = {0.2f, static_cast<float>(0.75 * c.H), static_cast<float>(4 * c.W)};
      src.rigid.push_back(hub);
      render::RigidPrimitive axes;
      axes.kind = render::RigidPrimitive::Kind::kFrame;
      axes.pose.origin = {-0.4f, 0, -static_cast<float>(4 * c.W)};
      axes.length = 0.3f;
      src.rigid.push_back(axes);
      src.has_focus = true;
      src.focus = beam.model().Position(0, Vec3(0.5 * c.W, 0.5 * c.H, 0.0));
      rec.Frame(t, src);
    };
    if (!resume) frame(0.0);
    const long nsteps = StepCount(t_end, dt);
    const int every = p.integer("output_every");
    double max_jump = resume ? resume->value("max_energy_jump") : 0.0;
    const auto checkpoint = [&](long step) {
      Checkpoint ck;
      CaptureState(beam.model(), *ga, step, &ck);
      ck.layers = beam.layers();
      ck.values = {{"max_energy_jump", max_jump}};
      rec.SaveCheckpoint(ck);
    };
    for (long k = resume ? resume->step + 1 : 1; k <= nsteps; ++k) {
      if (rec.StopRequested()) {
        checkpoint(k - 1);
        return;
      }
      const double t_target = t_end * static_cast<double>(k) / nsteps;
      const StepReport sr = ga->Step(t_target - ga->time());
      rec.AddSteps(sr.substeps);
      rec.AddNewtonIterations(sr.newton_iterations);
      if (!sr.ok) {
        row(ga->time());
        throw std::runtime_error(sr.message);
      }
      // Boundary element events.
      std::vector<double> L = beam.layers();
      L.back() = beam.HubH(ga->time());
      const double cb = L.back() - L[L.size() - 2];
      std::string kind;
      if (cb > c.L_max) {
        L.insert(L.end() - 1, L[L.size() - 2] + c.nominal);
        kind = "insert";
      } else if (cb < c.L_min && L.size() > 3) {  // keep at least two elements
        L.erase(L.end() - 2);
        kind = "remove";
      }
      if (!kind.empty()) {
        const double e_before = EnergyValues(beam.model())[3];
        const Vec3 tip_before = beam.model().Position(0, Vec3(0.5 * c.W, 0.5 * c.H, 0.0));
        ga = beam.Remesh(L, ga->time(), *ga, go);
        const double e_after = EnergyValues(beam.model())[3];
        const Vec3 tip_after = beam.model().Position(0, Vec3(0.5 * c.W, 0.5 * c.H, 0.0));
        Event e;
        e.t = ga->time();
        e.kind = kind;
        e.n_elements = beam.model().mesh(0).num_elements();
        std::ostringstream os;
        os.precision(6);
        os << "boundary element " << cb << " m; energy jump " << (e_after - e_before) << " J; tip moved "
           << (tip_after - tip_before).norm() << " m";
        e.detail = os.str();
        rec.AddEvent(e);
        max_jump = std::max(max_jump, std::abs(e_after - e_before));
        rec.SetResult("max_energy_jump", max_jump);
      }
      if (k % every == 0 || k == nsteps || !kind.empty()) row(ga->time());
      frame(ga->time());
      rec.Progress(ga->time() / t_end, "t = " + std::to_string(ga->time()));
      if (rec.CheckpointDue(ga->time())) checkpoint(k);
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
            TangentParam("standard")};
  }
  void Run(const ParamSet& p, Recorder& rec) override {
    const double W = p.real("thickness"), H = p.real("width"), L0 = p.real("L_start"), F = p.real("force");
    const Material mat{p.real("E"), p.real("nu"), p.real("rho")};
    Model m;
    BoxMeshSpec ms;
    ms.width = W;
    ms.height = H;
    ms.length = L0;
    ms.elements = p.integer("elements");
    ms.placement.origin = Vec3(L0, 0, 0);
    ms.placement.R.col(0) = Vec3::UnitZ();
    ms.placement.R.col(1) = Vec3::UnitY();
    ms.placement.R.col(2) = -Vec3::UnitX();  // h from the tip (0) to the guide
    BodyOptions bo;
    bo.material = mat;
    bo.element = ElementOptionsFrom(p);
    m.AddBody(ms, bo);
    const BoxMesh& mesh = m.mesh(0);
    const int guide = mesh.num_layers() - 1;
    for (int n : mesh.LayerNodes(guide))
      for (int k = 0; k < 12; ++k) m.SetKind(mesh.node_coordinate(n, k), CoordinateKind::kFixed);
    m.SetKind(mesh.layer_coordinate(guide), CoordinateKind::kFree);
    m.AddLoad(std::make_unique<PointForce>(m, 0, Vec3(0.5 * W, 0.5 * H, 0.0), Vec3(F, 0, 0)));
    m.Finalize();
    GeneralizedAlphaOptions go;
    go.rho_inf = p.real("rho_inf");
    go.newton = NewtonOptionsFrom(p);
    m.SetThreads(ThreadsFrom(p));
    GeneralizedAlpha ga(m, go);
    ga.Initialize(0.0);
    rec.SetColumns({"t", "tip_x", "tip_y", "tip_z", "length", "speed", "length_ref", "speed_ref", "E_kin", "E_strain",
                    "mass"});
    double L = L0, u = 0.0, worst = 0.0;
    const double k = F / (mat.rho * W * H);
    const auto row = [&](double t) {
      const Vec3 tip = m.Position(0, Vec3(0.5 * W, 0.5 * H, 0.0));
      const Energies e = m.CalcEnergies();
      const double Lm = m.q()[mesh.layer_coordinate(guide)], um = m.v()[mesh.layer_coordinate(guide)];
      worst = std::max(worst, std::abs(Lm - L) / L);
      rec.Row({t, tip.x(), tip.y(), tip.z(), Lm, um, L, u, e.kinetic, e.strain, m.BodyMass(0)});
    };
    row(0.0);
    const double dt = p.real("dt"), t_end = p.real("t_end");
    const long nsteps = StepCount(t_end, dt);
    const int every = p.integer("output_every");
    for (long s = 1; s <= nsteps; ++s) {
      if (rec.StopRequested()) return;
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
      rec.Progress(ga.time() / t_end, "t = " + std::to_string(ga.time()));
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
