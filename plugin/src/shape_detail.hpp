// Element shape data from parent-basis values, templated on the scalar type of the element
// length c (double, or detail::Dual to obtain ∂/∂c at fixed ζ exactly). Private header.
//
// At a fixed material point h the isoparametric coordinate moves with h1, h2 (notes §3):
//   ζ_j := ∂ζ/∂h_j = (ζ−1)/c (j = h1), −(1+ζ)/c (j = h2);   c_j := ∂c/∂h_j = −1, +1.
// With S_A = σ_A(c) n_A (σ = 1, a, b, c by kind; σ' = 1 for the h-slope kind, else 0):
//   S,hj     = σ n,ζ ζ_j + σ' n c_j
//   S,hj,hk  = σ [n,ζζ ζ_j ζ_k − n,ζ (c_j ζ_k + ζ_j c_k)/c] + σ' n,ζ (ζ_j c_k + ζ_k c_j)
// (∂ζ_j/∂ζ = −c_j/c, ∂ζ_j/∂c = −ζ_j/c). Spatial derivatives D = ∂S/∂(x,y,h) follow the same rule.
#pragma once

#include <array>

#include "ale/shape_functions.hpp"

namespace ale::detail {

template <class T>
struct ShapeAt {
  std::array<T, 32> S;
  std::array<std::array<T, 3>, 32> D;
  std::array<std::array<T, 32>, 2> S_h;
  std::array<std::array<T, 32>, 3> S_hh;  // pairs (00), (01), (11)
  std::array<std::array<std::array<T, 3>, 32>, 2> D_h;
};

/// Fills `out` at parent point with ζ-coordinate `zeta`; `need_h` = false skips the h-derivatives.
template <class T>
void EvaluateShapeAt(const ParentBasis& p, double a, double b, const T& c, double zeta, bool need_h, ShapeAt<T>* out) {
  const T inv_c = T(1.0) / c;
  const T zj[2] = {(zeta - 1.0) * inv_c, -(1.0 + zeta) * inv_c};
  const double cj[2] = {-1.0, 1.0};
  const double two_a = 2.0 / a, two_b = 2.0 / b;
  for (int A = 0; A < 32; ++A) {
    const int kind = A % 4;
    const T sigma = kind == 0 ? T(1.0) : kind == 1 ? T(a) : kind == 2 ? T(b) : c;
    const double dsig = kind == 3 ? 1.0 : 0.0;
    const T tau = kind == 3 ? T(2.0) : T(2.0) * sigma * inv_c;            // (2/c) σ
    const T dtau = kind == 3 ? T(0.0) : T(-2.0) * sigma * inv_c * inv_c;  // d/dc of (2/c) σ
    out->S[A] = sigma * p.n[A];
    out->D[A][0] = two_a * sigma * p.n_xi[A];
    out->D[A][1] = two_b * sigma * p.n_eta[A];
    out->D[A][2] = tau * p.n_zeta[A];
    if (!need_h) continue;
    for (int j = 0; j < 2; ++j) {
      out->S_h[j][A] = sigma * p.n_zeta[A] * zj[j] + T(dsig * p.n[A] * cj[j]);
      out->D_h[j][A][0] = two_a * (sigma * p.n_xi_zeta[A] * zj[j] + T(dsig * p.n_xi[A] * cj[j]));
      out->D_h[j][A][1] = two_b * (sigma * p.n_eta_zeta[A] * zj[j] + T(dsig * p.n_eta[A] * cj[j]));
      out->D_h[j][A][2] = tau * p.n_zeta_zeta[A] * zj[j] + dtau * p.n_zeta[A] * cj[j];
    }
    for (int j = 0; j < 2; ++j) {
      for (int k = j; k < 2; ++k) {
        out->S_hh[j + k][A] =
            sigma * (p.n_zeta_zeta[A] * zj[j] * zj[k] - p.n_zeta[A] * (cj[j] * zj[k] + zj[j] * cj[k]) * inv_c) +
            dsig * p.n_zeta[A] * (zj[j] * cj[k] + zj[k] * cj[j]);
      }
    }
  }
}

}  // namespace ale::detail
