// The colour map of field plots (viridis, perceptually uniform, readable in grey).
#pragma once

#include "ale/render/snapshot.hpp"

namespace ale::render {

/// Colour of s ∈ [0, 1] (clamped; NaN gives grey). s = 1 is the colour bar's top colour.
Rgb MapColor(double s);
/// Colour of value v in the range [lo, hi] (a degenerate range maps to the middle).
Rgb MapColor(double v, double lo, double hi);

}  // namespace ale::render
