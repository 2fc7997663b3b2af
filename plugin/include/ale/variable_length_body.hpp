// A variable-length body: material flows through an exit (a hub, a guide, a reel), the element at
// the exit grows or shrinks, and boundary elements are split and merged (seed §3, Fig. 2; notes
// §8). One component owns all of it: the section and material, the exit frame, the law of the
// material coordinate at the exit, the boundary-element policy, exact splits, conservative merges,
// the events, and the state and integrator history across a remesh. The plug-in's own stepping
// (generalized-α on the Model) and the Simbody bridge both use it.
//
// Layout. The body is a box section (thickness × width) on a straight axis. Its material
// coordinate h runs from the tip (h = 0, the head face) to the exit layer (the last node layer),
// whose h is the length of material outside: h_exit(t) follows the MaterialLaw, or is free. The
// exit layer is held in the exit frame (positions and in-face slopes, the axial slopes free, as
// at a clamp: ale::HoldLayerInFrame), so material flows through it; every other layer is a
// material layer (fixed h). The body leaves the exit along `axis` (a direction in the exit
// frame); its thickness lies along `thickness_direction`.
//
// Events. After an accepted step, Update() splits the exit element when it is longer than
// max_length (at h_prev + nominal: an interior element of the nominal length and a short boundary
// element), or merges it with its neighbour when it is shorter than min_length (at least
// min_elements are kept). A split is exact: the field of one element is represented exactly by
// two (the element space is invariant under the affine reparametrisation of ζ). A merge is a
// conservative remap of the three elements next to the exit onto the new two: positions by the
// projection that minimises the strain energy of the difference field, velocities by the
// mass-weighted (L2) projection with the body's linear and angular momentum about the exit held
// exactly, and a correction of the patch's deformation velocity that restores the total energy
// (kinetic + strain + gravity) when a modest one can (a factor within 1 ± ½). Mass is exact (the
// material domain does not change); the integrator's history stays that of the surviving
// coordinates. With a locking element the coarser mesh is stiffer, and the energy jump of a merge
// is that stiffness difference (docs/variable_length.md).
#pragma once

#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "ale/exit_frame.hpp"
#include "ale/mesh.hpp"
#include "ale/model.hpp"
#include "ale/remesh.hpp"

namespace ale {

class GeneralizedAlpha;

/// The material coordinate at the exit, h_exit(t) = h_exit(0) + Δh(t): how much material is out.
class MaterialLaw {
 public:
  enum class Kind {
    kConstantSpeed,  ///< Δh = speed · t
    kOscillating,    ///< Δh = amplitude · sin(2π t / period)
    kFunction,       ///< a user's Δh(t)
    kFree,           ///< h free: the axial momentum balance decides (a frictionless guide, or a reel coupling)
  };
  /// Fills Δh(t), dΔh/dt and d²Δh/dt² at t.
  using Function = std::function<void(double t, double* dh, double* dh_dt, double* d2h_dt2)>;

  /// speed > 0 deploys (more material out), < 0 retracts [m/s].
  static MaterialLaw ConstantSpeed(double speed);
  /// amplitude [m], period > 0 [s].
  static MaterialLaw Oscillating(double amplitude, double period);
  static MaterialLaw FromFunction(Function f);
  static MaterialLaw Free();

  Kind kind() const { return kind_; }
  /// Δh and its derivatives at t (zero for kFree: the dynamics decides).
  void Evaluate(double t, double* dh, double* dh_dt, double* d2h_dt2) const;

 private:
  MaterialLaw(Kind k, Function f) : kind_(k), f_(std::move(f)) {}
  Kind kind_;
  Function f_;
};

/// When the element at the exit is split or merged.
struct BoundaryPolicy {
  double max_length = 0.9;  ///< L_max: an exit element longer than this is split [m]
  double min_length = 0.3;  ///< L_min: an exit element shorter than this is merged with its neighbour [m]
  double nominal = 0.6;     ///< length of the interior element a split leaves behind [m]
  int min_elements = 2;     ///< no merge below this many elements (at least 2)
  /// Throws ale::InvalidArgument unless L_min < nominal < L_max and L_max − nominal ≥ L_min (else a
  /// split would be undone by a merge at once), naming the values.
  void Validate() const;
};

struct VariableLengthBodySpec {
  double thickness = 0.01;  ///< section side along thickness_direction [m]
  double width = 0.1;       ///< section side along axis × thickness_direction [m]
  int across_thickness = 1;  ///< elements across the thickness
  int across_width = 1;      ///< elements across the width
  /// Direction in which the body leaves the exit (exit -> tip), in the exit frame; normalised.
  Vec3 axis = Vec3::UnitX();
  /// Direction of the thickness, in the exit frame; must be orthogonal to `axis` (checked).
  Vec3 thickness_direction = Vec3::UnitZ();
  double length = 1.0;  ///< material outside the exit at the start [m]
  int elements = 2;     ///< elements outside at the start (equal lengths)
  /// Material there is in all [m]: Update() refuses to deploy beyond it (a message, not a crash).
  double total_length = std::numeric_limits<double>::infinity();
  BodyOptions options;  ///< material, element options, mass damping
  BoundaryPolicy policy;
  MaterialLaw law = MaterialLaw::ConstantSpeed(0.0);
  /// Throws ale::InvalidArgument naming the bad field and value.
  void Validate() const;
};

/// One split or merge.
struct RemeshEvent {
  enum class Kind { kSplit, kMerge };
  Kind kind = Kind::kSplit;
  double t = 0.0;
  int elements = 0;              ///< after the event
  double boundary_length = 0.0;  ///< length of the exit element that was split or merged [m]
  double h_layer = 0.0;          ///< material coordinate of the layer inserted or removed [m]
  double energy_before = 0.0, energy_after = 0.0;  ///< E_kin + E_strain + E_grav of the model [J]
  Vec3 momentum_jump = Vec3::Zero();          ///< change of the model's linear momentum [N s]
  Vec3 angular_momentum_jump = Vec3::Zero();  ///< change of its angular momentum about the exit [N m s]
  double energy_jump() const { return energy_after - energy_before; }
  /// "insert" or "remove" (the scene runner's event kinds).
  const char* name() const { return kind == Kind::kSplit ? "insert" : "remove"; }
  std::string Describe() const;  ///< one line for logs
};

class VariableLengthBody {
 public:
  /// How the exit layer is held.
  enum class Hold {
    kExitFrame,  ///< by the model: the exit layer follows `exit` (ale::HoldLayerInFrame)
    kExternal,   ///< by someone else (a Simbody guide coupling of the bridge); the layer stays free
  };

  /// Adds the body to `model`: straight and at rest, its exit layer at the exit frame's pose at
  /// t0 (the exit point at the frame origin), the tip `length` along `axis`. The exit layer is
  /// held as `hold` says and its material coordinate follows spec.law (prescribed, or free).
  /// Throws ale::InvalidArgument for a bad spec (nothing is added then).
  VariableLengthBody(Model& model, const VariableLengthBodySpec& spec, const ExitFrame& exit = ExitFrame::Constant(),
                     double t0 = 0.0, Hold hold = Hold::kExitFrame);
  /// The same body rebuilt with the node layers `layers` (material coordinates, tip to exit; a
  /// checkpoint's), e.g. to resume a run. The state is the reference one: set q, v afterwards.
  VariableLengthBody(Model& model, const VariableLengthBodySpec& spec, const std::vector<double>& layers,
                     const ExitFrame& exit, double t0 = 0.0, Hold hold = Hold::kExitFrame);

  Model& model() { return *model_; }
  const Model& model() const { return *model_; }
  const VariableLengthBodySpec& spec() const { return spec_; }
  const ExitFrame& exit() const { return exit_; }
  int body() const { return body_; }
  int exit_layer() const;
  int num_elements() const;
  /// Material coordinates of the node layers (tip to exit), the exit's the current one.
  std::vector<double> layers() const;
  /// h at the exit now: the length of material outside [m].
  double exit_h() const;
  double exit_rate() const;  ///< ḣ at the exit [m/s]
  /// The exit law's h_exit(t) and rates (for a prescribed law).
  void ExitLaw(double t, double* h, double* hd, double* hdd) const;
  /// Global coordinate of the exit layer's material coordinate.
  int exit_coordinate() const;
  /// The frame of the exit at t, and the placement of the undeformed body at the current flow
  /// (the material at the exit sits at the exit point), for drawing displacements.
  Placement UndeformedPlacement(double t) const;
  /// Material point at the centre of the tip face (x, y, h) for Model::Position.
  Vec3 TipPoint() const;

  /// Sets the velocities of a body moving with the flow and with the exit frame at t: every
  /// material layer's nodes move with the material (−ḣ_exit along the unit tangent) plus the
  /// frame's rigid velocity field; the exit layer keeps what its hold gives it.
  void SetFlowVelocities(double t);
  /// The same with the exit frame's state given (an exit held by someone else: the bridge).
  void SetFlowVelocities(double t, const FrameState& exit_now);
  /// Moves the body rigidly from the pose of the exit frame it was built in to `exit_now` (an
  /// exit held by someone else, placed when its pose is known); velocities are not changed.
  void MoveRigidly(const FrameState& built_in, const FrameState& exit_now);

  /// After an accepted step at t: splits or merges the exit element when the policy says so.
  /// `history` (global layout: accelerations and the integrator's pseudo-accelerations) is
  /// remapped with the state. `exit_now`: the exit frame's state now when the exit is held by
  /// someone else (the angular momentum is taken about its origin; default: exit().At(t)).
  /// Returns the event, or nothing. Leaves the model finalized. Throws ale::ComputationError
  /// when the body would grow beyond total_length, or shrink with nothing left to merge (its exit
  /// element below 5 % of min_length with min_elements left).
  std::optional<RemeshEvent> Update(double t, TransferHistory* history, const FrameState* exit_now = nullptr);
  /// The same for the plug-in's own stepping: takes the history from `ga` and resets it.
  std::optional<RemeshEvent> Update(GeneralizedAlpha& ga);

  /// Every event so far.
  const std::vector<RemeshEvent>& events() const { return events_; }

  /// Puts the body back as a checkpoint saw it (resuming a run): remeshes it in place to the node
  /// layers `layers` (material coordinates, tip to exit, as layers() returned them; the tip and
  /// exit layers continue, with their holds and prescriptions) and takes `events` as the events
  /// so far. The state is then interpolated: set the model's q, v, a afterwards. Leaves the model
  /// finalized. Throws ale::InvalidArgument for layers that do not start at 0 or do not increase
  /// (nothing is changed then).
  void Restore(const std::vector<double>& layers, std::vector<RemeshEvent> events);

 private:
  void Build(const std::vector<double>& layers, double t0);
  void HoldExit(double t);
  RemeshEvent Split(double t, TransferHistory* history, const Vec3& about);
  RemeshEvent Merge(double t, TransferHistory* history, const Vec3& about);

  Model* model_;
  VariableLengthBodySpec spec_;
  ExitFrame exit_;
  Hold hold_;
  int body_ = -1;
  double h_exit0_ = 0.0;  ///< h_exit at t = 0 of the law
  Mat3 R_local_;           ///< columns: local x, y, h directions in the exit frame
  std::vector<RemeshEvent> events_;
};

}  // namespace ale
