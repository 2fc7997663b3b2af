#include "ale/material.hpp"

#include <cmath>

#include "ale/errors.hpp"

namespace ale {

void Material::Validate() const {
  ThrowIfNotPositive("ale::Material", "E", E);
  ThrowIfNotPositive("ale::Material", "rho", rho);
  ThrowIfNotFinite("ale::Material", "nu", nu);
  ThrowIfNot(nu > -1.0 && nu < 0.5, "ale::Material", "nu", nu,
             "must lie in (-1, 0.5) (0.5 is incompressible: λ would be infinite)");
}

}  // namespace ale
