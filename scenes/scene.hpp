// Scenes for the `ale_scene` runner: each scene declares its parameters (name, default, unit,
// meaning, admissible range) and runs itself, reporting sensor rows and events to a Recorder.
// The command line, parameter names, summary.json and history.csv columns are a public
// contract: extend, never rename or drop.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ale/render/camera.hpp"
#include "ale/render/snapshot.hpp"

namespace ale {
class Model;
struct Placement;
}  // namespace ale

namespace ale::scenes {

struct Checkpoint;

struct ParamSpec {
  enum class Type { kReal, kInt, kVec3, kChoice, kBool };
  std::string name;
  Type type = Type::kReal;
  std::string default_value;  ///< as the user would type it ("1e-3", "0,0,-9.81", "static")
  std::string unit;           ///< SI unit, "-" if none
  std::string meaning;
  double min = -1e300, max = 1e300;  ///< admissible range of reals/ints (each vec3 component)
  bool min_exclusive = false, max_exclusive = false;
  std::vector<std::string> choices;  ///< for kChoice
};

/// Thrown for a bad parameter: the runner prints it and exits with status 2.
class ParameterError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Resolved parameter values (defaults overridden by --set), validated against the specs.
class ParamSet {
 public:
  ParamSet() = default;
  /// Validates and resolves; throws ParameterError naming the parameter and the value.
  ParamSet(const std::vector<ParamSpec>& specs, const std::map<std::string, std::string>& overrides);
  double real(const std::string& name) const;
  int integer(const std::string& name) const;
  Eigen::Vector3d vec3(const std::string& name) const;
  const std::string& choice(const std::string& name) const;
  bool boolean(const std::string& name) const;
  bool was_set(const std::string& name) const;  ///< given on the command line
  /// Every parameter as resolved, in spec order (name, canonical text).
  const std::vector<std::pair<std::string, std::string>>& resolved() const { return resolved_; }

 private:
  const std::string& raw(const std::string& name) const;
  std::vector<ParamSpec> specs_;
  std::map<std::string, std::string> values_;
  std::map<std::string, bool> set_;
  std::vector<std::pair<std::string, std::string>> resolved_;
};

struct Event {
  double t = 0.0;
  std::string kind;     ///< e.g. "insert", "remove", "step_cut", "failure"
  int n_elements = -1;  ///< element count after the event, −1 if not applicable
  std::string detail;
};

/// What a scene shows in a frame: flexible bodies of a model (the runner samples them) and
/// rigid primitives at their poses (hub, ground; a Simbody-bridge scene fills them from its
/// decorative geometry), plus a point the `follow` camera tracks. Pointers only: valid during
/// the Recorder::Frame call.
struct FrameSource {
  struct Flexible {
    const Model* model = nullptr;
    int body = 0;
    /// Undeformed placement displacements are measured from; null: the body's mesh placement.
    const Placement* reference = nullptr;
  };
  std::vector<Flexible> flexible;
  std::vector<render::RigidPrimitive> rigid;
  bool has_focus = false;
  Eigen::Vector3d focus = Eigen::Vector3d::Zero();
  /// Every body of `m`, each measured from its own mesh placement.
  static FrameSource AllBodies(const Model& m);
};

/// Collects what a scene reports; the runner turns it into history.csv and summary.json.
class Recorder {
 public:
  virtual ~Recorder() = default;
  /// First column name ("t" or "lambda") and the sensor names, once, before the first row.
  virtual void SetColumns(const std::vector<std::string>& names) = 0;
  /// One row of values in column order (written and flushed at once).
  virtual void Row(const std::vector<double>& values) = 0;
  virtual void AddEvent(const Event& e) = 0;
  /// Progress in [0, 1] with a short text (shown on a terminal only).
  virtual void Progress(double fraction, const std::string& text) = 0;
  /// Counters reported in the summary.
  virtual void AddSteps(long n) = 0;
  virtual void AddNewtonIterations(long n) = 0;
  /// Extra scalar results for the summary (e.g. reference values, errors).
  virtual void SetResult(const std::string& key, double value) = 0;
  virtual void SetResultText(const std::string& key, const std::string& value) = 0;
  /// True once an interrupt was requested: the scene should stop at the next step.
  virtual bool StopRequested() const { return false; }
  /// Frames (rendering, ParaView output): true when a frame of the state at simulated time t
  /// (load factor λ for statics) is due. Scenes ask after each accepted step and, if true, call
  /// Frame with what to show. Default: never, so a run without --render does no such work.
  virtual bool WantsFrame(double t) const {
    (void)t;
    return false;
  }
  virtual void Frame(double t, const FrameSource& source) { (void)t, (void)source; }
  /// Checkpoints (checkpoint.hpp). A resumable scene asks after each accepted step whether a
  /// periodic checkpoint is due at time t and, if so, calls SaveCheckpoint with its state; it
  /// also saves one when it stops on StopRequested(). The recorder adds its own part (scene
  /// name, parameters, rows, counters, events, results) and writes the file. Default: never.
  virtual bool CheckpointDue(double t) const {
    (void)t;
    return false;
  }
  virtual void SaveCheckpoint(Checkpoint& c) { (void)c; }
  /// The checkpoint this run continues from (`ale_scene resume`), null for a fresh run: the
  /// scene rebuilds its model as the checkpoint says, restores its state and continues at step
  /// c.step + 1 without writing the rows it wrote before.
  virtual const Checkpoint* resume_from() const { return nullptr; }
};

/// How a scene is best looked at (`run --render` uses it for every option not given): a view
/// that shows its motion, the floor's orientation, a deformation scale and the colour field.
struct ViewDefaults {
  render::CameraSpec::Preset camera = render::CameraSpec::Preset::kFit;
  render::Vec3f direction{-0.3f, 0.7f, -0.65f};  ///< view direction (from the eye toward the scene)
  render::Vec3f up{0, 0, 1};                     ///< camera up
  render::Vec3f vertical{0, 0, 1};               ///< floor normal, pointing up (against gravity)
  double warp = 1;                               ///< displacement scale (--warp)
  std::string field = "von_mises";               ///< colour field (--field)
  /// Side view of a beam along +X bending along Z, from −Y and a little above.
  static ViewDefaults SideOfBeamAlongX(double warp = 1) {
    ViewDefaults v;
    v.direction = {0.25f, 1.0f, -0.3f};
    v.warp = warp;
    return v;
  }
  /// Gravity along −`vertical`: the camera's up and the floor's normal, looking along `direction`.
  static ViewDefaults Upright(const render::Vec3f& vertical, const render::Vec3f& direction) {
    ViewDefaults v;
    v.direction = direction;
    v.up = v.vertical = vertical;
    return v;
  }
  /// Each frame fitted anew (a load sequence whose shapes differ in size).
  static ViewDefaults Refit() {
    ViewDefaults v;
    v.camera = render::CameraSpec::Preset::kRefit;
    return v;
  }
  /// Down the spin axis +Z, the camera turning with the bodies (a hub's beam stands still and
  /// shows its chordwise bending).
  static ViewDefaults DownTheSpinAxis() {
    ViewDefaults v;
    v.camera = render::CameraSpec::Preset::kCorotating;
    v.direction = {0, 0, -1};
    v.up = {0, 1, 0};
    return v;
  }
};

class Scene {
 public:
  virtual ~Scene() = default;
  virtual std::string name() const = 0;
  virtual std::string summary() const = 0;  ///< one line
  virtual std::vector<ParamSpec> params() const = 0;
  /// Runs with validated parameters. Throws ParameterError for inconsistent parameter
  /// combinations, std::exception for failures (the runner records status "failed").
  virtual void Run(const ParamSet& params, Recorder& rec) = 0;
  /// True if Run with these parameters writes checkpoints and can be resumed (time-stepping
  /// scenes that implement it); `ale_scene resume` refuses the others.
  virtual bool SupportsCheckpoints(const ParamSet& params) const {
    (void)params;
    return false;
  }
  /// The view, deformation scale and field frames of this scene use unless told otherwise.
  virtual ViewDefaults default_view() const { return {}; }
};

/// Every scene, in listing order.
std::vector<std::unique_ptr<Scene>> MakeAllScenes();

}  // namespace ale::scenes
