// The 8-node ALE–ANCF solid element (seed Section 2): 96 nodal coordinates + h1, h2.
//
// Conventions (see types.hpp): e is the 3 x 32 matrix of nodal vectors (== q_e), the
// element occupies the material box [0,a] x [0,b] x [h1,h2] of a body whose undeformed
// shape is straight, c = h2 − h1. Signs follow the seed: M q̈ + F^e + F^a = Q, so F^e is
// the gradient of the strain energy (an "internal force" on the left-hand side).
//
// Two regimes:
//  * fixed length (h1, h2 constant, ḣ = 0): the conventional ANCF solid. All geometry is
//    precomputed once per length in a FixedLengthTables (shared between elements of the
//    same length); the mass matrix is constant; no ALE term is computed.
//  * ALE (the material coordinates move): the full 98-coordinate element: variable mass
//    matrix (Eq. 8), additional inertial force F^a (Eq. 10), elastic force rows for h1, h2
//    (Eq. 9) and every Jacobian, with respect to h1, h2 included.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "ale/material.hpp"
#include "ale/types.hpp"

namespace ale {

enum class ElasticPath {
  kQuadrature,  ///< Gauss quadrature with ElementOptions::quadrature points per direction
  kInvariant,   ///< pre-integrated invariant tensors (seed Eq. 14, Appendix A.1), exact integration
};

struct ElementOptions {
  /// Gauss points per direction of the quadrature path (1..10; 7 integrates the elastic terms
  /// exactly, 4 is the conventional choice of the ANCF literature). Elements whose material
  /// coordinates move always use the quadrature path.
  int quadrature = 4;
  /// Default: the invariant tensors, exact and measured fastest for force and tangent
  /// (docs/benchmarks/element_kernels.md).
  ElasticPath elastic_path = ElasticPath::kInvariant;
  /// Kelvin–Voigt (stiffness-proportional) damping time β [s]: S = C : (E + β Ė).
  double stiffness_damping = 0.0;
  /// Locking remedy (material.hpp, docs/locking.md); kNone keeps the paper's isotropic element.
  Locking locking = Locking::kNone;
  /// Throws ale::InvalidArgument naming the bad option and its value.
  void Validate() const;
};

class InvariantElastic;  // invariant_elastic.hpp
namespace detail {
struct KernelAccess;  // the elastic kernels (plugin/src/element_kernels.hpp)
}

/// Geometry of one element length c, computed once (seed: "time-invariant").
class FixedLengthTables {
 public:
  double c() const { return c_; }
  int num_points() const { return num_points_; }
  /// D_g = ∂S/∂(x,y,h) at every Gauss point, stacked: column 3g + k is ∂S/∂X_k at point g.
  const Eigen::MatrixXd& D() const { return D_; }
  /// Gauss weight × Jacobian (abc/8) of every point.
  const Eigen::VectorXd& weights() const { return w_; }
  /// Lower-triangle pair products Q_g(A,B) = D_A·D_B, packed (528 rows) × points: used by the tangent.
  const Eigen::MatrixXd& pair_products() const { return Q_; }
  /// Compact mass matrix M_c = ∫ρ S Sᵀ dV (32 x 32); the 96 x 96 one is M_c ⊗ I3 (Eq. 8).
  const Mat32& compact_mass() const { return M00_; }
  /// ∫ρ S dV (32): gravity Q = g ⊗ m0 (Eq. 11) and the mass moments.
  const Vec32& mass_moment() const { return m0_; }
  /// Invariant tensors (only when the element's path is kInvariant).
  const InvariantElastic* invariant() const { return invariant_.get(); }

 private:
  friend class SolidElement;
  friend struct detail::KernelAccess;
  double c_ = 0.0;
  int num_points_ = 0;
  Eigen::MatrixXd D_;
  Eigen::VectorXd w_;
  Eigen::MatrixXd Q_;
  /// D in point-vectorised layout for the force kernels: point blocks of 8 (np padded with zero
  /// entries), Dv_[((blk·3 + k)·32 + A)·8 + lane] = ∂S_A/∂X_k at point 8·blk + lane; wv_ padded weights.
  Eigen::VectorXd Dv_, wv_;
  Mat32 M00_;
  Vec32 m0_;
  std::shared_ptr<const InvariantElastic> invariant_;
};

/// Compact inertia integrals of the ALE element (all 32 x 32, functions of c only),
/// with d/dc of each. Index j, k ∈ {0,1} for h1, h2; pair p = j + k ∈ {0,1,2} for (11),(12),(22).
///   M00 = ∫ρ S Sᵀ,   M0[j] = ∫ρ S (S,hj)ᵀ,   M0hh[p] = ∫ρ S (S,hjhk)ᵀ,
///   Mhh[j][k] = ∫ρ S,hj (S,hk)ᵀ,   Mh_hh[j][p] = ∫ρ S,hj (S,hkhl)ᵀ,
///   m0 = ∫ρ S,   mh[j] = ∫ρ S,hj.
struct InertiaTables {
  double c = 0.0;
  struct Set {
    Mat32 M00;
    std::array<Mat32, 2> M0;
    std::array<Mat32, 3> M0hh;
    std::array<std::array<Mat32, 2>, 2> Mhh;
    std::array<std::array<Mat32, 3>, 2> Mh_hh;
    Vec32 m0;
    std::array<Vec32, 2> mh;
  };
  Set value;     ///< the integrals
  Set d_dc;      ///< their derivatives with respect to c (∂/∂h1 = −∂/∂c, ∂/∂h2 = +∂/∂c)
};

class SolidElement {
 public:
  /// Element of section a (x) × b (y); throws ale::InvalidArgument for bad input.
  SolidElement(double a, double b, const Material& material, const ElementOptions& options = {});

  double a() const { return a_; }
  double b() const { return b_; }
  const Material& material() const { return material_; }
  const ElementOptions& options() const { return options_; }

  // ---------------- fixed length: the conventional ANCF element ----------------

  /// Tables for length c > 0 (build once, share between elements of that length).
  std::shared_ptr<const FixedLengthTables> MakeFixedLength(double c) const;

  /// Elastic force F^e (Eq. 9), 96 nodal rows; with `e_dot` non-null, Kelvin–Voigt damping
  /// is included (S = C:(E + βĖ)). No heap allocation.
  /// `energy` (may be null): the strain energy at e where the path forms it with the force (the
  /// invariant path: CalcStrainEnergy's value bit for bit, for 528 multiply-adds); NaN otherwise.
  void CalcElasticForce(const FixedLengthTables& t, const Mat3x32& e, const Mat3x32* e_dot, Vec96* f,
                        double* energy = nullptr) const;

  /// F^e and K = ∂F^e/∂q_e (Eq. 15, 96 x 96); with damping also R = ∂F^e/∂q̇_e (may be null).
  /// `de` (may be null): the last Newton increment of e; K's geometric part then uses the stress
  /// of the linearised strain E(e) − ½ ΔFᵀΔF (ΔF = de ∂S/∂X), the mixed-stress Newton of
  /// Magisano, Leonetti & Garcea (CMAME 2017). f, R and the material part are unchanged.
  void CalcElasticForceAndTangent(const FixedLengthTables& t, const Mat3x32& e, const Mat3x32* e_dot, Vec96* f,
                                  Mat96* K, Mat96* R = nullptr, const Mat3x32* de = nullptr) const;

  /// Strain energy U = ∫ (λ/2 (tr E)² + μ E:E) dV with the element's quadrature.
  double CalcStrainEnergy(const FixedLengthTables& t, const Mat3x32& e) const;

  /// Green strain (Voigt, engineering shear; Eq. 13) at parametric point (ξ, η, ζ).
  Eigen::Matrix<double, 6, 1> CalcGreenStrain(double c, const Mat3x32& e, double xi, double eta, double zeta) const;

  // ---------------- ALE: all 98 coordinates ----------------

  /// F^e with h-rows (Eq. 9, rows 97–98 at fixed material points as in the seed, see notes §5)
  /// and, if K non-null, the full Jacobian ∂F^e/∂q (98 x 98, Eqs. 15–18).
  void CalcAleElasticForce(const Vec98& q, Vec98* f, Mat98* K) const;

  /// Strain energy of the ALE element (same quadrature).
  double CalcAleStrainEnergy(const Vec98& q) const;

  /// Compact inertia integrals at length c, exact: each entry is a power of c times its value at
  /// unit length (integrated by 4 Gauss points per direction at the first call, then scaled).
  /// Thread-safe.
  InertiaTables CalcInertiaTables(double c) const;

  /// Variable mass matrix (Eq. 8), 98 x 98, symmetric.
  void CalcMassMatrix(const InertiaTables& t, const Vec98& q, Mat98* M) const;

  /// J = ∂(M(q) v)/∂q for a fixed vector v (the mass-matrix derivative the Newton tangent needs).
  void CalcMassTimesVectorJacobian(const InertiaTables& t, const Vec98& q, const Vec98& v, Mat98* J) const;

  /// Additional inertial force F^a (Eqs. 10, 20) and its Jacobians ∂F^a/∂q, ∂F^a/∂q̇ (Eqs. 21–24);
  /// either Jacobian may be null. Zero when ḣ1 = ḣ2 = 0.
  void CalcInertialForce(const InertiaTables& t, const Vec98& q, const Vec98& qdot, Vec98* Fa, Mat98* dFa_dq,
                         Mat98* dFa_dqdot) const;

  /// Generalized gravity Q = ∫ Nᵀ ρ g dV (Eq. 11), 98 rows, and ∂Q/∂q (may be null).
  void CalcGravityForce(const InertiaTables& t, const Vec98& q, const Vec3& g, Vec98* Q, Mat98* dQ_dq) const;

  /// Kinetic energy ½ q̇ᵀ M q̇.
  double CalcKineticEnergy(const InertiaTables& t, const Vec98& q, const Vec98& qdot) const;
  /// Gravitational potential −∫ρ g·r dV.
  double CalcGravityPotential(const InertiaTables& t, const Vec98& q, const Vec3& g) const;

  /// Throws ale::InvalidArgument unless h2 > h1 and every coordinate is finite.
  static void ValidateState(const Vec98& q, const char* where);

 private:
  /// CalcInertiaTables by 4-point quadrature at length c (the unit-length tables' source).
  InertiaTables IntegrateInertiaTables(double c) const;
  // Fills the quadrature tables of length c into t (reusing its storage); no mass, no invariant tensors.
  void FillElasticTables(double c, int points, FixedLengthTables* t) const;
  /// Gauss points per direction used on the ALE path (exact when the element's path is invariant).
  int AleQuadrature() const;

  double a_, b_;
  Material material_;
  ElementOptions options_;
  struct UnitInertia;  // the inertia tables of unit length, integrated at the first use (shared by copies)
  static std::shared_ptr<UnitInertia> MakeUnitInertia();
  std::shared_ptr<UnitInertia> unit_inertia_;
};

}  // namespace ale
