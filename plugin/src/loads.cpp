#include <Eigen/Dense>

#include "ale/loads.hpp"

#include <cmath>
#include <limits>

#include "ale/errors.hpp"
#include "ale/shape_functions.hpp"

namespace ale {

PointForce::PointForce(const Model& model, int body, const Vec3& X, const Vec3& F)
    : model_(model), body_(body), X_(X), F_(F) {
  ThrowIfNot(body >= 0 && body < model.num_bodies(), "ale::PointForce", "body", body, "is out of range");
  for (int i = 0; i < 3; ++i) {
    ThrowIfNotFinite("ale::PointForce", "X", X[i]);
    ThrowIfNotFinite("ale::PointForce", "F", F[i]);
  }
  model.Position(body, X);  // validates that X lies in the body
}

namespace {
// Element coordinates (global) and shape data at material point X of a body.
void Locate(const Model& m, int body, const Vec3& X, const Eigen::VectorXd& q, std::array<int, 98>* dofs,
            MaterialPointShape* s) {
  const BoxMesh& mesh = m.mesh(body);
  const int off = m.body_offset(body);
  const int nl = mesh.num_layers();
  int iz = 0;
  while (iz < nl - 2 && X[2] > q[off + mesh.layer_coordinate(iz + 1)]) ++iz;
  int ix, iy;
  double xi, eta;
  mesh.LocateInSection(X[0], X[1], &ix, &iy, &xi, &eta);
  const int e = mesh.element(ix, iy, iz);
  *dofs = mesh.element_coordinates(e);
  for (int& d : *dofs) d += off;
  const double a = mesh.element_a(), b = mesh.element_b();
  *s = EvaluateShape(a, b, q[(*dofs)[96]], q[(*dofs)[97]], 0.5 * (xi + 1) * a, 0.5 * (eta + 1) * b, X[2]);
}
}  // namespace

void PointForce::Add(const Eigen::VectorXd& q, double factor, Eigen::VectorXd* Q, Triplets* dQ) const {
  std::array<int, 98> d;
  MaterialPointShape s;
  Locate(model_, body_, X_, q, &d, &s);
  const Vec3 F = factor * F_;
  for (int A = 0; A < 32; ++A)
    for (int i = 0; i < 3; ++i) (*Q)[d[3 * A + i]] += s.S[A] * F[i];
  // Rows of the material coordinates: F·(S,hj e); tangent from the h-dependence of N.
  for (int j = 0; j < 2; ++j) {
    double x = 0.0;
    for (int A = 0; A < 32; ++A)
      for (int i = 0; i < 3; ++i) x += s.S_h[j][A] * q[d[3 * A + i]] * F[i];
    (*Q)[d[96 + j]] += x;
  }
  if (!dQ) return;
  for (int j = 0; j < 2; ++j)
    for (int A = 0; A < 32; ++A)
      for (int i = 0; i < 3; ++i) {
        dQ->emplace_back(d[3 * A + i], d[96 + j], s.S_h[j][A] * F[i]);  // ∂Q_nodal/∂h_j
        dQ->emplace_back(d[96 + j], d[3 * A + i], s.S_h[j][A] * F[i]);  // ∂Q_hj/∂e
      }
  for (int j = 0; j < 2; ++j)
    for (int k = 0; k < 2; ++k) {
      double x = 0.0;
      for (int A = 0; A < 32; ++A)
        for (int i = 0; i < 3; ++i) x += s.S_hh[j + k][A] * q[d[3 * A + i]] * F[i];
      dQ->emplace_back(d[96 + j], d[96 + k], x);
    }
}

double PointForce::Potential(const Eigen::VectorXd& q, double factor) const {
  std::array<int, 98> d;
  MaterialPointShape s;
  Locate(model_, body_, X_, q, &d, &s);
  Vec3 r = Vec3::Zero();
  for (int A = 0; A < 32; ++A) r += s.S[A] * Vec3(q[d[3 * A]], q[d[3 * A + 1]], q[d[3 * A + 2]]);
  return -factor * F_.dot(r);
}

void PlateMoment::Add(const Eigen::VectorXd& q, double factor, Eigen::VectorXd* Q, Triplets* dQ) const {
  const Vec3 M = factor * M_;
  Mat3 Mx;
  Mx << 0, -M.z(), M.y(), M.z(), 0, -M.x(), -M.y(), M.x(), 0;
  for (int k = 0; k < 3; ++k) {
    const int o = directors_ + 3 * k;
    Q->segment<3>(o) += 0.5 * M.cross(Vec3(q.segment<3>(o)));
    if (dQ)
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) dQ->emplace_back(o + i, o + j, 0.5 * Mx(i, j));
  }
}

double PlateMoment::Potential(const Eigen::VectorXd&, double) const { return std::numeric_limits<double>::quiet_NaN(); }

}  // namespace ale

namespace ale {

bool PlateMoment::CanRemapCoordinates(const std::vector<int>& m) const {
  for (int i = directors_; i < directors_ + 9; ++i)
    if (i < 0 || i >= static_cast<int>(m.size()) || m[i] < 0 || m[i] - m[directors_] != i - directors_) return false;
  return true;
}

void PlateMoment::RemapCoordinates(const std::vector<int>& m) { directors_ = m[directors_]; }

}  // namespace ale
