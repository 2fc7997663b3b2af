// FlexibleBodySubsystem: the ALE–ANCF bodies of a SimTK::MultibodySystem.
//
// In Simbody's style: a handle registered with its system by construction,
//   SimTK::MultibodySystem system;  SimTK::SimbodyMatterSubsystem matter(system);
//   ale::bridge::FlexibleBodySubsystem flex(system);
//   int beam = flex.updModel().AddBody(mesh, options);
//   flex.addFaceClamp(beam, 0, hub);                       // exact coupling to a rigid body
// with the implementation hidden behind it. The flexible coordinates live in the State as
// continuous Z variables (z = [q_flex; q̇_flex], every global coordinate of the ale::Model),
// sized at Model stage from a discrete variable, so that element insertion and removal change the
// State's layout without a new State (see GeneralizedAlphaStepper). Simbody's own integrators
// see them as passive variables (ż = [q̇; 0]); the coupled dynamics are integrated by
// ale::bridge::GeneralizedAlphaStepper.
//
// Couplings (Lagrange multipliers in the coupled solve; forces act on both sides):
//  - face clamp: every node of a node layer keeps its position and in-face slopes r,x, r,y fixed
//    in the frame of a mobilized body (a welded face, as Model::ClampLayer does for ground);
//  - node ball: one node's position equals a station of a mobilized body;
//  - exit guide: a face clamp whose layer's material coordinate h is fixed, prescribed or free,
//    so that material flows through the body frame (a hub, a boom tip, a reel).
// The attachment geometry (stations, slopes in the body frame) is taken from the State given to
// the stepper's initialize(): the flexible body must be placed consistently with the rigid
// bodies there.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "SimTKsimbody.h"
#include "ale/model.hpp"
#include "ale/variable_length_body.hpp"

namespace ale::bridge {

/// One rigid–flexible coupling.
struct Coupling {
  enum class Kind { kFaceClamp, kNodeBall, kExitGuide, kReel };
  Kind kind = Kind::kFaceClamp;
  int body = 0;    ///< flexible body index in the Model
  int layer = 0;   ///< node layer (face couplings); −1 = the body's last layer, resolved at use
  int node = -1;   ///< node (ball)
  SimTK::MobilizedBodyIndex mobod;    ///< the rigid body
  SimTK::Vec3 station = SimTK::Vec3(0);  ///< ball: station on the rigid body (body frame)
  double radius = 0.0;  ///< reel: drum radius [m] (h − h0 = radius (q − q0) of the drum's first mobility)
  std::string name;
};

class FlexibleBodySubsystem : public SimTK::ForceSubsystem {
 public:
  explicit FlexibleBodySubsystem(SimTK::MultibodySystem& system);

  /// The flexible model (bodies, loads, constraints among flexible coordinates, gravity).
  /// Build it before System::realizeTopology(); the stepper finalizes it.
  ale::Model& updModel();
  const ale::Model& getModel() const;

  /// Couplings; return the coupling's index. Throw ale::InvalidArgument naming a bad index.
  int addFaceClamp(int body, int layer, const SimTK::MobilizedBody& mobod);
  int addNodeBall(int body, int node, const SimTK::MobilizedBody& mobod, const SimTK::Vec3& station_in_body);
  /// Like a face clamp; the layer's material coordinate keeps the kind it has in the Model
  /// (fixed, prescribed with Model::Prescribe, or free).
  int addExitGuide(int body, int layer, const SimTK::MobilizedBody& mobod);
  int getNumCouplings() const;
  const Coupling& getCoupling(int i) const;

  // ---- variable-length bodies (material flowing through an exit on a rigid body) ----

  /// Adds a variable-length body whose exit is frame F of `guide` (X_BF: F in the body frame; F's
  /// origin is the exit point, spec.axis and spec.thickness_direction are directions in F). The
  /// body is built straight along spec.axis from the exit and placed at F's pose in the State given
  /// to the stepper's initialize(), moving with F (its velocity field) and with the flow; its exit
  /// layer is tied to F by an exit guide; its material coordinate follows spec.law (prescribed, or
  /// free: then a reel or the dynamics decide). The stepper splits and merges its boundary element
  /// after every accepted step (the events: getVariableLengthBody(i).events()). Returns its index
  /// among the variable-length bodies; getVariableLengthBody(i).body() is its flexible body index.
  /// Call before System::realizeTopology(). Throws ale::InvalidArgument for a bad spec.
  int addVariableLengthBody(const VariableLengthBodySpec& spec, const SimTK::MobilizedBody& guide,
                            const SimTK::Transform& X_BF = SimTK::Transform());
  int getNumVariableLengthBodies() const;
  const VariableLengthBody& getVariableLengthBody(int i) const;
  VariableLengthBody& updVariableLengthBody(int i);
  /// A reel (winch): ties the exit's material coordinate of variable-length body i to the first
  /// mobility q of `drum` (a pin, a slider: q̇ = u), h − h0 = radius (q − q0), so ḣ = radius u: the
  /// drum turning by q pays out radius·q of material. The body's axial force at the exit acts back
  /// on the drum as the torque radius·λ. The body's law must be MaterialLaw::Free(). Returns the
  /// coupling's index.
  int addReel(int variable_length_body, const SimTK::MobilizedBody& drum, double radius);
  /// Called by GeneralizedAlphaStepper::initialize: places every variable-length body not yet
  /// placed at its exit frame's pose in `s`, with the frame's velocity field and the flow, and
  /// writes the flexible state into `s`.
  void placeVariableLengthBodies(SimTK::State& s) const;
  /// Rebuilds variable-length body i as a checkpoint saw it (GeneralizedAlphaStepper::restore):
  /// its node layers `layers` and its events so far (VariableLengthBody::Restore); the body
  /// counts as placed (its state comes with the checkpoint). Call before the stepper starts.
  void restoreVariableLengthBody(int i, const std::vector<double>& layers, const std::vector<RemeshEvent>& events);
  /// The exit frame of variable-length body i at the poses of `s` (realized to Velocity).
  ale::FrameState getExitFrame(const SimTK::State& s, int i) const;

  /// The flexible coordinates and their rates stored in the State (global Model layout).
  Eigen::VectorXd getFlexQ(const SimTK::State& s) const;
  Eigen::VectorXd getFlexQDot(const SimTK::State& s) const;
  void setFlexQ(SimTK::State& s, const Eigen::VectorXd& q) const;
  void setFlexQDot(SimTK::State& s, const Eigen::VectorXd& v) const;
  /// Number of flexible coordinates the State is sized for (a Model-stage variable).
  int getNumFlexCoordinates(const SimTK::State& s) const;
  /// Changes that number (invalidates Model stage: call System::realizeModel(s), then restore y).
  void setNumFlexCoordinates(SimTK::State& s, int n) const;

  /// Replaces the flexible model (element insertion/removal; done by the stepper's event
  /// handling). The couplings keep their body/layer indices (layer −1 = the last layer).
  void replaceModel(std::shared_ptr<ale::Model> model);

  /// Strain + flexible gravity energy of the flexible bodies at the State's coordinates.
  double calcFlexPotentialEnergy(const SimTK::State& s) const;

  SimTK_PIMPL_DOWNCAST(FlexibleBodySubsystem, SimTK::ForceSubsystem);
  class Impl;

 private:
  const Impl& getImpl() const;
  Impl& updImpl();
};

}  // namespace ale::bridge
