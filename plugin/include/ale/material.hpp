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

/// Locking remedy of the solid element in bending (ElementOptions::locking; docs/locking.md).
/// With ν > 0 the isotropic law couples the axial strain E_hh to the transverse strains E_xx,
/// E_yy; wherever the element cannot contract freely across its section (a clamped or held face,
/// and within a coarse element whose strain field is too poor to follow the Poisson contraction
/// of a varying curvature) that coupling stiffens bending by up to 1/(1 − ν²).
enum class Locking {
  kNone,       ///< isotropic St. Venant–Kirchhoff (the paper's element, Chrono's ChElementHexaANCF_3843)
  /// Poisson-decoupled law: the axial normal strain E_hh carries Young's modulus alone and no
  /// Poisson coupling, the cross-section (E_xx, E_yy, shear) keeps the isotropic plane-stress law:
  ///   S = 2μE + λ_t (E_xx + E_yy) (e_x⊗e_x + e_y⊗e_y) + 2μν E_hh e_h⊗e_h,  λ_t = 2λμ/(λ + 2μ),
  /// so S_hh = E·E_hh (2μ(1 + ν) = E) whatever the section does: the beam's E·A and E·I exactly.
  /// Equal to kNone at ν = 0. Same kinematics, coordinates and cost structure.
  kDecoupled,
};

/// The normal-stress coefficients of the law of Locking `l` for material m (St. Venant–Kirchhoff
/// in the Green strain E):
///   decoupled = false:  S = 2μE + λ tr(E) I
///   decoupled = true:   S = 2μE + λ_t (E_xx + E_yy) P_t + κ_h E_hh e_h⊗e_h,  P_t = diag(1, 1, 0)
/// W = μ E:E + ½λ tr(E)²  or  μ E:E + ½λ_t (E_xx + E_yy)² + ½κ_h E_hh². Locking::kDecoupled at
/// ν = 0 is the isotropic law itself (decoupled = false), bit for bit.
struct ElasticLaw {
  bool decoupled = false;
  double mu = 0.0, lambda = 0.0;       ///< μ and λ (isotropic)
  double lambda_t = 0.0, kappa_h = 0.0;  ///< λ_t = 2λμ/(λ + 2μ), κ_h = 2μν (decoupled)
  static ElasticLaw Of(const Material& m, Locking l) {
    ElasticLaw w;
    w.mu = m.Mu();
    w.lambda = m.Lambda();
    w.decoupled = l == Locking::kDecoupled && m.nu != 0.0;
    if (w.decoupled) {
      w.lambda_t = 2.0 * w.lambda * w.mu / (w.lambda + 2.0 * w.mu);
      w.kappa_h = 2.0 * w.mu * m.nu;
    }
    return w;
  }
};

}  // namespace ale
