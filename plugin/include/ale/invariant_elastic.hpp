// Invariant-tensor ("pre-integration") elastic force and Jacobian of the fixed-length element
// (seed Eq. 14, Appendix A.1), written over the 32 shape functions instead of the 96 coordinates.
//
// With e the 3 x 32 matrix of nodal vectors and D(X) = ∂S/∂X (32 x 3), F = e D and
//   FᵀF = Dᵀ Γ D,   Γ = eᵀe  (32 x 32 symmetric, 528 unique entries).
// The Green strain is affine in Γ, so the St. Venant–Kirchhoff energy is a quadratic form in Γ:
//   U = ½ Σ_{AB,CD} ΔΓ_AB 𝕂_{AB,CD} ΔΓ_CD,   ΔΓ = Γ − Γ0,
//   𝕂_{AB,CD} = ∫ [ λ/4 P_AB P_CD + μ/4 (P_AC P_BD + P_AD P_BC) ] dV,   P = D Dᵀ,
// where Γ0 is the Gram matrix of the undeformed box (F = I there, so U is exactly a quadratic
// form in ΔΓ: this is the paper's K1..K5 with the linear term and the constant folded into Γ0).
// 𝕂 (528 x 528, symmetric in A↔B, C↔D and (AB)↔(CD)) is integrated once per (a, b, c, λ, μ).
//   G := ∂U/∂Γ = 𝕂 : (ΔΓ + β Γ̇)          (Γ̇ = ėᵀe + eᵀė, Kelvin–Voigt S = C:(E + βĖ))
//   F^e = 2 e G                             (3 x 32, i.e. the 96-vector q-layout of types.hpp)
//   K_{iA,jD} = 2 G_AD δ_ij + 4 Σ_{B,E} e_iB 𝕂_{AB,DE} (e + βė)_jE
//   R_{iA,jD} = ∂F^e_iA/∂ė_jD = 4β Σ_{B,E} e_iB 𝕂_{AB,DE} e_jE
// Nodal positions are centred (the mean of the 8 position vectors is subtracted) before Γ is
// formed: U is translation invariant (the position functions sum to 1), and centring keeps Γ of
// the size of the element, so ΔΓ carries no cancellation from the distance to the origin.
//
// Exactness: the shape functions are cubic in each parametric direction (seed Eq. 3), so
// D is of degree ≤ 3 per direction, FᵀF ≤ 6 and the energy density (quadratic in E) ≤ 12 per
// direction (the force and tangent integrands F S Dᵀ etc. too). Gauss–Legendre with n points is
// exact to degree 2n − 1, so n = 7 (343 points) is the smallest exact rule: kExactQuadrature.
// With n = 7 (or more) this path equals Gauss quadrature of the same element at 7 points to
// round-off. A smaller `points` gives the tensors of that (inexact) rule.
#pragma once

#include <cstddef>
#include <memory>

#include "ale/material.hpp"
#include "ale/types.hpp"

namespace ale {
namespace detail {
struct KernelAccess;  // the elastic kernels (plugin/src/element_kernels.hpp)
}

class InvariantElastic {
 public:
  static constexpr int kPairs = 528;           ///< unique entries of a symmetric 32 x 32 matrix
  static constexpr int kExactQuadrature = 7;   ///< Gauss points per direction that integrate exactly

  /// Packed index of the unordered pair {A, B}: p = L(L+1)/2 + S, L = max(A,B), S = min(A,B).
  static constexpr int PackedPair(int A, int B) {
    return A >= B ? A * (A + 1) / 2 + B : B * (B + 1) / 2 + A;
  }

  /// Integrates 𝕂 for the box a × b × c and material m with `points` Gauss points per direction
  /// (1..10). Throws ale::InvalidArgument for a, b, c ≤ 0, an invalid material or bad `points`.
  /// Cost: ≈ 45 M multiply-adds (≈ 3 ms) at the default 7 points, once per element length.
  /// `locking` selects the law (material.hpp): kDecoupled splits the λ term into λ_t over the
  /// section's normal strains and κ_h on E_hh, one more rank update of the same blocks; every
  /// kernel below is unchanged, so force and tangent cost the same.
  InvariantElastic(double a, double b, double c, const Material& m, int points = kExactQuadrature,
                   Locking locking = Locking::kNone);
  ~InvariantElastic();
  InvariantElastic(InvariantElastic&&) noexcept;
  InvariantElastic& operator=(InvariantElastic&&) noexcept;
  InvariantElastic(const InvariantElastic&) = delete;
  InvariantElastic& operator=(const InvariantElastic&) = delete;

  /// F^e = ∂U/∂q_e (96 rows, q-layout). With e_dot non-null and beta ≠ 0 the Kelvin–Voigt stress
  /// S = C:(E + βĖ) is used; otherwise the purely elastic one. No heap allocation.
  /// `energy` (may be null): U(e), from the same Gram matrix and stress as the force without
  /// damping (equal to CalcEnergy(e) bit for bit, 528 multiply-adds more), computed apart with it.
  void CalcForce(const Mat3x32& e, const Mat3x32* e_dot, double beta, Vec96* f, double* energy = nullptr) const;

  /// F^e, K = ∂F^e/∂q_e and (if R non-null) R = ∂F^e/∂q̇_e; R is zero when damping is off
  /// (e_dot null or beta = 0). K is exactly symmetric without damping, R always. f or K may be
  /// null (skipped). No heap allocation after the first call on a thread (per-thread scratch of
  /// ≈ 0.56 MB, allocated once).
  ///
  /// `de` (may be null): the last Newton increment of e, for the mixed-stress ("MIP") Newton of
  /// Magisano, Leonetti & Garcea (CMAME 2017): the geometric part 2 G δ_ij of K then uses the
  /// stress of the *linearised* strain, G* = 𝕂 : (ΔΓ − deᵀde), instead of G = 𝕂 : ΔΓ, so the
  /// spurious stretch that a linear increment of a rotating element produces (deᵀde) does not
  /// enter the tangent. F^e, R and the material part of K are unchanged.
  void CalcForceAndTangent(const Mat3x32& e, const Mat3x32* e_dot, double beta, Vec96* f, Mat96* K,
                           Mat96* R, const Mat3x32* de = nullptr) const;

  /// Strain energy U = ∫ (λ/2 (tr E)² + μ E:E) dV (no damping term).
  double CalcEnergy(const Mat3x32& e) const;

  /// Bytes held by this object (the tensor dominates: 35,072 doubles ≈ 281 KB, see the .cpp:
  /// 𝕂 is block diagonal in a reflection-symmetry-adapted basis).
  size_t MemoryBytes() const;

  double a() const { return a_; }
  double b() const { return b_; }
  double c() const { return c_; }
  int points() const { return points_; }
  Locking locking() const { return locking_; }
  double lambda() const { return lambda_; }
  double mu() const { return mu_; }

  /// 𝕂_{pq} in the nodal basis for packed pair indices p = PackedPair(A,B), q = PackedPair(C,D)
  /// (0..527), i.e. ∫ λ/4 P_AB P_CD + μ/4 (P_AC P_BD + P_AD P_BC) dV. Slow (reconstructed from the
  /// stored blocks); for tests.
  double TensorEntry(int p, int q) const;

 private:
  friend struct detail::KernelAccess;
  struct Impl;
  double a_, b_, c_, lambda_, mu_;
  int points_;
  Locking locking_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ale
