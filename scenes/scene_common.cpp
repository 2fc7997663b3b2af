#include <Eigen/Dense>

#include "scene_common.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "ale/linear_solver.hpp"
#include "checkpoint.hpp"
#include "run_output.hpp"

namespace ale::scenes {

ParamSpec RealParam(const std::string& name, const std::string& def, const std::string& unit, const std::string& meaning,
                    double min, double max, bool min_exclusive) {
  ParamSpec s;
  s.name = name;
  s.type = ParamSpec::Type::kReal;
  s.default_value = def;
  s.unit = unit;
  s.meaning = meaning;
  s.min = min;
  s.max = max;
  s.min_exclusive = min_exclusive;
  return s;
}

ParamSpec Vec3Param(const std::string& name, const std::string& def, const std::string& unit, const std::string& meaning) {
  ParamSpec s = RealParam(name, def, unit, meaning, -1e300, 1e300);
  s.type = ParamSpec::Type::kVec3;
  return s;
}

static ParamSpec IntParam(const std::string& name, int def, const std::string& meaning, int min, int max) {
  ParamSpec s = RealParam(name, std::to_string(def), "-", meaning, min, max);
  s.type = ParamSpec::Type::kInt;
  return s;
}

static ParamSpec ChoiceParam(const std::string& name, const std::string& def, const std::string& meaning,
                             std::vector<std::string> choices) {
  ParamSpec s;
  s.name = name;
  s.type = ParamSpec::Type::kChoice;
  s.default_value = def;
  s.unit = "-";
  s.meaning = meaning;
  s.choices = std::move(choices);
  return s;
}

ParamSpec ElementsParam(int def, int min, int max) {
  return IntParam("elements", def, "number of ALE–ANCF solid elements along the beam", min, max);
}
ParamSpec QuadratureParam() {
  return IntParam("quadrature", 4,
                  "Gauss points per direction for the elastic force and tangent (7 integrates exactly)", 2, 7);
}
ParamSpec ElasticPathParam() {
  return ChoiceParam("elastic_path", "invariant",
                     "elastic force of fixed-length elements: pre-integrated invariant tensors (exact, fastest) or Gauss "
                     "quadrature with `quadrature` points (elements whose length varies always use quadrature)",
                     {"quadrature", "invariant"});
}
ParamSpec LockingParam(const std::string& def) {
  return ChoiceParam("locking", def,
                     "locking remedy of the solid element in bending: none (the paper's isotropic element; with one "
                     "element through a thin section and nu > 0 it is too stiff in bending) or decoupled (the axial "
                     "normal strain without Poisson coupling: E*A and E*I of beam theory; the same as none at nu = 0; "
                     "docs/locking.md)",
                     {"none", "decoupled"});
}
ParamSpec LinearSolverParam(const std::string& def) {
  return ChoiceParam("linear_solver", def,
                     "sparse direct solver of the Newton iterations (auto: CHOLMOD Cholesky for symmetric systems "
                     "without constraints, else Eigen SparseLU; blocklu: block-tridiagonal LU over the node layers, "
                     "SparseLU where it does not apply)",
                     {"auto", "umfpack", "klu", "sparselu", "cholmod", "blocklu"});
}
ParamSpec DtParam(const std::string& def) {
  return RealParam("dt", def, "s", "time step of the generalized-α method", 0.0, 10.0, true);
}
ParamSpec TEndParam(const std::string& def) { return RealParam("t_end", def, "s", "end time", 0.0, 1e6, true); }
ParamSpec RhoInfParam(const std::string& def) {
  return RealParam("rho_inf", def, "-", "spectral radius at infinite frequency of generalized-α (1: no dissipation)",
                   0.0, 1.0);
}
ParamSpec LoadStepsParam(int def) {
  return IntParam("load_steps", def, "load increments from lambda = 0 to 1 (initial count when adaptive)", 1, 10000000);
}
ParamSpec AdaptiveParam() {
  ParamSpec s = ChoiceParam("adaptive", "false", "automatic load increments (grow when Newton converges easily, cut on failure)", {});
  s.type = ParamSpec::Type::kBool;
  return s;
}
std::vector<ParamSpec> ContinuationParams(int predictor_order, const std::string& loosening) {
  return {IntParam("predictor_order", predictor_order,
                   "predictor of a load increment: 1 extrapolates the last increment (secant), 2-4 a polynomial through "
                   "that many + 1 converged states",
                   1, 4),
          RealParam("intermediate_loosening", loosening, "-",
                    "the increments between history rows stop at Newton tolerances times this (1: every increment "
                    "fully converged); the rows and the end are converged fully",
                    1.0, 1e6)};
}
ParamSpec OutputEveryParam(int def) {
  return IntParam("output_every", def, "write a history row every this many steps (and at the end)", 1, 100000000);
}
ParamSpec CheckpointEveryParam() {
  return RealParam("checkpoint_every", "0", "s",
                   "write DIR/checkpoint.bin every this much simulated time (ale_scene resume DIR continues from the "
                   "last one); 0: only when interrupted",
                   0.0, 1e6);
}
ParamSpec CheckpointEveryLoadParam() {
  return RealParam("checkpoint_every", "0", "-",
                   "write DIR/checkpoint.bin after the load increment that reaches each multiple of this load factor "
                   "lambda (0.25: at lambda = 0.25, 0.5, 0.75; ale_scene resume DIR continues from the last one); 0: "
                   "only when interrupted",
                   0.0, 1.0);
}
std::vector<ParamSpec> NewtonTolParams(const char* residual_tol, const char* increment_tol) {
  return {RealParam("residual_tol", residual_tol, "-",
                    "Newton converges when the residual is below this fraction of the system's force scale (or its "
                    "Jacobi-scaled form below it times 1 + |q|) and the increment test passes",
                    1e-16, 1e-2, true),
          RealParam("increment_tol", increment_tol, "-",
                    "... and the increment, max |dq| / (1 + max |q|), is below this (with a kept matrix: the error it "
                    "leaves, estimated from the contraction rate theta as theta / (1 - theta) times the increment)",
                    1e-16, 1e-2, true)};
}

ParamSpec ReuseTangentParam(int def) {
  return IntParam("reuse_tangent", def,
                  "Newton solves per factorised tangent (1 = full Newton; dynamics keep the factorisation across "
                  "steps of one size, renewed when the residual does not halve)",
                  1, 100);
}
ParamSpec TangentParam(const std::string& def) {
  return ChoiceParam("tangent", def,
                     "Newton tangent: standard, or mixed (geometric stiffness from the stress of the linearised "
                     "strain, Magisano et al. 2017: same solution, fewer iterations in large rotation)",
                     {"standard", "mixed"});
}

ParamSpec ThreadsParam() {
  return IntParam("threads", 1,
                  "threads evaluating and assembling the elements (OpenMP; the results are the same for any count)", 1,
                  64);
}

void CheckPolicyParams(double L_min, double nominal, double L_max) {
  if (L_min >= nominal || nominal >= L_max || L_max - nominal < L_min)
    throw ParameterError("parameters 'L_min', 'nominal', 'L_max' = " + FormatReal(L_min) + ", " + FormatReal(nominal) +
                         ", " + FormatReal(L_max) +
                         " must satisfy L_min < nominal < L_max and L_max - nominal >= L_min (else a split is "
                         "undone by a merge at once) [m]");
}

int ThreadsFrom(const ParamSet& p) {
  for (const auto& [name, value] : p.resolved())
    if (name == "threads") return p.integer("threads");
  return 1;
}

ElementOptions ElementOptionsFrom(const ParamSet& p) {
  ElementOptions o;
  o.quadrature = p.integer("quadrature");
  o.elastic_path = p.choice("elastic_path") == "invariant" ? ElasticPath::kInvariant : ElasticPath::kQuadrature;
  for (const auto& [name, value] : p.resolved())
    if (name == "locking") o.locking = p.choice("locking") == "decoupled" ? Locking::kDecoupled : Locking::kNone;
  return o;
}

NewtonOptions NewtonOptionsFrom(const ParamSet& p) {
  NewtonOptions o;
  o.linear_solver = ParseLinearSolverKind(p.choice("linear_solver"));
  o.reuse_tangent = p.integer("reuse_tangent");
  for (const auto& [name, value] : p.resolved()) {
    if (name == "tangent") o.mixed_tangent = p.choice("tangent") == "mixed";
    if (name == "residual_tol") o.residual_tol = p.real("residual_tol");
    if (name == "increment_tol") o.increment_tol = p.real("increment_tol");
  }
  return o;
}

Placement BeamAlongX() {
  Placement pl;
  pl.R.col(0) = Vec3::UnitY();  // local x (width)
  pl.R.col(1) = Vec3::UnitZ();  // local y (height)
  pl.R.col(2) = Vec3::UnitX();  // local h (axis)
  return pl;
}

double SectionTwist(const Mat3& F, const Vec3& axis0, const Vec3& d1_0) {
  const Vec3 t = F.col(2).normalized();
  Vec3 d1 = F.col(0) - F.col(0).dot(t) * t;
  d1.normalize();
  const Vec3 k = axis0.cross(t);
  const double s = k.norm(), c = axis0.dot(t);
  Vec3 swung;
  if (s < 1e-12) {
    swung = c > 0 ? d1_0 : Vec3(-d1_0);  // swing by π about an axis ⟂ d1_0 and axis0
  } else {
    const Vec3 u = k / s;
    swung = d1_0 * c + u.cross(d1_0) * s + u * u.dot(d1_0) * (1.0 - c);
  }
  return std::atan2(swung.cross(d1).dot(t), swung.dot(d1));
}

std::vector<double> BeamSensors::Tip(const Model& m, double h) const {
  const Vec3 X(0.5 * width, 0.5 * height, h);
  Vec3 r;
  Mat3 F;
  m.Interpolate(body, X, m.q(), false, &r, &F);  // position and gradient from one shape evaluation
  return {r.x(), r.y(), r.z(), SectionTwist(F, axis0, d1_0)};
}

std::vector<double> EnergyValues(const Model& m, const EnergyLedger* ledger) {
  const Energies e = m.CalcEnergies();
  return {e.kinetic, e.strain, e.gravity, e.total(), ledger ? ledger->damping_work : 0.0};
}

static std::vector<double> Row(double x, const std::vector<double>& s) {
  std::vector<double> r{x};
  r.insert(r.end(), s.begin(), s.end());
  return r;
}

StaticResult RunStatics(Model& m, const ParamSet& p, Recorder& rec, const std::function<std::vector<double>()>& sensors,
                        const std::vector<std::string>& names) {
  std::vector<std::string> cols{"lambda"};
  cols.insert(cols.end(), names.begin(), names.end());
  rec.SetColumns(cols);
  StaticOptions so;
  so.load_steps = p.integer("load_steps");
  so.adaptive = p.boolean("adaptive");
  so.newton = NewtonOptionsFrom(p);
  so.predictor_order = p.integer("predictor_order");
  so.intermediate_loosening = p.real("intermediate_loosening");
  so.station_every = p.integer("output_every");  // the rows are converged fully
  m.SetThreads(ThreadsFrom(p));
  // Checkpoints after converged increments (checkpoint_every in units of λ); with modified
  // Newton the factorisation kept across increments is part of them (where it was assembled).
  const Checkpoint* resume = rec.resume_from();
  const int every = p.integer("output_every");
  int count = 0;
  double last_row = 0.0;
  if (resume) {
    if (!resume->has_statics)
      throw CheckpointError("checkpoint of scene '" + resume->scene + "' holds no load stepping (written by another version?)");
    if (resume->q.size() != m.num_coordinates())
      throw CheckpointError("checkpoint of scene '" + resume->scene + "' does not fit the model rebuilt from its parameters: " +
                            std::to_string(resume->q.size()) + " coordinates in the checkpoint, " +
                            std::to_string(m.num_coordinates()) + " in the model");
    m.upd_q() = resume->q;
    m.SetLoadFactor(resume->statics.lambda);
    count = resume->statics.steps;
    last_row = resume->value("last_row_lambda");
    so.resume = &resume->statics;
  } else {
    m.SetLoadFactor(0.0);
    rec.Row(Row(0.0, sensors()));
    if (rec.WantsFrame(0.0)) rec.Frame(0.0, FrameSource::AllBodies(m));
  }
  so.on_step = [&](double lambda, int iters) {
    (void)iters;
    rec.AddSteps(1);
    if (++count % every == 0 || lambda >= 1.0) {
      rec.Row(Row(lambda, sensors()));
      last_row = lambda;
    }
    if (rec.WantsFrame(lambda)) rec.Frame(lambda, FrameSource::AllBodies(m));  // λ plays the time
    std::ostringstream os;
    os << "lambda " << lambda;
    rec.Progress(lambda, os.str());
  };
  StaticProgress last;
  bool have_last = false;
  const auto checkpoint = [&](const StaticProgress& pr) {
    Checkpoint c;
    c.step = pr.steps;
    c.t = pr.lambda;  // λ plays the time
    c.q = m.q();
    c.has_statics = true;
    c.statics = pr;
    c.values = {{"last_row_lambda", last_row}};
    rec.SaveCheckpoint(c);
  };
  so.on_progress = [&](const StaticProgress& pr) {
    last = pr;
    have_last = true;
    if (pr.lambda < 1.0 && rec.CheckpointDue(pr.lambda)) checkpoint(pr);
  };
  so.stop_requested = [&] { return rec.StopRequested(); };
  StaticResult r = SolveStatic(m, so);
  // An interrupted stepping leaves a checkpoint at its last converged increment (before the
  // summary's counters take this run's Newton iterations: the resumed run adds them all).
  if (!r.converged && rec.StopRequested() && have_last) checkpoint(last);
  rec.AddNewtonIterations(r.newton_iterations);
  if (r.cuts > 0) rec.SetResult("load_step_cuts", r.cuts);
  if (!r.converged) {
    if (last_row < r.lambda) rec.Row(Row(r.lambda, sensors()));
    if (rec.StopRequested()) return r;
    throw std::runtime_error(r.message);
  }
  return r;
}


long StepCount(double t_end, double dt) {
  const double n = t_end / dt;
  if (!(n <= 1e9)) {
    throw ParameterError("parameters 't_end' = " + FormatReal(t_end) + ", 'dt' = " + FormatReal(dt) + " ask for " +
                         FormatReal(std::round(n)) + " steps (at most 1e9): increase dt or shorten t_end [s]");
  }
  return std::max(1L, std::lround(n));
}

void RunDynamics(Model& m, const ParamSet& p, Recorder& rec, const std::function<std::vector<double>()>& sensors,
                 const std::vector<std::string>& names, const std::function<void(double t)>& before_step,
                 EnergyLedger* ledger, const RunningValues& values) {
  std::vector<std::string> cols{"t"};
  cols.insert(cols.end(), names.begin(), names.end());
  rec.SetColumns(cols);
  GeneralizedAlphaOptions go;
  go.rho_inf = p.real("rho_inf");
  go.newton = NewtonOptionsFrom(p);
  m.SetThreads(ThreadsFrom(p));
  GeneralizedAlpha ga(m, go);
  m.SetLoadFactor(1.0);
  RunningValues kept = values;
  if (ledger) kept.insert(kept.end(), {{"damping_work", &ledger->damping_work}, {"damping_power", &ledger->last_power}});
  const Checkpoint* resume = rec.resume_from();
  if (resume) {
    RestoreState(*resume, &m, &ga);
    for (auto& [name, x] : kept) *x = resume->value(name);
  } else {
    ga.Initialize(0.0);
    if (ledger) {
      ledger->damping_work = 0.0;
      ledger->last_power = m.CalcDampingPower();
    }
    rec.Row(Row(0.0, sensors()));
    if (rec.WantsFrame(0.0)) rec.Frame(0.0, FrameSource::AllBodies(m));
  }
  const auto checkpoint = [&](long step) {
    Checkpoint c;
    CaptureState(m, ga, step, &c);
    for (const auto& [name, x] : kept) c.values.emplace_back(name, *x);
    rec.SaveCheckpoint(c);
  };
  const double dt = p.real("dt"), t_end = p.real("t_end");
  const long nsteps = StepCount(t_end, dt);
  const int every = p.integer("output_every");
  for (long k = resume ? resume->step + 1 : 1; k <= nsteps; ++k) {
    if (rec.StopRequested()) {
      checkpoint(k - 1);
      return;
    }
    const double t_target = t_end * static_cast<double>(k) / nsteps;
    if (before_step) before_step(ga.time());
    const double t_before = ga.time();
    const StepReport sr = ga.Step(t_target - ga.time());
    if (ledger && sr.ok) {
      const double P = m.CalcDampingPower();
      ledger->damping_work += 0.5 * (P + ledger->last_power) * (ga.time() - t_before);
      ledger->last_power = P;
    }
    rec.AddSteps(sr.substeps);
    rec.AddNewtonIterations(sr.newton_iterations);
    if (sr.rejections > 0) {
      Event e;
      e.t = ga.time();
      e.kind = "step_cut";
      e.detail = std::to_string(sr.rejections) + " rejected sub-steps, smallest h = " + std::to_string(sr.h_used);
      rec.AddEvent(e);
    }
    if (!sr.ok) {
      rec.Row(Row(ga.time(), sensors()));
      throw std::runtime_error(sr.message);
    }
    if (k % every == 0 || k == nsteps) rec.Row(Row(ga.time(), sensors()));
    if (rec.WantsFrame(ga.time())) rec.Frame(ga.time(), FrameSource::AllBodies(m));
    rec.Progress(ga.time() / t_end, "t = " + std::to_string(ga.time()));
    if (rec.CheckpointDue(ga.time())) checkpoint(k);
  }
}

}  // namespace ale::scenes
