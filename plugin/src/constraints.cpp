#include <Eigen/Dense>

#include "ale/constraints.hpp"

#include <algorithm>

#include "ale/errors.hpp"

namespace ale {

std::unique_ptr<RigidPlate> RigidPlate::Attach(Model* model, int body, int layer) {
  if (!model) throw InvalidArgument("ale::RigidPlate::Attach: null model");
  const BoxMesh& mesh = model->mesh(body);  // throws for a bad body
  ThrowIfNot(layer >= 0 && layer < mesh.num_layers(), "ale::RigidPlate::Attach", "layer", layer,
             "is out of range (face index: 0 .. number of elements)");
  const int off = model->body_offset(body);
  std::unique_ptr<RigidPlate> c(new RigidPlate());
  const std::vector<int> nodes = mesh.LayerNodes(layer);
  const Eigen::VectorXd& q = model->q();
  Vec3 p = Vec3::Zero();
  for (int n : nodes) p += q.segment<3>(off + mesh.node_coordinate(n, 0));
  p /= static_cast<double>(nodes.size());
  // Directors from the section's in-plane slopes at the first node (flat section in the
  // reference: every node has the same slopes).
  const int n0 = off + mesh.node_coordinate(nodes[0], 0);
  Vec3 d1 = q.segment<3>(n0 + 3).normalized();
  Vec3 d2 = q.segment<3>(n0 + 6);
  d2 = (d2 - d2.dot(d1) * d1).normalized();
  const Vec3 d3 = d1.cross(d2);
  for (size_t i = 0; i < nodes.size(); ++i) {
    const int ix = nodes[i] % (mesh.nx() + 1), iy = (nodes[i] / (mesh.nx() + 1)) % (mesh.ny() + 1);
    c->nodes_.push_back(off + mesh.node_coordinate(nodes[i], 0));
    c->sx_.push_back(ix * mesh.element_a() - 0.5 * mesh.spec().width);
    c->sy_.push_back(iy * mesh.element_b() - 0.5 * mesh.spec().height);
  }
  Eigen::VectorXd init(12);
  init << p, d1, d2, d3;
  c->plate_ = model->AddExtraCoordinates(init);
  return c;
}

bool RigidPlate::CanRemapCoordinates(const std::vector<int>& m) const {
  const auto kept = [&](int first, int count) {
    for (int i = first; i < first + count; ++i)
      if (i < 0 || i >= static_cast<int>(m.size()) || m[i] < 0 || m[i] - m[first] != i - first) return false;
    return true;
  };
  if (!kept(plate_, 12)) return false;
  for (int n : nodes_)
    if (!kept(n, 9)) return false;
  return true;
}

void RigidPlate::RemapCoordinates(const std::vector<int>& m) {
  plate_ = m[plate_];
  for (int& n : nodes_) n = m[n];
}

int RigidPlate::max_coordinate() const {
  int m = plate_ + 11;
  for (int n : nodes_) m = std::max(m, n + 8);
  return m;
}

void RigidPlate::Evaluate(const Eigen::VectorXd& q, double, Eigen::Ref<Eigen::VectorXd> phi, Triplets* jac) const {
  const Vec3 p = q.segment<3>(plate_);
  const Vec3 d[3] = {q.segment<3>(plate_ + 3), q.segment<3>(plate_ + 6), q.segment<3>(plate_ + 9)};
  int row = 0;
  for (size_t n = 0; n < nodes_.size(); ++n) {
    const int r0 = nodes_[n];
    phi.segment<3>(row) = q.segment<3>(r0) - p - sx_[n] * d[0] - sy_[n] * d[1];
    phi.segment<3>(row + 3) = q.segment<3>(r0 + 3) - d[0];
    phi.segment<3>(row + 6) = q.segment<3>(r0 + 6) - d[1];
    if (jac)
      for (int i = 0; i < 3; ++i) {
        jac->emplace_back(row + i, r0 + i, 1.0);
        jac->emplace_back(row + i, plate_ + i, -1.0);
        jac->emplace_back(row + i, plate_ + 3 + i, -sx_[n]);
        jac->emplace_back(row + i, plate_ + 6 + i, -sy_[n]);
        jac->emplace_back(row + 3 + i, r0 + 3 + i, 1.0);
        jac->emplace_back(row + 3 + i, plate_ + 3 + i, -1.0);
        jac->emplace_back(row + 6 + i, r0 + 6 + i, 1.0);
        jac->emplace_back(row + 6 + i, plate_ + 6 + i, -1.0);
      }
    row += 9;
  }
  // Orthonormality: (11), (22), (33), (12), (23), (31).
  static constexpr int kPairs[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {1, 2}, {2, 0}};
  for (int k = 0; k < 6; ++k) {
    const int i = kPairs[k][0], j = kPairs[k][1];
    phi[row + k] = d[i].dot(d[j]) - (i == j ? 1.0 : 0.0);
    if (jac)
      for (int c = 0; c < 3; ++c) {
        jac->emplace_back(row + k, plate_ + 3 + 3 * i + c, d[j][c]);
        jac->emplace_back(row + k, plate_ + 3 + 3 * j + c, d[i][c]);  // i == j: entries add up to 2 d_i
      }
  }
}

void RigidPlate::AddMultiplierHessian(const Eigen::VectorXd&, const Eigen::Ref<const Eigen::VectorXd>& lambda,
                                      double scale, Triplets* H) const {
  static constexpr int kPairs[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {1, 2}, {2, 0}};
  const int row = 9 * static_cast<int>(nodes_.size());
  for (int k = 0; k < 6; ++k) {
    const int i = kPairs[k][0], j = kPairs[k][1];
    const double l = scale * lambda[row + k];
    for (int c = 0; c < 3; ++c) {
      // ∂²(d_i·d_j)/∂d_i∂d_j = I (and 2I on the diagonal block when i == j).
      H->emplace_back(plate_ + 3 + 3 * i + c, plate_ + 3 + 3 * j + c, l);
      H->emplace_back(plate_ + 3 + 3 * j + c, plate_ + 3 + 3 * i + c, l);
    }
  }
}

}  // namespace ale
