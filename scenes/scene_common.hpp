// Shared set-up, sensors and run loops of the beam scenes.
#pragma once

#include <string>
#include <vector>

#include "ale/generalized_alpha.hpp"
#include "ale/model.hpp"
#include "ale/static_solver.hpp"
#include "scene.hpp"

namespace ale::scenes {

/// Parameters most scenes share (only those a scene lists are accepted by it).
ParamSpec ElementsParam(int def, int min = 1, int max = 2000);
ParamSpec QuadratureParam();
ParamSpec ElasticPathParam();
/// `locking` (none | decoupled; ElementOptions::locking), default `def`.
ParamSpec LockingParam(const std::string& def);
/// `linear_solver` with default `def` (the beam and moving-beam scenes: blocklu, measured fastest
/// in docs/benchmarks/work_precision.md; others: sparselu).
ParamSpec LinearSolverParam(const std::string& def = "sparselu");
ParamSpec DtParam(const std::string& def);
ParamSpec TEndParam(const std::string& def);
ParamSpec RhoInfParam(const std::string& def);
ParamSpec LoadStepsParam(int def);
ParamSpec AdaptiveParam();
/// Statics continuation: predictor order (1 = secant) and the tolerance factor of the increments
/// between output rows (StaticOptions::predictor_order, intermediate_loosening).
std::vector<ParamSpec> ContinuationParams(int predictor_order, const std::string& loosening);
ParamSpec OutputEveryParam(int def);
ParamSpec ReuseTangentParam(int def = 1);
/// `residual_tol`, `increment_tol`: Newton's tolerances (NewtonOptions; NewtonOptionsFrom reads
/// them where a scene has them).
std::vector<ParamSpec> NewtonTolParams(const char* residual_tol, const char* increment_tol);
/// `tangent`: standard | mixed (mixed-stress Newton, NewtonOptions::mixed_tangent).
ParamSpec TangentParam(const std::string& def);
/// `threads`: threads of the element loop (ale::Model::SetThreads; results identical for any count).
ParamSpec ThreadsParam();
ParamSpec RealParam(const std::string& name, const std::string& def, const std::string& unit, const std::string& meaning,
                    double min, double max, bool min_exclusive = false);
ParamSpec Vec3Param(const std::string& name, const std::string& def, const std::string& unit, const std::string& meaning);

/// Element and Newton options from the common parameters a scene has.
ElementOptions ElementOptionsFrom(const ParamSet& p);
NewtonOptions NewtonOptionsFrom(const ParamSet& p);
/// The `threads` parameter, or 1 for a scene that does not declare it.
int ThreadsFrom(const ParamSet& p);
/// The boundary-element policy parameters 'L_min', 'nominal', 'L_max' [m] of a variable-length
/// scene; throws ParameterError naming them unless L_min < nominal < L_max and L_max − nominal ≥
/// L_min (else a split is undone by a merge at once).
void CheckPolicyParams(double L_min, double nominal, double L_max);

/// Placement of a beam along +X with its width along Y and height along Z, root at the origin.
Placement BeamAlongX();

/// The beam sensors (notes: tip = centroid of the free-end face, h = h_end).
struct BeamSensors {
  int body = 0;
  double width = 0, height = 0;
  Vec3 axis0 = Vec3::UnitX(), d1_0 = Vec3::UnitY();  ///< reference tangent and section x-direction
  /// tip_x, tip_y, tip_z, tip_torsion at material coordinate h of the section's centroid.
  std::vector<double> Tip(const Model& m, double h) const;
  static std::vector<std::string> TipNames() { return {"tip_x", "tip_y", "tip_z", "tip_torsion"}; }
};

/// Rotation of a section about the beam's current tangent t = r,h/|r,h|, relative to the
/// reference, by swing–twist decomposition: the minimal rotation taking axis0 to t, followed
/// by a twist φ about t that brings the swung section direction onto the current one
/// (d1 = r,x made orthogonal to t). Radians in (−π, π].
double SectionTwist(const Mat3& F, const Vec3& axis0, const Vec3& d1_0);

/// Energy bookkeeping of a run: the damping work W_d = ∫ P_d dt (trapezoidal rule over the
/// accepted steps), updated by RunDynamics after every step.
struct EnergyLedger {
  double damping_work = 0.0;
  double last_power = 0.0;
};

/// Energies as sensor values: E_kin, E_strain, E_grav, E_total (= kinetic + strain + gravity
/// + potential of conservative loads), E_damp (work done by damping so far; E_total + E_damp
/// is conserved by the exact solution).
std::vector<double> EnergyValues(const Model& m, const EnergyLedger* ledger = nullptr);
inline std::vector<std::string> EnergyNames() { return {"E_kin", "E_strain", "E_grav", "E_total", "E_damp"}; }

/// Load stepping with recording: rows (lambda, sensors()) every `output_every` converged
/// increments and at λ = 1; throws std::runtime_error with the solver's message on failure.
/// Checkpoints (with full and modified Newton): after the converged increments at which
/// the recorder says one is due (checkpoint_every in units of the load factor λ) and when it
/// stops on an interrupt; on resume it continues the stepping from the checkpoint's.
StaticResult RunStatics(Model& m, const ParamSet& p, Recorder& rec, const std::function<std::vector<double>()>& sensors,
                        const std::vector<std::string>& names);

/// Number of steps of size ≈ dt to t_end (≥ 1); throws ParameterError naming dt and t_end when
/// it exceeds 1e9 (a run that could not finish, and a count that would overflow).
long StepCount(double t_end, double dt);

/// A scene's running values (maxima, reference values, ...) kept in checkpoints, by name.
using RunningValues = std::vector<std::pair<std::string, double*>>;

/// The `checkpoint_every` parameter of the resumable scenes [s of simulated time; 0: none].
ParamSpec CheckpointEveryParam();
/// The same for statics, in units of the load factor λ.
ParamSpec CheckpointEveryLoadParam();

/// Generalized-α run from t = 0 to t_end with recording every `output_every` steps. Writes a
/// checkpoint when the recorder says one is due and when it stops on an interrupt; resumes from
/// rec.resume_from() (the model built as for a fresh run; its state, the integrator's history,
/// the ledger and `values` come from the checkpoint).
void RunDynamics(Model& m, const ParamSet& p, Recorder& rec, const std::function<std::vector<double>()>& sensors,
                 const std::vector<std::string>& names, const std::function<void(double t)>& before_step = {},
                 EnergyLedger* ledger = nullptr, const RunningValues& values = {});

}  // namespace ale::scenes
