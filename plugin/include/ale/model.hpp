// A model: ALE–ANCF bodies, extra (rigid, massless) coordinates, constraints and loads,
// assembled sparse into the DaeSystem the solvers integrate.
//
// Coordinates are global: body 0's (12 per node, then one material coordinate per layer),
// body 1's, ..., then extra coordinates. Every coordinate is free (an unknown), fixed (held at
// its current value) or prescribed (a function of time with its first two derivatives).
// Material coordinates are fixed unless the scene frees or prescribes them; an element whose
// two layers have fixed material coordinates takes the conventional-ANCF fast path (constant
// mass matrix, no ALE terms).
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "ale/dae_system.hpp"
#include "ale/element.hpp"
#include "ale/mesh.hpp"

namespace ale {

using Triplets = std::vector<Eigen::Triplet<double>>;

enum class CoordinateKind { kFree, kFixed, kPrescribed };

/// Prescribed motion of a coordinate: fills value, first and second time derivative at t.
using Prescription = std::function<void(double t, double* q, double* v, double* a)>;

struct BodyOptions {
  Material material;
  ElementOptions element;
  double mass_damping = 0.0;  ///< α of the mass-proportional damping force Q_d = −α M q̇ (seed Eq. 27) [1/s]
  void Validate() const;
};

/// Holonomic constraint Φ(q, t) = 0 on global coordinates (enforced with Lagrange multipliers).
class Constraint {
 public:
  virtual ~Constraint() = default;
  virtual int num_equations() const = 0;
  virtual std::string name() const = 0;
  /// The highest global coordinate the constraint reads (−1: not known). Finalize refuses a
  /// constraint whose coordinates no longer exist (built on a node since removed).
  virtual int max_coordinate() const { return -1; }
  /// Φ into phi; Jacobian entries (equation row, global coordinate, value) appended to jac if non-null.
  virtual void Evaluate(const Eigen::VectorXd& q, double t, Eigen::Ref<Eigen::VectorXd> phi, Triplets* jac) const = 0;
  /// Appends scale · ∂(Φ_qᵀ λ)/∂q (only nonlinear constraints have one).
  virtual void AddMultiplierHessian(const Eigen::VectorXd& q, const Eigen::Ref<const Eigen::VectorXd>& lambda,
                                    double scale, Triplets* H) const {
    (void)q, (void)lambda, (void)scale, (void)H;
  }
  /// A renumbering of the global coordinates (Model::RemeshBody): old_to_new[i] is the new index
  /// of old coordinate i, −1 if it was removed. Whether the constraint can follow it: the
  /// default says yes only when every coordinate up to max_coordinate() stays where it was.
  /// Constraints that keep global indices override both functions.
  virtual bool CanRemapCoordinates(const std::vector<int>& old_to_new) const;
  /// Follows the renumbering (called only after CanRemapCoordinates said yes).
  virtual void RemapCoordinates(const std::vector<int>& old_to_new) { (void)old_to_new; }
};

/// External load Q(q) (global coordinates), scaled by the load factor.
class Load {
 public:
  virtual ~Load() = default;
  /// Adds factor·Q to Q; appends factor·∂Q/∂q to dQ if non-null.
  virtual void Add(const Eigen::VectorXd& q, double factor, Eigen::VectorXd* Q, Triplets* dQ) const = 0;
  /// False if ∂Q/∂q is not symmetric (non-conservative loads).
  virtual bool symmetric_tangent() const { return true; }
  /// Potential energy (−work) for conservative loads; NaN for non-conservative ones.
  virtual double Potential(const Eigen::VectorXd& q, double factor) const = 0;
  /// A renumbering of the global coordinates (see Constraint::CanRemapCoordinates). The defaults
  /// accept it and do nothing: right for loads that locate themselves by body and material point
  /// (PointForce); loads that keep global indices override both.
  virtual bool CanRemapCoordinates(const std::vector<int>& old_to_new) const { return (void)old_to_new, true; }
  virtual void RemapCoordinates(const std::vector<int>& old_to_new) { (void)old_to_new; }
};

struct Energies {
  double kinetic = 0.0;
  double strain = 0.0;
  double gravity = 0.0;   ///< −∫ρ g·r dV
  double loads = 0.0;     ///< potential of conservative loads (NaN if any is not)
  double total() const { return kinetic + strain + gravity + (loads == loads ? loads : 0.0); }
};

class Model : public DaeSystem {
 public:
  Model();
  ~Model() override;

  // ---------------- building ----------------
  /// Adds a box body; returns its index. Its coordinates start at the reference configuration.
  int AddBody(const BoxMeshSpec& mesh, const BodyOptions& options);
  /// Adds n massless extra coordinates (rigid end plates, ...); returns the first global index.
  int AddExtraCoordinates(const Eigen::VectorXd& initial);
  void SetGravity(const Vec3& g) { gravity_ = g; }
  const Vec3& gravity() const { return gravity_; }
  void SetKind(int coordinate, CoordinateKind kind);
  void Prescribe(int coordinate, Prescription p);
  void AddConstraint(std::unique_ptr<Constraint> c);
  void AddLoad(std::unique_ptr<Load> l);

  /// Clamps the face of `layer` at its current pose: every node's position and in-face slopes
  /// r,x, r,y are fixed (u = 0 on the face); the axial slopes r,h stay free.
  void ClampLayer(int body, int layer);
  /// Fixes the position of one node (a spherical joint to ground); two on a line make a hinge.
  void PinNode(int body, int node);

  /// Builds the unknown numbering, sparsity pattern and per-length tables. Call after building
  /// and after every change of kinds; solvers call it when needed.
  void Finalize();

  /// Changes the node layers of `body` in place (boundary-element insertion and removal, seed
  /// §3): layer l of the new mesh continues old layer layer_source[l] (its nodes' 12 coordinates,
  /// its material coordinate, their rates, kinds and prescriptions), or is new (−1): a new layer
  /// sits at material coordinate layer_h[l] (fixed, at rest in h), and its nodes take the current
  /// field at their material points — positions and slopes, the material velocity (with the
  /// material-coordinate terms of ALE elements) and, for `qdd` and `a_pseudo` (global layout,
  /// either may be null), the interpolated field. Surviving layers must keep their order.
  /// Other bodies, extra coordinates, prescriptions, constraints and loads follow the new
  /// numbering (Constraint/Load::RemapCoordinates). Returns the new index of every old global
  /// coordinate (−1: removed); the model is finalized again. Throws ale::InvalidArgument for
  /// bad input (nothing is changed then).
  std::vector<int> RemeshBody(int body, const std::vector<double>& layer_h, const std::vector<int>& layer_source,
                              Eigen::VectorXd* qdd = nullptr, Eigen::VectorXd* a_pseudo = nullptr);
  bool finalized() const { return finalized_; }

  // ---------------- access ----------------
  int num_bodies() const { return static_cast<int>(bodies_.size()); }
  const BoxMesh& mesh(int body) const;
  const SolidElement& element(int body) const;
  int body_offset(int body) const;   ///< first global coordinate of the body
  int num_coordinates() const { return static_cast<int>(q_.size()); }
  CoordinateKind kind(int coordinate) const { return kind_[coordinate]; }

  /// Global coordinates, velocities and accelerations (solvers keep them in step).
  const Eigen::VectorXd& q() const { return q_; }
  const Eigen::VectorXd& v() const { return v_; }
  const Eigen::VectorXd& a() const { return a_; }
  Eigen::VectorXd& upd_q() { return q_; }
  Eigen::VectorXd& upd_v() { return v_; }
  Eigen::VectorXd& upd_a() { return a_; }

  /// Unknown ↔ global maps.
  const std::vector<int>& unknown_to_global() const { return unknown_to_global_; }
  Eigen::VectorXd GatherUnknowns(const Eigen::VectorXd& global) const;
  void ScatterUnknowns(const Eigen::VectorXd& unknowns, Eigen::VectorXd* global) const;
  /// Sets prescribed coordinates (q, v, a) at time t.
  void ApplyPrescriptions(double t);

  /// Position, and gradient ∂r/∂(x, y, h), of body material point (x, y, h) (x ∈ [0,W], y ∈ [0,H]).
  Vec3 Position(int body, const Vec3& X) const;
  Mat3 Gradient(int body, const Vec3& X) const;
  /// Velocity of material point (x, y, h), including the material-coordinate rates.
  Vec3 Velocity(int body, const Vec3& X) const;
  /// Interpolates a global field laid out like q (its nodal entries) at material point X with the
  /// current shape functions: value Σ S_A f_A and gradient Σ f_A ⊗ ∂S_A/∂(x,y,h). With
  /// `material_rate` the field is taken as the nodal velocities and the material-coordinate
  /// terms Σ_j ḣ_j (S,hj e, D,hj e) are added (the material velocity and its gradient).
  void Interpolate(int body, const Vec3& X, const Eigen::VectorXd& field, bool material_rate, Vec3* value,
                   Mat3* gradient) const;

  Energies CalcEnergies() const;
  /// Power dissipated by damping at the current state [W]: α q̇ᵀ M q̇ (mass-proportional) plus
  /// q̇ᵀ (F^e(q, q̇) − F^e(q, 0)) (Kelvin–Voigt). Integrated over time it is the damping work.
  double CalcDampingPower() const;
  /// Total mass of each body's elements (ρ·volume of its current material domain).
  double BodyMass(int body) const;

  // ---------------- DaeSystem ----------------
  int num_unknowns() const override { return static_cast<int>(unknown_to_global_.size()); }
  int num_multipliers() const override { return num_multipliers_; }
  void Evaluate(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v, const Eigen::VectorXd& a,
                const Eigen::VectorXd& lambda, double cM, double cC, double cK, Eigen::VectorXd* r,
                Eigen::VectorXd* phi, SparseMatrix* A, double* force_scale) override;
  int pattern_version() const override { return pattern_version_; }
  void GetState(Eigen::VectorXd* q, Eigen::VectorXd* v, Eigen::VectorXd* a) const override;
  void SetState(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v, const Eigen::VectorXd& a) override;
  void SetLoadFactor(double factor) override { load_factor_ = factor; }
  bool symmetric_tangent() const override { return symmetric_; }
  /// Mixed-stress tangent (DaeSystem): used by the fixed-length elements, both elastic paths;
  /// variable-length (ALE) elements keep the standard tangent.
  bool SetTangentIncrement(const Eigen::VectorXd* dq) override;
  double load_factor() const { return load_factor_; }
  /// Non-finite coordinates/velocities and inverted elements of the current state (health.hpp).
  std::string DiagnoseState(double t) const override;

  /// Evaluates Φ at the current global q (constraint check for sensors and tests).
  Eigen::VectorXd ConstraintErrors(double t) const;

  /// Number of element evaluations on the ALE (98-coordinate) path in the last Evaluate.
  int last_ale_elements() const { return last_ale_elements_; }

  /// Threads of the element loop of Evaluate (1: serial; needs OpenMP, else ignored). The
  /// result is the same for every count: elements are evaluated in colour groups whose members
  /// share no coordinate, the groups in a fixed order, so every entry of r and A receives its
  /// contributions in the same order.
  void SetThreads(int threads);
  int threads() const override { return threads_; }
  /// Number of colour groups of the element loop (2 for a beam one element across).
  int num_element_colors() const { return static_cast<int>(colors_.size()); }

 private:
  struct Body;
  void BuildPattern();
  int FindElement(int body, double h, double* zeta) const;

  std::vector<std::unique_ptr<Body>> bodies_;
  std::vector<std::unique_ptr<Constraint>> constraints_;
  std::vector<std::unique_ptr<Load>> loads_;
  std::vector<std::pair<int, Prescription>> prescriptions_;
  Eigen::VectorXd q_, v_, a_;
  std::vector<CoordinateKind> kind_;
  std::vector<int> global_to_unknown_, unknown_to_global_;
  std::vector<int> constraint_offset_;
  int num_multipliers_ = 0;
  Vec3 gravity_ = Vec3::Zero();
  double load_factor_ = 1.0;
  bool finalized_ = false;
  int pattern_version_ = 0;
  int last_ale_elements_ = 0;
  bool symmetric_ = false;
  SparseMatrix pattern_;  // (n + m)² with every entry any evaluation may write
  /// How one element's matrix enters the values of A (built by BuildPattern): runs of
  /// consecutive value slots fed by consecutive rows of one column of the element matrix (96 × 96
  /// on the fixed-length path, 98 × 98 on the ALE path). `first`: no element evaluated before
  /// this one (colour groups in order) writes these entries, so they are set (0 + x) instead of
  /// accumulated, and A is not zeroed first — every entry still receives 0 + x1 + x2 + ... in
  /// the same order.
  struct ScatterRun {
    int slot;
    short col, row, len;
    bool first;
  };
  std::vector<std::vector<ScatterRun>> element_runs_;  // per slot_index
  std::vector<std::pair<int, int>> zero_ranges_;        // value slots [begin, end) no element writes
  Eigen::VectorXd residual_, load_;                     // work vectors of Evaluate (global layout)
  int threads_ = 1;
  bool mixed_tangent_ = false;
  Eigen::VectorXd tangent_increment_;  // global coordinates; see SetTangentIncrement
  struct ElementRef {
    int body, element, slot_index;
  };
  std::vector<std::vector<ElementRef>> colors_;  // element groups without a common coordinate
  std::vector<ElementRef> serial_order_;         // the order of one thread (BuildPattern)
  std::vector<double> element_scale2_;           // per slot_index: squared force norms of the last Evaluate
  // The strain energies of the fixed-length elements formed with the forces of the last Evaluate
  // without a matrix (per slot_index, NaN where not formed), at the coordinates strain_q_: a
  // history row's CalcEnergies at the converged state (the Newton loop's last residual) reuses them.
  std::vector<double> element_strain_;
  Eigen::VectorXd strain_q_;
  bool strain_cached_ = false;
};

}  // namespace ale
