#include <Eigen/Dense>

#include "ale/mesh.hpp"

#include <algorithm>
#include <cmath>

#include "ale/errors.hpp"
#include "ale/shape_functions.hpp"

namespace ale {

void BoxMeshSpec::Validate() const {
  ThrowIfNotPositive("ale::BoxMeshSpec", "length", length);
  ThrowIfNotPositive("ale::BoxMeshSpec", "width", width);
  ThrowIfNotPositive("ale::BoxMeshSpec", "height", height);
  ThrowIfNot(elements >= 1 && elements <= 100000, "ale::BoxMeshSpec", "elements", elements, "must be in 1..100000");
  ThrowIfNot(across_x >= 1 && across_x <= 64, "ale::BoxMeshSpec", "across_x", across_x, "must be in 1..64");
  ThrowIfNot(across_y >= 1 && across_y <= 64, "ale::BoxMeshSpec", "across_y", across_y, "must be in 1..64");
  ThrowIfNotFinite("ale::BoxMeshSpec", "h0", h0);
  for (int i = 0; i < 3; ++i) ThrowIfNotFinite("ale::BoxMeshSpec", "placement.origin", placement.origin[i]);
  if (!layer_h.empty()) {
    ThrowIfNot(static_cast<int>(layer_h.size()) == elements + 1, "ale::BoxMeshSpec", "layer_h size",
               static_cast<double>(layer_h.size()), "must equal elements + 1");
    ThrowIfNot(std::abs(layer_h.front() - h0) <= 1e-12 * (1 + std::abs(h0)), "ale::BoxMeshSpec", "layer_h[0]",
               layer_h.front(), "must equal h0");
    ThrowIfNot(std::abs(layer_h.back() - h0 - length) <= 1e-12 * (1 + std::abs(h0) + length), "ale::BoxMeshSpec",
               "layer_h[last]", layer_h.back(), "must equal h0 + length");
    for (size_t i = 1; i < layer_h.size(); ++i)
      ThrowIfNot(layer_h[i] > layer_h[i - 1], "ale::BoxMeshSpec", "layer_h", layer_h[i], "must increase strictly");
  }
  const double det = placement.R.determinant();
  const double orth = (placement.R.transpose() * placement.R - Mat3::Identity()).norm();
  ThrowIfNot(std::isfinite(det) && std::abs(det - 1.0) < 1e-9 && orth < 1e-9, "ale::BoxMeshSpec",
             "placement.R determinant", det, "must be a proper rotation (orthonormal, det = +1)");
}

BoxMesh::BoxMesh(const BoxMeshSpec& spec) : spec_(spec) {
  spec_.Validate();
  layer_h_ = spec_.layer_h;
  if (layer_h_.empty()) {
    layer_h_.resize(spec_.elements + 1);
    for (int l = 0; l <= spec_.elements; ++l) layer_h_[l] = spec_.h0 + spec_.length * l / spec_.elements;
  }
}

std::array<int, 8> BoxMesh::element_nodes(int e) const {
  ThrowIfNot(e >= 0 && e < num_elements(), "ale::BoxMesh::element_nodes", "element", e, "is out of range");
  const int ix = e % nx(), iy = (e / nx()) % ny(), iz = e / (nx() * ny());
  std::array<int, 8> r{};
  for (int i = 0; i < 8; ++i) {
    const auto p = NodeParametric(i);
    r[i] = node(ix + (p[0] > 0), iy + (p[1] > 0), iz + (p[2] > 0));
  }
  return r;
}

std::array<int, 2> BoxMesh::element_layers(int e) const {
  const int iz = e / (nx() * ny());
  return {iz, iz + 1};
}

std::array<int, 98> BoxMesh::element_coordinates(int e) const {
  std::array<int, 98> r{};
  const auto nodes = element_nodes(e);
  for (int i = 0; i < 8; ++i)
    for (int k = 0; k < 12; ++k) r[12 * i + k] = node_coordinate(nodes[i], k);
  const auto layers = element_layers(e);
  r[96] = layer_coordinate(layers[0]);
  r[97] = layer_coordinate(layers[1]);
  return r;
}

Eigen::VectorXd BoxMesh::ReferenceCoordinates() const {
  Eigen::VectorXd q(num_coordinates());
  const Placement& P = spec_.placement;
  for (int l = 0; l < num_layers(); ++l)
    for (int iy = 0; iy <= ny(); ++iy)
      for (int ix = 0; ix <= nx(); ++ix) {
        const int n = node(ix, iy, l);
        const Vec3 X(ix * element_a() - 0.5 * spec_.width, iy * element_b() - 0.5 * spec_.height,
                     layer_h_[l] - spec_.h0);
        q.segment<3>(12 * n) = P.origin + P.R * X;
        q.segment<3>(12 * n + 3) = P.R.col(0);
        q.segment<3>(12 * n + 6) = P.R.col(1);
        q.segment<3>(12 * n + 9) = P.R.col(2);
      }
  for (int l = 0; l < num_layers(); ++l) q[layer_coordinate(l)] = layer_h_[l];
  return q;
}

std::vector<int> BoxMesh::LayerNodes(int layer) const {
  ThrowIfNot(layer >= 0 && layer < num_layers(), "ale::BoxMesh::LayerNodes", "layer", layer, "is out of range");
  std::vector<int> r;
  for (int iy = 0; iy <= ny(); ++iy)
    for (int ix = 0; ix <= nx(); ++ix) r.push_back(node(ix, iy, layer));
  return r;
}

void BoxMesh::LocateInSection(double x, double y, int* ix, int* iy, double* xi, double* eta) const {
  ThrowIfNot(x >= 0 && x <= spec_.width, "ale::BoxMesh::LocateInSection", "x", x, "must lie in [0, width]");
  ThrowIfNot(y >= 0 && y <= spec_.height, "ale::BoxMesh::LocateInSection", "y", y, "must lie in [0, height]");
  *ix = std::min(nx() - 1, static_cast<int>(std::floor(x / element_a())));
  *iy = std::min(ny() - 1, static_cast<int>(std::floor(y / element_b())));
  *xi = 2.0 * (x - *ix * element_a()) / element_a() - 1.0;
  *eta = 2.0 * (y - *iy * element_b()) / element_b() - 1.0;
}

}  // namespace ale
