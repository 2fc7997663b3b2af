// Shape functions of the 8-node ALE–ANCF solid element (seed Eq. 3).
//
// Parent functions n_A(ξ,η,ζ) on [-1,1]^3; the element's functions are S_A = σ_A n_A with
// σ_A = 1 (position), a (x-slope), b (y-slope) or c = h2 − h1 (h-slope). Node order
// (ξ,η,ζ): (−,−,−) (+,−,−) (+,+,−) (−,+,−) (−,−,+) (+,−,+) (+,+,+) (−,+,+).
#pragma once

#include <array>

#include "ale/types.hpp"

namespace ale {

/// Parametric coordinates (±1) of node `i` (0..7).
std::array<double, 3> NodeParametric(int node);

/// Kind of shape function A: 0 position, 1 x-slope, 2 y-slope, 3 h-slope (A % 4).
constexpr int ShapeKind(int A) { return A % 4; }

/// Parent functions and the parametric derivatives the element needs, at one point.
struct ParentBasis {
  std::array<double, 32> n{}, n_xi{}, n_eta{}, n_zeta{};
  std::array<double, 32> n_xi_zeta{}, n_eta_zeta{}, n_zeta_zeta{};
  std::array<double, 32> n_xi_xi{}, n_eta_eta{}, n_xi_eta{};  ///< for tests of the interpolation conditions
};

/// Evaluates the 32 parent functions and their derivatives at (ξ, η, ζ).
ParentBasis EvaluateParentBasis(double xi, double eta, double zeta);

/// The element's shape functions at a fixed material point (x, y, h) of an element
/// [0,a] x [0,b] x [h1,h2]: values, spatial derivatives, and derivatives with respect to
/// the material coordinates h1, h2 at that fixed material point (first and second).
struct MaterialPointShape {
  Vec32 S;                 ///< S_A
  Mat32x3 D;               ///< ∂S_A/∂(x, y, h)
  std::array<Vec32, 2> S_h;         ///< ∂S_A/∂h_j          (j = 0 ↔ h1, 1 ↔ h2)
  std::array<Vec32, 3> S_hh;        ///< ∂²S_A/∂h_j∂h_k for (j,k) = (1,1), (1,2), (2,2)
  std::array<Mat32x3, 2> D_h;       ///< ∂D/∂h_j at the fixed material point
};

/// Shape data at material point (x, y, h); throws ale::InvalidArgument for a, b ≤ 0 or h2 ≤ h1.
MaterialPointShape EvaluateShape(double a, double b, double h1, double h2, double x, double y, double h);

/// Index into S_hh for the pair (j, k), j, k ∈ {0, 1}.
constexpr int PairIndex(int j, int k) { return j + k; }

}  // namespace ale
