// The conservative remap of a boundary-element merge (VariableLengthBody::Merge). Private.
//
// Patch: the three elements next to the exit, [h_k, h_exit] with k = n − 3, which become two
// ([h_k, h_{k+1}] and the merged [h_{k+1}, h_exit]). The layer h_k stays as it is (it is shared
// with the rest of the body); the unknowns are every coordinate of the layer h_{k+1} and the
// exit layer's axial slopes (its positions and in-face slopes are held by the exit). The old
// field is sampled at Gauss points of each old element (4 per direction: the products of old
// and new fields are polynomials of degree ≤ 6 per direction on each old element, so the sums
// are exact integrals), then, on the new mesh:
//   positions   min ½ Σ dV ΔE : C : ΔE, ΔE = sym(F_oldᵀ (F − F_old)) (F = ∂r/∂X): the strain
//               energy of the difference field, linearised at the old state, with the material's
//               elasticity C, plus 1e-9 μ/ℓ² Σ dV |r − r_old|² for definiteness (ℓ the merged length)
//   velocities  min Σ w |ṙ − ṙ_old|²  s.t.  Σ w ṙ = Σ w ṙ_old,  Σ w (r − p) × ṙ = Σ w (r_old − p) × ṙ_old
//               (w = ρ dV: mass-weighted; the patch's linear momentum and angular momentum about
//               the exit p kept exactly — the rest of the body is untouched)
//   energy      the momentum-free part d of the patch velocity (the A-orthogonal projection of
//               the kinetic-energy gradient onto the constraints' null space) scaled by 1 + τ,
//               τ = −1 + √(1 + 2δ/κ), κ = dᵀ A d, δ = E_before − E_after: the smallest change in
//               the mass norm that restores the total energy with both momenta kept
//   history     the integrator's accelerations and pseudo-accelerations: those of the surviving
//               coordinates (Model::RemeshBody keeps them).
#pragma once

#include <vector>

#include "ale/model.hpp"

namespace ale::detail {

class MergePatch {
 public:
  /// Samples the old field of `body` over elements first .. first + 2 (before the remesh).
  MergePatch(const Model& model, int body, int first);
  /// After the remesh (the layer first + 2 removed): projects the samples onto the new patch and
  /// restores the energy e_target [J] (E_kin + E_strain + E_grav + loads of the whole model) when
  /// a modest change of the patch's deformation velocity can.
  void Remap(Model* model, const Vec3& about, double e_target) const;

 private:
  struct Sample {
    Vec3 X;      // material point
    double w;    // ρ dV
    Vec3 r, rd;  // position and material velocity
    Mat3 F;      // ∂r/∂(x, y, h)
  };
  int body_, first_;
  std::vector<Sample> samples_;
};

}  // namespace ale::detail
