// Sampling a body of an ale::Model for drawing and post-processing: its boundary faces on an
// n × n grid per element face, its element edges as polylines, and a sub-grid of linear
// hexahedra per element (ParaView). Fields at every sample point, from the element's own
// interpolation (each sample lies strictly inside its element, so element-wise discontinuous
// fields such as the stress are not mixed across element boundaries):
//   von_mises     von Mises equivalent of the Cauchy stress σ = J⁻¹ F S Fᵀ, S = λ tr(E) I + 2μ E
//                 (St. Venant–Kirchhoff, seed Eq. 12), E = ½(FᵀF − I) the Green strain (Eq. 13) [Pa]
//   axial_strain  Green strain along the axial material direction, E_hh [-]
//   displacement  |r(X) − r_ref(X)|, r_ref the undeformed placement of the material point [m]
// No GL, no Simbody: plain arrays a renderer or a file writer maps.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "ale/mesh.hpp"
#include "ale/material.hpp"
#include "ale/types.hpp"

namespace ale {

class Model;

enum class SampleField { kVonMises = 0, kAxialStrain = 1, kDisplacement = 2 };
constexpr int kNumSampleFields = 3;
/// "von_mises", "axial_strain", "displacement".
const char* SampleFieldName(SampleField f);
/// "Pa", "-", "m".
const char* SampleFieldUnit(SampleField f);
/// Inverse of SampleFieldName; throws ale::InvalidArgument naming the value and the choices.
SampleField ParseSampleField(const std::string& name);

struct SamplingOptions {
  int face_resolution = 10;   ///< n: quads per face edge ((n+1)² points per face), 1..200
  int volume_resolution = 0;  ///< m: hexahedra per element edge for the volume grid (0: none), 0..50
  bool edges = true;          ///< element edges as polylines
  /// The undeformed placement displacements are measured from; null: the body's mesh placement.
  /// (A beam flowing out of a hub passes its own material through a fixed exit: its scene
  /// passes the placement of the undeformed beam at the current flow.)
  const Placement* reference = nullptr;
  void Validate() const;  ///< throws ale::InvalidArgument naming the bad option
};

/// Points with their fields: position (current), reference position, outward unit normal
/// (surface points only), and the kNumSampleFields field values.
struct SamplePoints {
  std::vector<Vec3> position, reference, normal;
  std::array<std::vector<double>, kNumSampleFields> field;
  std::size_t size() const { return position.size(); }
};

struct BodySampling {
  SamplePoints surface;                        ///< boundary-face grid points
  std::vector<std::array<int, 3>> triangles;   ///< into surface, two per grid quad
  std::vector<std::vector<Vec3>> edges;        ///< element edges on the boundary (current positions)
  SamplePoints volume;                         ///< sub-grid points (no normals)
  std::vector<std::array<int, 8>> hexahedra;   ///< into volume, VTK_HEXAHEDRON node order
};

/// Samples body `body` of `m` at its current state. Throws ale::InvalidArgument for bad options.
BodySampling SampleBody(const Model& m, int body, const SamplingOptions& options = {});

/// The fields at material point X from the position gradient G = ∂r/∂(x, y, h) and the
/// displacement vector u (used by SampleBody; exposed for tests).
std::array<double, kNumSampleFields> CalcSampleFields(const Mat3& G, const Vec3& u, double lambda, double mu);
/// The same with the stress of an element's law (ElementOptions::locking, material.hpp).
std::array<double, kNumSampleFields> CalcSampleFields(const Mat3& G, const Vec3& u, const ElasticLaw& law);

}  // namespace ale
