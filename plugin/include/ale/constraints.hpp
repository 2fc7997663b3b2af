// Constraints enforced with Lagrange multipliers.
#pragma once

#include <string>
#include <vector>

#include "ale/model.hpp"

namespace ale {

/// A massless rigid plate tied to a cross-section (node layer) of a body — the definite
/// means by which this project applies end moments (and, later, rigid couplings):
/// plate coordinates p (3), d1, d2, d3 (3 each) are extra model coordinates; the constraints
///   r_n − p − s_x,n d1 − s_y,n d2 = 0,   r_x,n − d1 = 0,   r_y,n − d2 = 0   (every node n of the layer)
///   d_i·d_j − δ_ij = 0                                                  (6, orthonormal triad)
/// make the cross-section rigid and flat in its plane (r_x, r_y tied to the plate); the
/// axial slopes r_h stay free, so the section may shear and stretch out of its plane.
/// s_n is the node's position in the section relative to the centroid, in the local x, y
/// directions. The plate starts at the section's current pose.
class RigidPlate : public Constraint {
 public:
  /// Creates the plate coordinates in `model` (call before Finalize) and returns the constraint.
  static std::unique_ptr<RigidPlate> Attach(Model* model, int body, int layer);

  int num_equations() const override { return 9 * static_cast<int>(nodes_.size()) + 6; }
  std::string name() const override { return "rigid_plate"; }
  int max_coordinate() const override;
  void Evaluate(const Eigen::VectorXd& q, double t, Eigen::Ref<Eigen::VectorXd> phi, Triplets* jac) const override;
  void AddMultiplierHessian(const Eigen::VectorXd& q, const Eigen::Ref<const Eigen::VectorXd>& lambda, double scale,
                            Triplets* H) const override;
  bool CanRemapCoordinates(const std::vector<int>& old_to_new) const override;
  void RemapCoordinates(const std::vector<int>& old_to_new) override;

  int position_index() const { return plate_; }       ///< global index of p
  int directors_index() const { return plate_ + 3; }  ///< global index of d1

 private:
  RigidPlate() = default;
  int plate_ = -1;
  std::vector<int> nodes_;  // global index of each node's first coordinate
  std::vector<double> sx_, sy_;
};

}  // namespace ale
