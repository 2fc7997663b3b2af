// Viridis (matplotlib's default map, van der Walt & Smith 2015) at 9 control points, linear in between.
#include "ale/render/colormap.hpp"

#include <cmath>

namespace ale::render {

Rgb MapColor(double s) {
  static constexpr float kViridis[9][3] = {
      {0.267f, 0.005f, 0.329f}, {0.283f, 0.141f, 0.458f}, {0.254f, 0.265f, 0.530f},
      {0.207f, 0.372f, 0.553f}, {0.164f, 0.471f, 0.558f}, {0.128f, 0.567f, 0.551f},
      {0.135f, 0.659f, 0.518f}, {0.478f, 0.821f, 0.318f}, {0.993f, 0.906f, 0.144f}};
  if (std::isnan(s)) return {0.5f, 0.5f, 0.5f};
  s = s < 0 ? 0 : (s > 1 ? 1 : s);
  const double x = s * 8.0;
  const int i = x >= 8.0 ? 7 : static_cast<int>(x);
  const float f = static_cast<float>(x - i);
  Rgb c;
  for (int k = 0; k < 3; ++k) c[k] = kViridis[i][k] + f * (kViridis[i + 1][k] - kViridis[i][k]);
  return c;
}

Rgb MapColor(double v, double lo, double hi) {
  if (!(hi > lo)) return MapColor(0.5);
  return MapColor((v - lo) / (hi - lo));
}

}  // namespace ale::render
