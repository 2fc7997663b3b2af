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

/// Appends the sampling's surface as a lit mesh coloured by `field` over [lo, hi] and, if it has
/// them, its element edges as dark polylines.
void AddToSnapshot(const BodySampling& s, SampleField field, double lo, double hi, render::Snapshot* snap);

/// The volume sub-grids of the samplings as one hexahedral grid: points at the current positions,
/// point arrays "reference" and "displacement" (vectors) and every field.
render::HexGrid MakeHexGrid(const std::vector<BodySampling>& s);

}  // namespace ale::scenes
