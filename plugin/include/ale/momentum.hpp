// Linear and angular momentum of the flexible bodies of a Model, by Gauss quadrature over each
// element's material domain (the reference box: dV = dx dy dh):
//   p = ∫ ρ ṙ dV,   L_O = ∫ ρ (r − O) × ṙ dV,
// with ṙ the material velocity (nodal rates plus the material-coordinate terms of ALE elements).
// The integrands are polynomials of degree ≤ 7 per direction for fixed-length elements, so 4
// Gauss points per direction integrate them exactly.
#pragma once

#include "ale/model.hpp"

namespace ale {

Vec3 CalcLinearMomentum(const Model& model);
Vec3 CalcAngularMomentum(const Model& model, const Vec3& about);

}  // namespace ale
