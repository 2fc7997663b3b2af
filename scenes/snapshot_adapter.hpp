// Thin adapter from the plug-in's body sampling (ale/surface_sampling.hpp) to the renderer's
// neutral snapshot and to ParaView hexahedra: colours from the field, edges as dark lines.
#pragma once

#include <vector>

#include "ale/render/snapshot.hpp"
#include "ale/render/vtk_output.hpp"
#include "ale/surface_sampling.hpp"

namespace ale::scenes {

/// Smallest and largest value of `field` on the surfaces of the samplings (false if none).
bool FieldExtent(const std::vector<BodySampling>& s, SampleField field, double* lo, double* hi);

/// A robust extent: the `fraction` and 1 − `fraction` quantiles of the finite values of `field`
/// on the surfaces (fraction = 0: FieldExtent), so a few extreme samples (a stress peak at a
/// clamp's corner) do not squeeze every other colour into one end of the bar. False if none.
bool FieldQuantiles(const std::vector<BodySampling>& s, SampleField field, double fraction, double* lo, double* hi);

/// Appends the sampling's surface as a lit mesh coloured by `field` over [lo, hi] and, if it has
/// them, its element edges as dark polylines. `warp` ≠ 1 draws every point at
/// r_ref + warp (r − r_ref), the displacement from the sampling's reference placement scaled
/// (ParaView's "warp by vector"), with normals of the warped surface.
void AddToSnapshot(const BodySampling& s, SampleField field, double lo, double hi, render::Snapshot* snap,
                   double warp = 1.0);

/// The rotation R of the best rigid fit r ≈ R r_ref + c of the surface points to their reference
/// (Kabsch: the polar factor of the cross-covariance), e.g. a spinning hub's rotation for a beam
/// clamped to it. False if the points do not determine it (fewer than 3, or collinear).
bool BestFitRotation(const std::vector<BodySampling>& s, Mat3* R);

/// The volume sub-grids of the samplings as one hexahedral grid: points at the current positions,
/// point arrays "reference" and "displacement" (vectors) and every field.
render::HexGrid MakeHexGrid(const std::vector<BodySampling>& s);

}  // namespace ale::scenes
