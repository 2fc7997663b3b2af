// Readable numbers for legends, colour bars and grids: "nice" round steps (1, 2, 2.5, 5 × 10^k;
// Heckbert, "Nice numbers for graph labels", Graphics Gems 1990) and SI-prefixed units, so a
// colour bar reads "0 … 70 [MPa]" instead of "3.86e-06 … 6.23e+07 [Pa]". Plain arithmetic: no GL,
// no physics.
#pragma once

#include <string>
#include <vector>

namespace ale::render {

/// The nice number (1, 2, 2.5 or 5 × 10^k) nearest to x > 0 (`round`) or the smallest one ≥ x.
double NiceNumber(double x, bool round);

/// Ticks of an axis covering [lo, hi]: nice ends (lo rounded down, hi up to a multiple of the
/// step) and about `count` steps between them. A degenerate range (lo == hi) is widened around it.
struct Ticks {
  double lo = 0, hi = 1, step = 0.25;
  std::vector<double> values;  ///< lo, lo + step, ..., hi
};
Ticks NiceTicks(double lo, double hi, int count = 5);

/// A unit with an SI prefix chosen so that `magnitude` (the largest |value| shown) reads in
/// [1, 1000): {factor, unit} with value × factor in the prefixed unit, e.g. (6.2e7, "Pa") →
/// {1e-6, "MPa"}, (0.005, "m") → {1e3, "mm"}. Dimensionless ("-" or "") and units that take no
/// prefix ("rad", "1/s") get a power of ten instead: (0.004, "-") → {1e3, "1e-3"}.
struct UnitScale {
  double factor = 1;
  std::string unit;
};
UnitScale ChooseUnitScale(double magnitude, const std::string& unit);

/// A tick value in few characters: "%.4g" with "-0" written "0" and round-off below step/1e6 dropped.
std::string FormatTick(double v, double step);

}  // namespace ale::render
