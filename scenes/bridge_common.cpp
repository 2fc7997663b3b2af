#include "bridge_common.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Geometry>

#include "ale/loads.hpp"
#include "ale/errors.hpp"
#include "checkpoint.hpp"
#include "run_output.hpp"
#include "ale/static_solver.hpp"
#include "scene_common.hpp"

namespace ale::scenes {

BeamSpec BeamSpecFrom(const ParamSet& p) {
  BeamSpec b;
  b.length = p.real("length");
  b.width = p.real("width");
  b.height = p.real("height");
  b.elements = p.integer("elements");
  b.material = Material{p.real("E"), p.real("nu"), p.real("rho")};
  return b;
}

int AddBeamAlongX(Model& model, const BeamSpec& b, const ElementOptions& eo) {
  BoxMeshSpec ms;
  ms.length = b.length;
  ms.width = b.width;
  ms.height = b.height;
  ms.elements = b.elements;
  ms.placement = BeamAlongX();
  ms.placement.origin = b.root;
  BodyOptions bo;
  bo.material = b.material;
  bo.element = eo;
  return model.AddBody(ms, bo);
}

void PreloadChordwise(Model* model, int body, const BeamSpec& b, const ElementOptions& eo, double delta) {
  if (delta == 0.0) return;
  // The same beam, clamped at its root, under the tip force of linear theory, solved statically.
  Model scratch;
  const int sb = AddBeamAlongX(scratch, b, eo);
  scratch.ClampLayer(sb, 0);
  const double EI = b.material.E * b.height * b.width * b.width * b.width / 12.0;
  const Vec3 F(0, 3 * EI * delta / (b.length * b.length * b.length), 0);
  scratch.AddLoad(std::make_unique<PointForce>(scratch, sb, Vec3(0.5 * b.width, 0.5 * b.height, b.length), F));
  scratch.Finalize();
  StaticOptions so;
  so.load_steps = 5;
  const StaticResult r = SolveStatic(scratch, so);
  if (!r.converged) throw std::runtime_error("pre-load of the bent beam did not converge: " + r.message);
  const int n = scratch.mesh(sb).num_coordinates();
  model->upd_q().segment(model->body_offset(body), n) = scratch.q().segment(scratch.body_offset(sb), n);
}

void SetRigidRotationVelocity(Model* model, int body, const Vec3& omega) {
  const BoxMesh& mesh = model->mesh(body);
  const int off = model->body_offset(body);
  for (int n = 0; n < mesh.num_nodes(); ++n)
    for (int c = 0; c < 4; ++c) {
      const int k = off + mesh.node_coordinate(n, 3 * c);
      model->upd_v().segment<3>(k) = omega.cross(Vec3(model->q().segment<3>(k)));
    }
}

bridge::StepperOptions StepperOptionsFrom(const ParamSet& p) {
  bridge::StepperOptions o;
  o.integrator.rho_inf = p.real("rho_inf");
  o.integrator.newton = NewtonOptionsFrom(p);
  o.max_step = p.real("dt");
  return o;
}

double SmoothSpinUpMotion::Eval(double t, int k) const {
  if (T_ <= 0.0 || t >= T_) {
    const double t0 = T_ > 0 ? T_ / 2 : 0.0;
    return k == 0 ? omega_ * (t - t0) : k == 1 ? omega_ : 0.0;
  }
  const double w = 2 * M_PI / T_;
  return k == 0   ? omega_ / T_ * (t * t / 2 + (std::cos(w * t) - 1) / (w * w))
         : k == 1 ? omega_ / T_ * (t - std::sin(w * t) / w)
                  : omega_ / T_ * (1 - std::cos(w * t));
}

std::vector<double> CoupledEnergyValues(const SimTK::MultibodySystem& system, const bridge::FlexibleBodySubsystem& flex,
                                        const SimTK::State& s0) {
  SimTK::State s = s0;
  system.realize(s, SimTK::Stage::Dynamics);
  const Energies e = flex.getModel().CalcEnergies();
  const double rigid_kin = system.getMatterSubsystem().calcKineticEnergy(s);
  const double rigid_pot = system.calcPotentialEnergy(s) - flex.calcFlexPotentialEnergy(s);
  const double kin = e.kinetic + rigid_kin, grav = e.gravity + rigid_pot;
  return {kin, e.strain, grav, kin + e.strain + grav + (e.loads == e.loads ? e.loads : 0.0), 0.0};
}

namespace {

render::Vec3f F3(const SimTK::Vec3& v) { return {float(v[0]), float(v[1]), float(v[2])}; }

class PrimitiveCollector : public SimTK::DecorativeGeometryImplementation {
 public:
  PrimitiveCollector(const SimTK::Transform& X_GB, std::vector<render::RigidPrimitive>* out) : X_GB_(X_GB), out_(out) {}

  void implementBrickGeometry(const SimTK::DecorativeBrick& g) override {
    render::RigidPrimitive p = Start(g, render::RigidPrimitive::Kind::kBox);
    p.half_extents = F3(g.getHalfLengths().elementwiseMultiply(g.getScaleFactors()));
    out_->push_back(p);
  }
  void implementCylinderGeometry(const SimTK::DecorativeCylinder& g) override {
    render::RigidPrimitive p = Start(g, render::RigidPrimitive::Kind::kCylinder);
    p.radius = float(g.getRadius());
    p.half_length = float(g.getHalfHeight());
    out_->push_back(p);
  }
  void implementSphereGeometry(const SimTK::DecorativeSphere& g) override {
    render::RigidPrimitive p = Start(g, render::RigidPrimitive::Kind::kSphere);
    p.radius = float(g.getRadius());
    out_->push_back(p);
  }
  void implementLineGeometry(const SimTK::DecorativeLine& g) override {
    render::RigidPrimitive p = Start(g, render::RigidPrimitive::Kind::kLine);
    p.p0 = F3(g.getPoint1());
    p.p1 = F3(g.getPoint2());
    out_->push_back(p);
  }
  void implementFrameGeometry(const SimTK::DecorativeFrame& g) override {
    render::RigidPrimitive p = Start(g, render::RigidPrimitive::Kind::kFrame);
    p.length = float(g.getAxisLength());
    out_->push_back(p);
  }
  // Shapes the renderer has no primitive for are skipped.
  void implementPointGeometry(const SimTK::DecorativePoint&) override {}
  void implementCircleGeometry(const SimTK::DecorativeCircle&) override {}
  void implementEllipsoidGeometry(const SimTK::DecorativeEllipsoid&) override {}
  void implementTextGeometry(const SimTK::DecorativeText&) override {}
  void implementMeshGeometry(const SimTK::DecorativeMesh&) override {}
  void implementMeshFileGeometry(const SimTK::DecorativeMeshFile&) override {}
  void implementTorusGeometry(const SimTK::DecorativeTorus&) override {}
  void implementArrowGeometry(const SimTK::DecorativeArrow&) override {}
  void implementConeGeometry(const SimTK::DecorativeCone&) override {}

 private:
  render::RigidPrimitive Start(const SimTK::DecorativeGeometry& g, render::RigidPrimitive::Kind kind) const {
    render::RigidPrimitive p;
    p.kind = kind;
    const SimTK::Transform X = X_GB_ * g.getTransform();
    p.pose.origin = F3(X.p());
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) p.pose.R[3 * i + j] = float(X.R()[i][j]);
    const SimTK::Vec3 c = g.getColor();
    if (c[0] >= 0) p.color = {float(c[0]), float(c[1]), float(c[2])};
    return p;
  }
  SimTK::Transform X_GB_;
  std::vector<render::RigidPrimitive>* out_;
};

}  // namespace

void AddPedestal(SimTK::SimbodyMatterSubsystem& matter) {
  SimTK::MobilizedBody& ground = matter.updGround();
  ground.addBodyDecoration(SimTK::Transform(SimTK::Rotation(M_PI / 2, SimTK::XAxis), SimTK::Vec3(0, 0, -0.5)),
                           SimTK::DecorativeCylinder(0.04, 0.45).setColor(SimTK::Vec3(0.55)));
  ground.addBodyDecoration(SimTK::Transform(SimTK::Vec3(0, 0, -0.97)),
                           SimTK::DecorativeBrick(SimTK::Vec3(0.4, 0.4, 0.03)).setColor(SimTK::Vec3(0.7)));
}

std::vector<render::RigidPrimitive> RigidPrimitives(const SimTK::SimbodyMatterSubsystem& matter, const SimTK::State& s) {
  std::vector<render::RigidPrimitive> out;
  for (SimTK::MobilizedBodyIndex b(0); b < matter.getNumBodies(); ++b) {
    const SimTK::MobilizedBody& mb = matter.getMobilizedBody(b);
    PrimitiveCollector collect(mb.getBodyTransform(s), &out);
    const SimTK::Body& body = mb.getBody();
    for (int i = 0; i < body.getNumDecorations(); ++i) body.getDecoration(i).implementGeometry(collect);
  }
  return out;
}

void StartCoupled(bridge::GeneralizedAlphaStepper& stepper, const SimTK::State& s, Recorder& rec) {
  const Checkpoint* resume = rec.resume_from();
  if (!resume) {
    stepper.initialize(s);
    return;
  }
  if (!resume->has_stepper)
    throw CheckpointError("checkpoint of scene '" + resume->scene + "' holds no Simbody-bridge state (written by another version?)");
  try {
    stepper.restore(s, resume->stepper);
  } catch (const InvalidArgument& e) {
    throw CheckpointError("checkpoint of scene '" + resume->scene + "' does not fit the system rebuilt from its parameters: " + e.what());
  }
}

void RunCoupled(const SimTK::MultibodySystem& system, const bridge::FlexibleBodySubsystem& flex,
                bridge::GeneralizedAlphaStepper& stepper, const ParamSet& p, Recorder& rec,
                const std::function<std::vector<double>()>& sensors, const std::vector<std::string>& names,
                double t_end_arg, bool sensors_every_step, const RunningValues& values) {
  std::vector<std::string> cols{"t"};
  cols.insert(cols.end(), names.begin(), names.end());
  rec.SetColumns(cols);
  const auto row = [&] {
    std::vector<double> r{stepper.getTime()};
    for (double v : sensors()) r.push_back(v);
    rec.Row(r);
  };
  const auto frame = [&] {
    if (!rec.WantsFrame(stepper.getTime())) return;
    FrameSource src = FrameSource::AllBodies(flex.getModel());
    src.rigid = RigidPrimitives(system.getMatterSubsystem(), stepper.getState());
    rec.Frame(stepper.getTime(), src);
  };
  const Checkpoint* resume = rec.resume_from();
  double max_pos = 0, max_slope = 0, t0 = stepper.getTime();
  RunningValues kept = values;
  kept.insert(kept.end(), {{"max_coupling_error_m", &max_pos}, {"max_coupling_slope_error", &max_slope}, {"t_start", &t0}});
  if (resume)
    for (auto& [name, x] : kept) *x = resume->value(name);
  // the boundary-element events of the variable-length bodies, recorded as they happen (on
  // resume the bodies' events so far came with the checkpoint, and the recorder has them)
  std::vector<size_t> recorded(flex.getNumVariableLengthBodies(), 0);
  for (int i = 0; resume && i < flex.getNumVariableLengthBodies(); ++i) recorded[i] = flex.getVariableLengthBody(i).events().size();
  const auto record_events = [&] {
    for (int i = 0; i < flex.getNumVariableLengthBodies(); ++i) {
      const auto& ev = flex.getVariableLengthBody(i).events();
      for (; recorded[i] < ev.size(); ++recorded[i]) {
        const RemeshEvent& r = ev[recorded[i]];
        Event e;
        e.t = r.t;
        e.kind = r.name();
        e.n_elements = r.elements;
        e.detail = r.Describe();
        rec.AddEvent(e);
      }
    }
  };
  const auto checkpoint = [&](long step) {
    Checkpoint c;
    c.step = step;
    c.t = stepper.getTime();
    c.has_stepper = true;
    c.stepper = stepper.getCheckpoint();
    for (const auto& [name, x] : kept) c.values.emplace_back(name, *x);
    rec.SaveCheckpoint(c);
  };
  if (!resume) {
    row();
    frame();
  }
  const double dt = p.real("dt"), t_end = t_end_arg >= 0 ? t_end_arg : p.real("t_end");
  const long nsteps = std::max(1L, std::lround((t_end - t0) / dt));
  const int every = p.integer("output_every");
  for (long k = resume ? resume->step + 1 : 1; k <= nsteps; ++k) {
    if (rec.StopRequested()) {
      checkpoint(k - 1);
      break;
    }
    const StepReport sr = stepper.stepTo(t0 + (t_end - t0) * static_cast<double>(k) / nsteps);
    rec.AddSteps(sr.substeps);
    rec.AddNewtonIterations(sr.newton_iterations);
    if (sr.rejections > 0) {
      Event e;
      e.t = stepper.getTime();
      e.kind = "step_cut";
      e.detail = std::to_string(sr.rejections) + " rejected sub-steps, smallest h = " + std::to_string(sr.h_used);
      rec.AddEvent(e);
    }
    if (!sr.ok) {
      row();
      throw std::runtime_error(sr.message);
    }
    record_events();
    max_pos = std::max(max_pos, stepper.getCouplingPositionError());
    max_slope = std::max(max_slope, stepper.getCouplingSlopeError());
    if (k % every == 0 || k == nsteps)
      row();
    else if (sensors_every_step)
      sensors();
    frame();
    std::ostringstream os;
    os << "t = " << stepper.getTime();
    rec.Progress((stepper.getTime() - t0) / (t_end - t0), os.str());
    if (rec.CheckpointDue(stepper.getTime())) checkpoint(k);
  }
  rec.SetResult("max_coupling_error_m", max_pos);
  if (flex.getNumVariableLengthBodies() > 0) {  // the conservation of the splits and merges
    double max_p = 0.0, max_L = 0.0;
    for (int i = 0; i < flex.getNumVariableLengthBodies(); ++i)
      for (const RemeshEvent& e : flex.getVariableLengthBody(i).events()) {
        max_p = std::max(max_p, e.momentum_jump.norm());
        max_L = std::max(max_L, e.angular_momentum_jump.norm());
      }
    rec.SetResult("max_momentum_jump", max_p);          // [N s], of the flexible body
    rec.SetResult("max_angular_momentum_jump", max_L);  // [N m s], about the exit
  }
  rec.SetResult("max_coupling_slope_error", max_slope);
}

}  // namespace ale::scenes
