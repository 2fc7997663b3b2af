// Nice numbers and SI prefixes for legends (scale.hpp).
#include "ale/render/scale.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace ale::render {

double NiceNumber(double x, bool round) {
  if (!(x > 0) || !std::isfinite(x)) return 1;
  const double e = std::floor(std::log10(x));
  const double p = std::pow(10.0, e);
  const double f = x / p;  // in [1, 10)
  double n;
  if (round) {
    n = f < 1.5 ? 1 : f < 2.25 ? 2 : f < 3.5 ? 2.5 : f < 7.5 ? 5 : 10;
  } else {
    n = f <= 1 ? 1 : f <= 2 ? 2 : f <= 2.5 ? 2.5 : f <= 5 ? 5 : 10;
  }
  return n * p;
}

Ticks NiceTicks(double lo, double hi, int count) {
  Ticks t;
  if (!std::isfinite(lo) || !std::isfinite(hi)) lo = 0, hi = 1;
  if (lo > hi) std::swap(lo, hi);
  if (hi - lo <= 1e-12 * std::max(std::abs(lo), std::abs(hi))) {  // one value: a range around it
    const double w = lo != 0 ? 0.1 * std::abs(lo) : 1.0;
    lo -= w;
    hi += w;
  }
  count = std::max(count, 1);
  t.step = NiceNumber((hi - lo) / count, true);
  // The rounded step may leave more than count + 2 intervals: take the next larger nice step.
  for (int k = 0; k < 4; ++k) {
    t.lo = std::floor(lo / t.step + 1e-9) * t.step;
    t.hi = std::ceil(hi / t.step - 1e-9) * t.step;
    if ((t.hi - t.lo) / t.step <= count + 2.5) break;
    t.step = NiceNumber(t.step * 1.01, false);
  }
  const int n = static_cast<int>(std::lround((t.hi - t.lo) / t.step));
  for (int i = 0; i <= n; ++i) {
    double v = t.lo + i * t.step;
    if (std::abs(v) < 1e-9 * t.step) v = 0;
    t.values.push_back(v);
  }
  t.hi = t.values.back();
  return t;
}

UnitScale ChooseUnitScale(double magnitude, const std::string& unit) {
  UnitScale s{1, unit};
  if (!(magnitude > 0) || !std::isfinite(magnitude)) return s;
  int e3 = static_cast<int>(std::floor(std::log10(magnitude) / 3.0)) * 3;  // magnitude / 10^e3 in [1, 1000)
  const bool dimensionless = unit.empty() || unit == "-";
  const bool prefixable = !dimensionless && unit.find_first_of("/ ^") == std::string::npos && unit != "rad" &&
                          unit != "deg" && unit != "s" && unit != "kg";  // "ms" of time would read oddly; "kg" is prefixed
  if (prefixable) {
    e3 = std::clamp(e3, -9, 9);
    static const char* kPrefix[] = {"n", "u", "m", "", "k", "M", "G"};
    s.factor = std::pow(10.0, -e3);
    s.unit = std::string(kPrefix[e3 / 3 + 3]) + unit;
    return s;
  }
  if (e3 == 0) return s;  // plain numbers in [1, 1000)
  // A power of ten written into the unit: values × factor are in units of 10^e3.
  s.factor = std::pow(10.0, -e3);
  char b[32];
  std::snprintf(b, sizeof b, "1e%d", e3);
  s.unit = dimensionless ? std::string(b) : std::string(b) + " " + unit;
  return s;
}

std::string FormatTick(double v, double step) {
  if (std::abs(v) < 1e-6 * std::abs(step)) v = 0;
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

}  // namespace ale::render
