#include "ale/bridge/generalized_alpha_stepper.hpp"

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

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

namespace {

Eigen::VectorXd ToEigen(const SimTK::Vector& v) {
  Eigen::VectorXd e(v.size());
  for (int i = 0; i < v.size(); ++i) e[i] = v[i];
  return e;
}

SimTK::Vector ToSimTK(const Eigen::VectorXd& e) {
  SimTK::Vector v(static_cast<int>(e.size()));
  for (int i = 0; i < v.size(); ++i) v[i] = e[i];
  return v;
}

using Discrete = StepperCheckpoint::Discrete;

/// The value of a discrete variable of a plain type; false for other types.
bool ReadDiscrete(const SimTK::AbstractValue& v, Discrete::Type* type, double* value) {
  if (SimTK::Value<int>::isA(v)) {
    *type = Discrete::Type::kInt;
    *value = SimTK::Value<int>::downcast(v).get();
  } else if (SimTK::Value<bool>::isA(v)) {
    *type = Discrete::Type::kBool;
    *value = SimTK::Value<bool>::downcast(v).get() ? 1.0 : 0.0;
  } else if (SimTK::Value<double>::isA(v)) {
    *type = Discrete::Type::kReal;
    *value = SimTK::Value<double>::downcast(v).get();
  } else {
    return false;
  }
  return true;
}

/// Sets the discrete variables of `c` that differ in `s` (a write invalidates the variable's
/// stage, so equal ones are left alone). Before Model stage is realized the variables allocated
/// there do not exist yet: `all` = false skips them.
void WriteDiscrete(const std::vector<Discrete>& c, bool all, SimTK::State* s) {
  const char* where = "ale::bridge::GeneralizedAlphaStepper::restore";
  for (const Discrete& d : c) {
    const SimTK::DiscreteVarKey key(SimTK::SubsystemIndex(d.subsystem), SimTK::DiscreteVariableIndex(d.index));
    const bool exists = d.subsystem >= 0 && d.subsystem < s->getNumSubsystems() && d.index >= 0 && s->hasDiscreteVar(key);
    if (!exists && !all) continue;
    if (!exists)
      throw InvalidArgument(std::string(where) + ": the checkpoint's discrete variable " + std::to_string(d.index) +
                            " of subsystem " + std::to_string(d.subsystem) + " does not exist in this system's State");
    Discrete::Type type;
    double now;
    if (!ReadDiscrete(s->getDiscreteVariable(key.first, key.second), &type, &now) || type != d.type)
      throw InvalidArgument(std::string(where) + ": the checkpoint's discrete variable " + std::to_string(d.index) +
                            " of subsystem " + std::to_string(d.subsystem) + " has another type in this system's State");
    if (std::memcmp(&now, &d.value, sizeof now) == 0) continue;
    SimTK::AbstractValue& v = s->updDiscreteVariable(key.first, key.second);
    if (type == Discrete::Type::kInt)
      SimTK::Value<int>::updDowncast(v).upd() = static_cast<int>(d.value);
    else if (type == Discrete::Type::kBool)
      SimTK::Value<bool>::updDowncast(v).upd() = d.value != 0.0;
    else
      SimTK::Value<double>::updDowncast(v).upd() = d.value;
  }
}

void RequireSize(const char* what, long got, long want) {
  if (got != want)
    throw InvalidArgument(std::string("ale::bridge::GeneralizedAlphaStepper::restore: the checkpoint has ") +
                          std::to_string(got) + " " + what + ", this system " + std::to_string(want) +
                          " (a system built otherwise than the one that wrote it?)");
}

}  // namespace

StepperCheckpoint GeneralizedAlphaStepper::getCheckpoint() const {
  const Impl& I = *impl_;
  if (!I.initialized)
    throw InvalidArgument("ale::bridge::GeneralizedAlphaStepper::getCheckpoint: call initialize() or restore() first");
  StepperCheckpoint c;
  const SimTK::State& s = I.dae.state();
  c.t = I.ga->time();
  c.q = ToEigen(s.getQ());
  c.u = ToEigen(s.getU());
  c.z = ToEigen(s.getZ());
  for (SimTK::SubsystemIndex i(0); i < s.getNumSubsystems(); ++i)
    for (SimTK::DiscreteVariableIndex j(0); s.hasDiscreteVar(SimTK::DiscreteVarKey(i, j)); ++j) {
      Discrete d;
      d.subsystem = i;
      d.index = j;
      if (ReadDiscrete(s.getDiscreteVariable(i, j), &d.type, &d.value)) c.discrete.push_back(d);
    }
  const Model& m = I.flex.getModel();
  c.flex_q = m.q();
  c.flex_v = m.v();
  c.flex_a = m.a();
  for (int i = 0; i < I.flex.getNumVariableLengthBodies(); ++i) {
    const VariableLengthBody& b = I.flex.getVariableLengthBody(i);
    c.variable_length.push_back({b.layers(), b.events()});
  }
  I.dae.GetRigid(&c.rigid_x, &c.rigid_u, &c.rigid_a);
  c.coupling_geometry = I.dae.CouplingGeometry();
  c.qdd = I.ga->accelerations();
  c.a_pseudo = I.ga->pseudo_accelerations();
  c.lambda = I.ga->lambda();
  c.next_step = I.ga->next_step_size();
  c.tangent = I.ga->kept_tangent();
  c.steps = I.steps;
  c.newton_iterations = I.newton;
  c.remeshes = I.remeshes;
  return c;
}

void GeneralizedAlphaStepper::restore(const SimTK::State& s0, const StepperCheckpoint& c) {
  Impl& I = *impl_;
  ThrowIfNotFinite("ale::bridge::GeneralizedAlphaStepper::restore", "t", c.t);
  Model& m = I.flex.updModel();
  if (!m.finalized()) m.Finalize();
  // The mesh first: the State's flexible variables are sized from it.
  RequireSize("variable-length bodies", static_cast<long>(c.variable_length.size()), I.flex.getNumVariableLengthBodies());
  for (int i = 0; i < I.flex.getNumVariableLengthBodies(); ++i)
    I.flex.restoreVariableLengthBody(i, c.variable_length[i].layers, c.variable_length[i].events);
  RequireSize("flexible coordinates", static_cast<long>(c.flex_q.size()), m.num_coordinates());
  RequireSize("flexible rates", static_cast<long>(c.flex_v.size()), m.num_coordinates());
  RequireSize("flexible accelerations", static_cast<long>(c.flex_a.size()), m.num_coordinates());
  m.upd_q() = c.flex_q;
  m.upd_v() = c.flex_v;
  m.upd_a() = c.flex_a;

  // The State: discrete variables (the flexible coordinate count among them: Model stage), then
  // Model stage realized (it allocates z and resets y), the variables of later stages again in
  // case the realization re-allocated them, then time and y.
  SimTK::State s = s0;
  WriteDiscrete(c.discrete, false, &s);
  I.system.realizeModel(s);
  WriteDiscrete(c.discrete, true, &s);
  if (s.getSystemStage() < SimTK::Stage::Model) I.system.realizeModel(s);
  RequireSize("flexible coordinates in the State", I.flex.getNumFlexCoordinates(s), m.num_coordinates());
  RequireSize("generalized coordinates q", static_cast<long>(c.q.size()), s.getNQ());
  RequireSize("generalized speeds u", static_cast<long>(c.u.size()), s.getNU());
  RequireSize("auxiliary variables z", static_cast<long>(c.z.size()), s.getNZ());
  s.setTime(c.t);
  s.updQ() = ToSimTK(c.q);
  s.updU() = ToSimTK(c.u);
  s.updZ() = ToSimTK(c.z);

  // The couplings as they were resolved (not at today's poses), the rigid unknowns as accepted.
  I.dae.Build(s);
  I.dae.SetCouplingGeometry(c.coupling_geometry);
  I.dae.SetRigidHistory(c.rigid_x, c.rigid_u, c.rigid_a);
  m.upd_q() = c.flex_q;
  m.upd_v() = c.flex_v;
  m.upd_a() = c.flex_a;
  I.ga = std::make_unique<GeneralizedAlpha>(I.dae, I.opt.integrator);
  I.ga->Reset(c.t, c.qdd, c.a_pseudo, c.lambda);
  I.ga->set_next_step_size(c.next_step);
  if (c.tangent.uses >= 0) {
    const SimTK::State accepted = I.dae.state();
    I.ga->RestoreTangent(c.tangent);  // false: singular there; the next step factorises afresh
    I.dae.SetAcceptedState(accepted);  // RestoreTangent ends with SetState at the accepted unknowns
  } else {
    I.ga->RestoreTangent(c.tangent);  // no matrix: restores the back-off only
  }
  I.steps = c.steps;
  I.newton = c.newton_iterations;
  I.remeshes = c.remeshes;
  I.initialized = true;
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
