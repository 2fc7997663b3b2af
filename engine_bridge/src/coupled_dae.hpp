// The coupled index-3 DAE of a MultibodySystem with ALE–ANCF bodies, as an ale::DaeSystem:
//
//   unknowns     z = [ flexible unknowns of the Model (n_f) ; free rigid mobilities (n_r) ]
//   multipliers  λ = [ Model constraints (m_f) ; Simbody holonomic constraints (m_s) ; couplings (m_c) ]
//
// The rigid part is Simbody's: its residual comes from SimbodyMatterSubsystem::calcResidualForce
//   r_r = M u̇ + Gᵀλ_s + f_inertial − f_applied − (coupling forces from λ_c),
// its mass matrix from calcM, the rest of its iteration matrix (∂r_r/∂u, ∂r_r/∂x: gyroscopic,
// gravity, spring and constraint-Hessian terms) by central differences over the n_r free
// mobilities. The rigid "coordinate" unknowns x live in u-space: q = q_b + N(q_m)(x − x_b) about
// the last accepted state b (exact for mobilizers with q̇ = u such as pins and sliders; for
// rotations parametrised otherwise N is taken at the midpoint q_m = q_b + ½N(q_b)(x − x_b), which
// is second order in the step like the integrator; quaternions are then renormalised).
// Mobilities with prescribed motion (Simbody Motion at Position level, or locks) are not
// unknowns: their q, u come from System::prescribe and their u̇ from an Acceleration-stage
// realization at the same time.
//
// Coupling rows (exact, position level), for a node tied to body B:
//   Φ = r − (p_B + R_B s)          (3 rows; Jacobian +I on r, −J_station on x)
//   Φ = r,x − R_B a_x, r,y − R_B a_y   (face couplings; Jacobian +I, +[R a]× J_ω)
// whose reactions on B are a force λ at the station and a torque (R a) × λ. A reel row
//   Φ = (h − h0) − ρ (q_d − q_d0)       (Jacobian +1 on h, −ρ on the drum's mobility)
// ties a material coordinate to a drum; its reaction on the drum is the mobility force ρ λ.
#pragma once

#include <vector>

#include "SimTKsimbody.h"
#include "ale/bridge/flexible_body_subsystem.hpp"
#include "ale/dae_system.hpp"

namespace ale::bridge::detail {

class CoupledDae : public DaeSystem {
 public:
  CoupledDae(const SimTK::MultibodySystem& system, FlexibleBodySubsystem& flex);

  /// Takes time, rigid q/u and the flexible state from `s`, resolves the couplings (attachment
  /// geometry from the current poses), numbers unknowns and multipliers.
  void Build(const SimTK::State& s);

  int num_unknowns() const override { return nf_ + nr_; }
  int num_multipliers() const override { return mf_ + ms_ + mc_; }
  void Evaluate(double t, const Eigen::VectorXd& z, const Eigen::VectorXd& zd, const Eigen::VectorXd& zdd,
                const Eigen::VectorXd& lambda, double cM, double cC, double cK, Eigen::VectorXd* r,
                Eigen::VectorXd* phi, SparseMatrix* A, double* force_scale) override;
  int pattern_version() const override { return pattern_version_; }
  void GetState(Eigen::VectorXd* z, Eigen::VectorXd* zd, Eigen::VectorXd* zdd) const override;
  void SetState(double t, const Eigen::VectorXd& z, const Eigen::VectorXd& zd, const Eigen::VectorXd& zdd) override;
  void SetLoadFactor(double f) override { model().SetLoadFactor(f); }
  int threads() const override { return model().threads(); }

  /// The accepted state as a Simbody State (time, rigid q, u, flexible z), realized to Velocity.
  const SimTK::State& state() const { return base_; }
  /// Writes the accepted flexible coordinates into the State's z.
  void SyncFlexToState();
  int num_flex_unknowns() const { return nf_; }
  int num_rigid_unknowns() const { return nr_; }
  int num_flex_multipliers() const { return mf_; }
  int num_simbody_multipliers() const { return ms_; }
  int num_coupling_equations() const { return mc_; }
  /// Coupling violations at the accepted state: max |position row| [m], max |slope row| [-].
  void CouplingErrors(double* position, double* slope) const;
  /// Simbody's holonomic constraint errors at the accepted state (max abs) [m or rad].
  double SimbodyConstraintError() const;
  SimTK::State& scratch() { return s_; }

  // Checkpoints (GeneralizedAlphaStepper::getCheckpoint/restore).
  /// The attachment geometry Build resolved: per tie its station and slopes in the body frame
  /// (9 numbers), per reel h0 and q0, in coupling order.
  std::vector<double> CouplingGeometry() const;
  /// Puts geometry from CouplingGeometry() back after a Build of the same couplings; throws
  /// ale::InvalidArgument if its size does not fit.
  void SetCouplingGeometry(const std::vector<double>& g);
  /// The accepted rigid unknowns (u-space since Build), rates and accelerations.
  void GetRigid(Eigen::VectorXd* x, Eigen::VectorXd* u, Eigen::VectorXd* a) const;
  /// Puts accepted rigid unknowns back after a Build at the same State (its rigid q and u are
  /// those of x and u); throws ale::InvalidArgument for sizes other than num_rigid_unknowns().
  void SetRigidHistory(const Eigen::VectorXd& x, const Eigen::VectorXd& u, const Eigen::VectorXd& a);
  /// Replaces the accepted State by `s` (of the same layout, at the same rigid unknowns):
  /// SetState at the accepted unknowns renormalises quaternions, which may move their last bits.
  void SetAcceptedState(const SimTK::State& s) {
    base_ = s;
    system_.realize(base_, SimTK::Stage::Velocity);
  }

 private:
  struct Tie {
    SimTK::MobilizedBodyIndex mobod;
    int coord = 0;        ///< global flexible coordinate of the node's r (then r,x, r,y)
    bool slopes = false;  ///< face coupling: also r,x and r,y
    SimTK::Vec3 s_B, ax_B, ay_B;  ///< station and slopes in the body frame
    int row = 0;          ///< first coupling row
  };
  /// A reel: Φ = (h − h0) − radius (q − q0), h the exit's material coordinate, q the drum's.
  struct Reel {
    SimTK::MobilizedBodyIndex mobod;
    int h = 0;          ///< global flexible coordinate of h
    int u = 0;          ///< the drum's mobility (global u index); free index or −1 (prescribed)
    int free_k = -1;
    double radius = 0, h0 = 0, q0 = 0;
    int row = 0;
  };
  Model& model() { return flex_.updModel(); }
  const Model& model() const { return flex_.getModel(); }
  void SetRigid(double t, const Eigen::VectorXd& x, const Eigen::VectorXd& u);
  void PrescribedAccelerations(double t);
  /// r_r at the scratch state's q, u (set by SetRigid), for free u̇ `a` and multipliers.
  Eigen::VectorXd RigidResidual(const Eigen::VectorXd& a, const Eigen::VectorXd& lam_s,
                                const Eigen::VectorXd& lam_c, double* scale);
  void CouplingRows(const SimTK::State& st, const Eigen::VectorXd& qf, Eigen::Ref<Eigen::VectorXd> phi_c,
                    std::vector<Eigen::Triplet<double>>* rigid_jac) const;

  const SimTK::MultibodySystem& system_;
  const SimTK::SimbodyMatterSubsystem& matter_;
  FlexibleBodySubsystem& flex_;
  SimTK::State s_, base_, mid_;
  bool trivial_n_ = true;
  std::vector<int> free_u_, prescribed_u_, u_to_free_;
  std::vector<Tie> ties_;
  std::vector<Reel> reels_;
  int nf_ = 0, nr_ = 0, mf_ = 0, ms_ = 0, mc_ = 0;
  Eigen::VectorXd x_, ur_, ar_, x_base_;
  std::vector<int> flex_unknown_;  ///< global flexible coordinate → flexible unknown (−1)
  SimTK::Vector udot_prescribed_;
  double prescribed_t_ = std::numeric_limits<double>::quiet_NaN();
  // iteration-matrix assembly: the Model's matrix is copied by a value map
  int pattern_version_ = 0, model_pattern_ = -1;
  SparseMatrix Af_;
  std::vector<int> af_map_;
  std::vector<Eigen::Triplet<double>> extra_;
  std::vector<int> extra_slots_;
  bool have_pattern_ = false;
};

}  // namespace ale::bridge::detail
