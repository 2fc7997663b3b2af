// Box-shaped bodies meshed with ALE–ANCF solid elements.
//
// A body is the material box x ∈ [0, W], y ∈ [0, H], h ∈ [h0, h0 + L] (h the axial material
// coordinate, notes §1), cut into nx × ny × nz elements (nz along the axis). Nodes sit on the
// grid and are shared between elements; the nodes of one cross-section form a *layer*, and the
// layer owns the one material coordinate its nodes share (notes §1: material coordinates
// belong to node layers). Coordinates of a body: 12 per node [r, r,x, r,y, r,h], then one per
// layer.
#pragma once

#include <array>
#include <vector>

#include "ale/types.hpp"

namespace ale {

/// Placement of the undeformed body: r(X) = origin + R (x − W/2, y − H/2, h − h0), so the
/// section is centred on the axis through `origin` along R's third column.
struct Placement {
  Vec3 origin = Vec3::Zero();
  Mat3 R = Mat3::Identity();  ///< columns: global directions of local x, y, h (right-handed)
};

struct BoxMeshSpec {
  double length = 1.0;  ///< L, along h
  double width = 0.1;   ///< W, along local x
  double height = 0.1;  ///< H, along local y
  int elements = 1;     ///< nz, along the axis
  int across_x = 1;     ///< nx
  int across_y = 1;     ///< ny
  double h0 = 0.0;      ///< material coordinate of the head face
  /// Optional explicit material coordinates of the node layers (strictly increasing, first =
  /// h0, last = h0 + length, elements + 1 entries); empty: uniform layers.
  std::vector<double> layer_h;
  Placement placement;
  /// Throws ale::InvalidArgument naming the bad field.
  void Validate() const;
};

class BoxMesh {
 public:
  explicit BoxMesh(const BoxMeshSpec& spec);

  const BoxMeshSpec& spec() const { return spec_; }
  int nx() const { return spec_.across_x; }
  int ny() const { return spec_.across_y; }
  int num_layers() const { return static_cast<int>(layer_h_.size()); }
  int nodes_per_layer() const { return (nx() + 1) * (ny() + 1); }
  int num_nodes() const { return num_layers() * nodes_per_layer(); }
  int num_elements() const { return (num_layers() - 1) * nx() * ny(); }
  int num_coordinates() const { return 12 * num_nodes() + num_layers(); }
  double element_a() const { return spec_.width / nx(); }
  double element_b() const { return spec_.height / ny(); }

  /// Node index of grid point (ix, iy) in layer l.
  int node(int ix, int iy, int layer) const { return layer * nodes_per_layer() + iy * (nx() + 1) + ix; }
  int layer_of_node(int n) const { return n / nodes_per_layer(); }
  /// Coordinate index of component k (0..11) of node n; of the material coordinate of layer l.
  int node_coordinate(int n, int k) const { return 12 * n + k; }
  int layer_coordinate(int l) const { return 12 * num_nodes() + l; }

  /// The 8 nodes of element e in the parent order of shape_functions.hpp, and its 2 layers.
  std::array<int, 8> element_nodes(int e) const;
  std::array<int, 2> element_layers(int e) const;
  /// The 98 coordinate indices of element e (96 nodal, then h1, h2).
  std::array<int, 98> element_coordinates(int e) const;
  /// Element index from grid cell (ix, iy, iz).
  int element(int ix, int iy, int iz) const { return (iz * ny() + iy) * nx() + ix; }

  /// Reference material coordinate of each layer.
  const std::vector<double>& layer_h() const { return layer_h_; }

  /// Coordinates of the undeformed, placed body (positions, slopes = columns of R, layer h).
  Eigen::VectorXd ReferenceCoordinates() const;

  /// Nodes of the head (first layer) or tail (last layer) face.
  std::vector<int> LayerNodes(int layer) const;

  /// Element containing material point (x, y) of the section in axial cell iz, and its (ξ, η).
  void LocateInSection(double x, double y, int* ix, int* iy, double* xi, double* eta) const;

 private:
  BoxMeshSpec spec_;
  std::vector<double> layer_h_;
};

}  // namespace ale
