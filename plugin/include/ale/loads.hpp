// Loads on model coordinates.
#pragma once

#include "ale/model.hpp"

namespace ale {

/// A force fixed in space acting at a material point X = (x, y, h) of a body (x ∈ [0,W],
/// y ∈ [0,H]): consistent generalized force Q = N(X)ᵀ F (seed Eq. 11 with a point load),
/// including the rows and tangent terms of the element's material coordinates. Conservative:
/// potential −F·r(X).
class PointForce : public Load {
 public:
  PointForce(const Model& model, int body, const Vec3& X, const Vec3& F);
  void Add(const Eigen::VectorXd& q, double factor, Eigen::VectorXd* Q, Triplets* dQ) const override;
  double Potential(const Eigen::VectorXd& q, double factor) const override;
  void set_force(const Vec3& F) { F_ = F; }

 private:
  const Model& model_;
  int body_;
  Vec3 X_, F_;
};

/// A moment fixed in space acting on a rigid plate whose orientation is given by three
/// director coordinates d1, d2, d3 (see RigidPlate): virtual work M·δθ with
/// δθ = ½ Σ_k d_k × δd_k, i.e. Q_dk = ½ M × d_k. Not conservative in general (a moment
/// fixed in space is not), so its tangent is non-symmetric: ∂Q_dk/∂d_k = ½ [M]×.
class PlateMoment : public Load {
 public:
  /// `directors` = global index of d1 (d2, d3 follow, 3 coordinates each).
  PlateMoment(int directors, const Vec3& M) : directors_(directors), M_(M) {}
  void Add(const Eigen::VectorXd& q, double factor, Eigen::VectorXd* Q, Triplets* dQ) const override;
  double Potential(const Eigen::VectorXd&, double) const override;
  bool symmetric_tangent() const override { return false; }
  bool CanRemapCoordinates(const std::vector<int>& old_to_new) const override;
  void RemapCoordinates(const std::vector<int>& old_to_new) override;

 private:
  int directors_;
  Vec3 M_;
};

}  // namespace ale
