// Isotropic St. Venant–Kirchhoff material (seed Eq. 12) with optional Kelvin–Voigt damping.
#pragma once

namespace ale {

struct Material {
  double E = 0.0;    ///< Young's modulus [Pa]
  double nu = 0.0;   ///< Poisson's ratio, in (-1, 0.5)
  double rho = 0.0;  ///< density [kg/m^3]

  /// Lamé's first parameter λ = Eν/((1+ν)(1−2ν)).
  double Lambda() const { return E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)); }
  /// Shear modulus μ = E/(2(1+ν)).
  double Mu() const { return E / (2.0 * (1.0 + nu)); }

  /// Throws ale::InvalidArgument naming the parameter and value: E > 0, ρ > 0, −1 < ν < 0.5, all finite.
  void Validate() const;
};

}  // namespace ale
