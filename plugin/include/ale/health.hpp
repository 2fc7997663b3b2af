// Health of a model's state: non-finite coordinates or velocities, and inverted elements
// (det F ≤ 0 at a Gauss point, F = ∂r/∂(x, y, h): the element is turned inside out, and the
// St. Venant–Kirchhoff energy, which stays bounded under inversion, no longer describes a solid).
// The integrators ask for it through DaeSystem::DiagnoseState after every accepted step and
// after a failed one, so that a failure names the time, the element and the cause.
#pragma once

#include <string>

#include "ale/model.hpp"

namespace ale {

struct HealthIssue {
  enum class Cause { kNone, kNonFiniteCoordinate, kNonFiniteVelocity, kInvertedElement };
  Cause cause = Cause::kNone;
  int body = -1;
  int element = -1;     ///< element of the body (−1 if not element-specific)
  int coordinate = -1;  ///< global coordinate (non-finite causes)
  Vec3 point = Vec3::Zero();  ///< material point (x, y, h) of the inverted Gauss point
  double value = 0.0;   ///< the offending value (det F, or the non-finite entry)
  bool ok() const { return cause == Cause::kNone; }
  /// "at t = …: body 0 element 3 is inverted: det F = -0.12 at material point (…)"; empty if ok.
  std::string Describe(double t) const;
};

/// Short name of a cause: "ok", "non-finite coordinate", "non-finite velocity", "inverted element".
const char* CauseName(HealthIssue::Cause c);

/// The first problem of the model's current state (q(), v()): non-finite entries first, then
/// det F at points³ Gauss points of every element (points in 1..10). Throws InvalidArgument
/// for a bad `points`.
HealthIssue CheckHealth(const Model& m, int points = 2);

}  // namespace ale
