// An exit (hub) frame: a rigid frame that holds the boundary node layer of a body while the
// material flows through it (issue 4; seed §4.3 with a hub that may move).
//
// The frame's motion is a function of time giving its origin p(t) and rotation R(t) (columns:
// the frame axes in global components) with their first and second derivatives: the origin's
// velocity v and acceleration a, the angular velocity ω and angular acceleration α (global
// components, Ṙ = [ω]× R). HoldLayerInFrame prescribes a layer's nodal positions and in-face
// slopes as a rigid attachment to the frame:
//   r_i = p + R s_i,        ṙ_i = v + ω × (R s_i),   r̈_i = a + α × (R s_i) + ω × (ω × (R s_i)),
//   r_x = R a_x (r_y alike), ṙ_x = ω × (R a_x),     r̈_x = α × (R a_x) + ω × (ω × (R a_x)),
// with s_i, a_x, a_y the layer's values in the frame at set-up. The axial slopes r_h stay free
// (as at a clamp, Model::ClampLayer) and the layer's material coordinate h keeps its kind
// (fixed, prescribed or free), so material can flow through the held layer.
#pragma once

#include <functional>

#include "ale/types.hpp"

namespace ale {

class Model;

/// Pose of a frame and its first and second time derivatives at one instant.
struct FrameState {
  Vec3 p = Vec3::Zero();      ///< origin [m]
  Mat3 R = Mat3::Identity();  ///< rotation: columns = frame axes in global components
  Vec3 v = Vec3::Zero();      ///< ṗ [m/s]
  Vec3 omega = Vec3::Zero();  ///< angular velocity ω, Ṙ = [ω]× R [rad/s]
  Vec3 a = Vec3::Zero();      ///< p̈ [m/s²]
  Vec3 alpha = Vec3::Zero();  ///< angular acceleration α = ω̇ [rad/s²]

  /// Global position of frame point s, and its velocity and acceleration.
  Vec3 Point(const Vec3& s) const { return p + R * s; }
  Vec3 PointVelocity(const Vec3& s) const { return v + omega.cross(R * s); }
  Vec3 PointAcceleration(const Vec3& s) const {
    const Vec3 d = R * s;
    return a + alpha.cross(d) + omega.cross(omega.cross(d));
  }
  /// Global components of frame direction d (a slope carried by the frame), and its rates.
  Vec3 Direction(const Vec3& d) const { return R * d; }
  Vec3 DirectionRate(const Vec3& d) const { return omega.cross(R * d); }
  Vec3 DirectionAcceleration(const Vec3& d) const {
    const Vec3 g = R * d;
    return alpha.cross(g) + omega.cross(omega.cross(g));
  }
};

/// The motion of an exit frame, t ↦ FrameState. Copyable handle (the motion is shared).
class ExitFrame {
 public:
  using Motion = std::function<FrameState(double t)>;

  /// A frame at rest at origin p with rotation R (throws unless R is a rotation).
  static ExitFrame Constant(const Vec3& p = Vec3::Zero(), const Mat3& R = Mat3::Identity());
  /// A frame rotating about the fixed axis through `point` along `axis` (normalised; must not be
  /// zero) at the rate ω(t); at t = 0 its pose is (p0, R0). With spin_up_time T > 0 the rate
  /// follows the smooth spin-up law ω(t) = Ω (t/T − sin(2πt/T)/(2π)) for t < T, then Ω (α is
  /// continuous, zero at 0 and T); with T = 0 it is Ω from t = 0 on.
  static ExitFrame Rotating(const Vec3& point, const Vec3& axis, double omega, double spin_up_time = 0.0,
                            const Vec3& p0 = Vec3::Zero(), const Mat3& R0 = Mat3::Identity());
  /// A frame moving by a user law. Its R(t) is checked to be a rotation at every evaluation;
  /// the derivatives are the caller's responsibility (CheckExitFrameDerivatives tests them).
  static ExitFrame FromCallback(Motion motion);

  /// The state at t; throws ale::InvalidArgument if R(t) is not a rotation or a value is not finite.
  FrameState At(double t) const;

 private:
  explicit ExitFrame(Motion m) : motion_(std::move(m)) {}
  Motion motion_;
};

/// Throws ale::InvalidArgument naming `where`, the time and the defect unless R is orthonormal
/// and right-handed (|RᵀR − I| ≤ 1e-9, det R > 0).
void ThrowIfNotRotation(const char* where, const Mat3& R, double t);

/// Largest relative mismatch between the frame's derivatives (v, ω, a, α) and central differences
/// of its pose with step dt at time t (≈ dt² · third derivatives). For checking user callbacks.
double CheckExitFrameDerivatives(const ExitFrame& frame, double t, double dt = 1e-5);

/// Holds node layer `layer` of `body` in `frame`: prescribes the positions and in-face slopes
/// r,x, r,y of the layer's nodes (coordinates 0..8 of each node) as rigidly attached to the
/// frame, with their exact velocities and accelerations (see the file comment). The layer's
/// values in the frame are taken from the model's current coordinates and the frame's pose at
/// `t_setup`, so the layer does not jump. Axial slopes and the material coordinate are left as
/// they are. Throws ale::InvalidArgument for a bad body or layer index or a non-rotation.
void HoldLayerInFrame(Model& model, int body, int layer, const ExitFrame& frame, double t_setup = 0.0);

}  // namespace ale
