// Checkpoints of a scene run (issue 8, "nothing lost"): DIR/checkpoint.bin holds everything a
// run needs to continue as if it had never stopped — the scene and its resolved parameters, the
// step counter and time, the Model's global q, v, q̈, the generalized-α history (q̈, the
// pseudo-accelerations a, λ, the controller's next sub-step, and for modified Newton the iterate
// of the iteration matrix it keeps factorised), the moving-beam mesh (node layers)
// and a scene's own running values (energy ledger, maxima), plus the recorder's position
// (history.csv rows and bytes, counters, events, results).
//
// File format (little-endian, host doubles bit for bit):
//   "ALECKPT\0" | u32 version | u32 0x01020304 (byte-order check) | u64 payload bytes |
//   payload | u64 FNV-1a 64 of the payload
// Version 2 appends the kept tangent (GeneralizedAlpha::KeptTangent) to the generalized-α block;
// version 1 files are read as having none. Version 3 appends, after the running values, the
// Simbody-bridge block (ale::bridge::StepperCheckpoint: the Simbody State's q, u, z and plain
// discrete variables, the flexible model's state, every variable-length body's layers and events,
// the rigid unknowns, the couplings' attachment geometry, the coupled integrator's history) and
// the statics block (ale::StaticProgress: load factor, next increment, the secant predictor's
// previous state, multipliers); version 1 and 2 files are read as having neither. Version 4
// appends to the statics block the polynomial predictor's earlier states (StaticProgress::
// history_*); version 3 files are read as having none (a secant stepping). Version 4 also
// appends the back-off of modified Newton's kept matrix (KeptTangent::backoff_*) of the plug-in
// integrator and of the bridge stepper's; older files are read as having none. Version 5 appends
// to the statics block modified Newton's kept matrix (StaticProgress::tangent_*: solves made,
// the load factor and iterate it was assembled at); older files are read as keeping none. Version 5
// also appends, after the back-off, the contraction rate last measured with a kept matrix
// (KeptTangent::theta) of the plug-in integrator and of the bridge stepper's (older: 0).
// written to DIR/checkpoint.bin.tmp, fsync'ed, then renamed over DIR/checkpoint.bin, so a reader
// sees the previous checkpoint or the new one, never a torn file.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "ale/bridge/stepper_checkpoint.hpp"
#include "ale/static_solver.hpp"
#include "scene.hpp"

namespace ale {
class GeneralizedAlpha;
class Model;
}  // namespace ale

namespace ale::scenes {

/// A checkpoint file that cannot be used (missing, torn, wrong version, checksum mismatch).
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Checkpoint {
  static constexpr std::uint32_t kVersion = 5;

  // ---- the scene (filled by the scene) ----
  std::string scene;
  std::vector<std::pair<std::string, std::string>> parameters;  ///< ParamSet::resolved()
  long step = 0;     ///< steps of the scene's loop completed (the next one is step + 1)
  double t = 0.0;    ///< simulated time of the state
  Eigen::VectorXd q, v, a;  ///< Model global coordinates, velocities, accelerations
  // generalized-α history in unknown space (GeneralizedAlpha::Reset) and its step controller
  double ga_time = 0.0, ga_next_step = 0.0;
  Eigen::VectorXd ga_qdd, ga_pseudo, ga_lambda;
  /// Modified Newton's kept iteration matrix: solves made with it (−1: none), the end time and
  /// size of the sub-step it was formed for, and its iterate (GeneralizedAlpha::KeptTangent).
  long ga_tangent_uses = -1;
  double ga_tangent_t = 0.0, ga_tangent_h = 0.0;
  Eigen::VectorXd ga_tangent_q, ga_tangent_v, ga_tangent_qdd, ga_tangent_lambda;
  /// Its back-off across steps (KeptTangent::backoff_*; version 4, else 0 and 1).
  int ga_backoff_steps = 0, ga_backoff_length = 1;
  /// The contraction rate last measured with a kept matrix (KeptTangent::theta; version 5, else 0).
  double ga_theta = 0.0;
  std::vector<double> layers;  ///< moving beams: material coordinates of the node layers
  /// A scene's own running values (damping work, maxima, ...), by name.
  std::vector<std::pair<std::string, double>> values;
  /// Simbody-bridge scenes: the coupled stepper's state and history (then q, v, a and the ga_*
  /// fields above are unused).
  bool has_stepper = false;
  bridge::StepperCheckpoint stepper;
  /// Statics: the load stepping's progress after the increment that reached t = λ (q holds the
  /// Model's coordinates there).
  bool has_statics = false;
  StaticProgress statics;

  // ---- the recorder (filled by the recorder) ----
  std::vector<std::string> columns;
  long rows = 0;               ///< history.csv data rows written
  long history_bytes = 0;      ///< size of history.csv after them (header included)
  std::vector<double> last_row;
  long steps = 0, newton_iterations = 0;
  double wall_time_s = 0.0;
  double next_checkpoint_t = 0.0;  ///< simulated time at which the next periodic one is due
  std::vector<Event> events;
  struct Result {
    std::string key;
    bool is_text = false;
    double number = 0.0;
    std::string text;
  };
  std::vector<Result> results;

  /// The running value `name` (throws CheckpointError if the checkpoint has none).
  double value(const std::string& name) const;
};

/// Serialises `c` to `path` atomically (path + ".tmp", fsync, rename). Throws std::runtime_error.
void WriteCheckpoint(const std::string& path, const Checkpoint& c);
/// Reads and verifies (magic, version, byte order, size, checksum). Throws CheckpointError.
Checkpoint ReadCheckpoint(const std::string& path);

/// The file name of the checkpoint inside a run directory.
inline const char* CheckpointFileName() { return "checkpoint.bin"; }

/// Fills the state part of `c` (step, t, Model q/v/a, the integrator's history).
void CaptureState(const Model& m, const GeneralizedAlpha& ga, long step, Checkpoint* c);
/// Puts a checkpointed state back: the Model's q, v, a, then GeneralizedAlpha::Reset with the
/// stored history and the controller's next sub-step. The model must have been built as at the
/// checkpoint (same coordinates and unknowns); throws CheckpointError naming what differs.
void RestoreState(const Checkpoint& c, Model* m, GeneralizedAlpha* ga);

}  // namespace ale::scenes
