// State transfer between two meshes of one variable-length body (boundary-element insertion and
// removal, seed §3, Fig. 2): the new model's node layers either continue a layer of the old one
// (all 12 nodal coordinates, the layer's material coordinate and their rates and integrator
// history copied) or are new; a new layer's nodes take positions, slopes, velocities,
// accelerations and pseudo-accelerations from the old model's current interpolation at their
// material points (seed §3: the new node's coordinates follow from the shape functions).
#pragma once

#include <vector>

#include "ale/model.hpp"

namespace ale {

struct TransferHistory {
  Eigen::VectorXd qdd;       ///< accelerations, global layout
  Eigen::VectorXd a_pseudo;  ///< the integrator's pseudo-accelerations, global layout
};

/// Fills body `body` of `to` from body `body` of `from`. `layer_source[l]` is the layer of `from`
/// that layer l of `to` continues, or −1 for a new layer (which keeps the material coordinate
/// `to` has, at rest: ḣ = 0). Both bodies must have the same section mesh (nx, ny, width,
/// height). Other bodies are copied when their layouts agree. Returns the history of `to`.
/// Throws InvalidArgument naming what does not match.
TransferHistory TransferBodyState(const Model& from, const TransferHistory& from_history, int body,
                                  const std::vector<int>& layer_source, Model* to);

/// Merges leave the surviving nodes describing the old two-element field only approximately; in
/// the stiff axial direction a ~1e-5 m mismatch is a strain-energy spike. This removes it: a few
/// Newton iterations of statics (zero velocities and accelerations in the residual) on the global
/// coordinates `coords` only (each must be a free coordinate), every other coordinate held —
/// the local, spurious strain goes, the global shape and all velocities stay.
/// Returns the number of iterations done (stops early when the update is below 1e-14 m).
int RelaxCoordinates(Model* model, double t, const std::vector<int>& coords, int max_iterations = 3);

}  // namespace ale
