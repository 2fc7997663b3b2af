#include "ale/bridge/generalized_alpha_stepper.hpp"

#include <cmath>

#include "ale/errors.hpp"
#include "coupled_dae.hpp"

namespace ale::bridge {

void StepperOptions::Validate() const {
  integrator.Validate();
  ThrowIfNotPositive("ale::bridge::StepperOptions", "max_step", max_step);
}

struct GeneralizedAlphaStepper::Impl {
  Impl(const SimTK::MultibodySystem& s, FlexibleBodySubsystem& f, const StepperOptions& o)
      : system(s), flex(f), opt(o), dae(s, f) {}

  const SimTK::MultibodySystem& system;
  FlexibleBodySubsystem& flex;
  StepperOptions opt;
  detail::CoupledDae dae;
  std::unique_ptr<GeneralizedAlpha> ga;
  EventHook hook;
  long steps = 0, newton = 0, remeshes = 0;
  bool initialized = false;

  /// Re-sizes the State's flexible variables to the model, keeping every other variable.
  void Resize(SimTK::State& s) {
    const int n = flex.getModel().num_coordinates();
    if (flex.getNumFlexCoordinates(s) == n && flex.getFlexQ(s).size() == n) return;
    const int ns = s.getNumSubsystems();
    std::vector<SimTK::Vector> q(ns), u(ns), z(ns);
    for (SimTK::SubsystemIndex i(0); i < ns; ++i) {
      q[i] = s.getQ(i);
      u[i] = s.getU(i);
      z[i] = s.getZ(i);
    }
    const double t = s.getTime();
    flex.setNumFlexCoordinates(s, n);
    system.realizeModel(s);  // re-allocates z (from the model's current state); resets y
    for (SimTK::SubsystemIndex i(0); i < ns; ++i) {
      if (i == flex.getMySubsystemIndex()) continue;
      s.updQ(i) = q[i];
      s.updU(i) = u[i];
      s.updZ(i) = z[i];
    }
    s.setTime(t);
    flex.setFlexQ(s, flex.getModel().q());
    flex.setFlexQDot(s, flex.getModel().v());
  }

  /// After the flexible model changed (replaced by a hook, or remeshed in place): the State's
  /// flexible variables re-sized, the couplings rebuilt and the integrator continued with the
  /// flexible history `qdd_f`, `ap_f` (global layout) and the rigid history it had — or, with
  /// `restart` (after a merge, whose remapped field the old history does not fit), started
  /// again from consistent accelerations: measured on the winch (ρ∞ = 1) the energy balance
  /// then holds to 5e-5 J across the merge, against a 4e-3 J error of the first step with the
  /// kept history.
  void Rebuild(const Eigen::VectorXd& qdd_f, const Eigen::VectorXd& ap_f, bool restart = false) {
    const int mf = dae.num_flex_multipliers(), ms = dae.num_simbody_multipliers(), mc = dae.num_coupling_equations();
    const int nr = dae.num_rigid_unknowns();
    const Eigen::VectorXd lam = ga->lambda();
    const Eigen::VectorXd qdd_r = ga->accelerations().tail(nr), ap_r = ga->pseudo_accelerations().tail(nr);
    SimTK::State s = dae.state();
    Resize(s);
    dae.Build(s);
    ga = std::make_unique<GeneralizedAlpha>(dae, opt.integrator);
    const Model& m = flex.getModel();
    Eigen::VectorXd qdd(dae.num_unknowns()), ap(dae.num_unknowns());
    qdd << m.GatherUnknowns(qdd_f), qdd_r;
    ap << m.GatherUnknowns(ap_f), ap_r;
    Eigen::VectorXd l = Eigen::VectorXd::Zero(dae.num_multipliers());
    if (dae.num_flex_multipliers() == mf) l.head(mf) = lam.head(mf);
    l.segment(dae.num_flex_multipliers(), ms) = lam.segment(mf, ms);
    if (dae.num_coupling_equations() == mc) l.tail(mc) = lam.tail(mc);
    if (restart)
      ga->Initialize(s.getTime());
    else
      ga->Reset(s.getTime(), qdd, ap, l);
    ++remeshes;
  }

  void Remesh(RemeshRequest& req) {
    std::shared_ptr<Model> next(std::move(req.new_model));
    if (!next->finalized()) next->Finalize();
    flex.replaceModel(next);
    Rebuild(req.new_qdd, req.new_a_pseudo);
  }

  /// The flexible history of the accepted state, global layout.
  TransferHistory History() const {
    const Model& m = flex.getModel();
    TransferHistory h;
    h.qdd = m.a();
    h.a_pseudo = Eigen::VectorXd::Zero(m.num_coordinates());
    m.ScatterUnknowns(ga->pseudo_accelerations().head(dae.num_flex_unknowns()), &h.a_pseudo);
    return h;
  }

  /// Splits and merges of the variable-length bodies after an accepted step.
  void UpdateVariableLengthBodies() {
    const int nv = flex.getNumVariableLengthBodies();
    if (nv == 0) return;
    TransferHistory h = History();
    bool changed = false, merged = false;
    const SimTK::State& s = dae.state();
    for (int i = 0; i < nv; ++i) {
      const FrameState f = flex.getExitFrame(s, i);
      const auto e = flex.updVariableLengthBody(i).Update(ga->time(), &h, &f);
      if (e) changed = true;
      if (e && e->kind == RemeshEvent::Kind::kMerge) merged = true;
    }
    if (changed) Rebuild(h.qdd, h.a_pseudo, merged);
  }
};

GeneralizedAlphaStepper::GeneralizedAlphaStepper(const SimTK::MultibodySystem& system, FlexibleBodySubsystem& flex,
                                                 const StepperOptions& options)
    : impl_(std::make_unique<Impl>(system, flex, options)) {
  options.Validate();
}

GeneralizedAlphaStepper::~GeneralizedAlphaStepper() = default;

void GeneralizedAlphaStepper::initialize(const SimTK::State& s0) {
  Impl& I = *impl_;
  SimTK::State s = s0;
  if (!I.flex.getModel().finalized()) I.flex.updModel().Finalize();
  I.system.realize(s, SimTK::Stage::Instance);
  I.Resize(s);
  I.flex.placeVariableLengthBodies(s);
  I.dae.Build(s);
  I.ga = std::make_unique<GeneralizedAlpha>(I.dae, I.opt.integrator);
  I.ga->Initialize(s.getTime());
  I.initialized = true;
}

StepReport GeneralizedAlphaStepper::stepTo(double t) {
  Impl& I = *impl_;
  if (!I.initialized) throw InvalidArgument("ale::bridge::GeneralizedAlphaStepper::stepTo: call initialize() first");
  ThrowIfNotFinite("ale::bridge::GeneralizedAlphaStepper::stepTo", "t", t);
  StepReport total;
  total.ok = true;
  total.h_used = I.opt.max_step;
  const double tol = 1e-12 * std::max(1.0, std::abs(t));
  while (I.ga->time() < t - tol) {
    const double remaining = t - I.ga->time();
    // Equal steps: never leave a sliver of a step at the end.
    const double n = std::ceil(remaining / I.opt.max_step - 1e-9);
    const StepReport r = I.ga->Step(remaining / std::max(1.0, n));
    total.substeps += r.substeps;
    total.newton_iterations += r.newton_iterations;
    total.rejections += r.rejections;
    total.h_used = std::min(total.h_used, r.h_used);
    I.steps += r.substeps;
    I.newton += r.newton_iterations;
    if (!r.ok) {
      total.ok = false;
      total.message = r.message;
      return total;
    }
    I.UpdateVariableLengthBodies();
    if (I.hook) {
      RemeshRequest req;
      req.t = I.ga->time();
      const Model& m = I.flex.getModel();
      req.model = &m;
      const int nf = I.dae.num_flex_unknowns();
      req.qdd = m.a();
      req.a_pseudo = Eigen::VectorXd::Zero(m.num_coordinates());
      m.ScatterUnknowns(I.ga->pseudo_accelerations().head(nf), &req.a_pseudo);
      I.hook(req);
      if (req.new_model) I.Remesh(req);
    }
  }
  return total;
}

const SimTK::State& GeneralizedAlphaStepper::getState() const { return impl_->dae.state(); }
double GeneralizedAlphaStepper::getTime() const { return impl_->ga ? impl_->ga->time() : 0.0; }
void GeneralizedAlphaStepper::setEventHook(EventHook hook) { impl_->hook = std::move(hook); }

double GeneralizedAlphaStepper::getCouplingPositionError() const {
  double p, s;
  impl_->dae.CouplingErrors(&p, &s);
  return p;
}
double GeneralizedAlphaStepper::getCouplingSlopeError() const {
  double p, s;
  impl_->dae.CouplingErrors(&p, &s);
  return s;
}
double GeneralizedAlphaStepper::getSimbodyConstraintError() const { return impl_->dae.SimbodyConstraintError(); }
Eigen::VectorXd GeneralizedAlphaStepper::getCouplingMultipliers() const {
  return impl_->ga->lambda().tail(impl_->dae.num_coupling_equations());
}
long GeneralizedAlphaStepper::getNumSteps() const { return impl_->steps; }
long GeneralizedAlphaStepper::getNumNewtonIterations() const { return impl_->newton; }
long GeneralizedAlphaStepper::getNumRemeshes() const { return impl_->remeshes; }
int GeneralizedAlphaStepper::getNumRigidUnknowns() const { return impl_->dae.num_rigid_unknowns(); }

}  // namespace ale::bridge
