#include "coupled_dae.hpp"

#include <algorithm>
#include <cmath>

#include "ale/errors.hpp"

namespace ale::bridge::detail {

using SimTK::Stage;

CoupledDae::CoupledDae(const SimTK::MultibodySystem& system, FlexibleBodySubsystem& flex)
    : system_(system), matter_(system.getMatterSubsystem()), flex_(flex) {}

void CoupledDae::Build(const SimTK::State& s) {
  const char* where = "ale::bridge::GeneralizedAlphaStepper";
  s_ = s;
  system_.realize(s_, Stage::Velocity);
  Model& m = model();
  if (!m.finalized()) m.Finalize();
  // The flexible state comes from the State's z when it is sized for this model.
  if (flex_.getNumFlexCoordinates(s_) == m.num_coordinates() && flex_.getFlexQ(s_).size() == m.num_coordinates()) {
    m.upd_q() = flex_.getFlexQ(s_);
    m.upd_v() = flex_.getFlexQDot(s_);
  }
  m.ApplyPrescriptions(s_.getTime());

  // Rigid mobilities: free (unknowns) or prescribed (Simbody Motion at Position level / locked).
  const int nu = s_.getNU();
  free_u_.clear();
  prescribed_u_.clear();
  u_to_free_.assign(nu, -1);
  for (SimTK::MobilizedBodyIndex b(1); b < matter_.getNumBodies(); ++b) {
    const SimTK::MobilizedBody& mb = matter_.getMobilizedBody(b);
    const int first = mb.getFirstUIndex(s_), n = mb.getNumU(s_);
    const auto qm = mb.getQMotionMethod(s_), um = mb.getUMotionMethod(s_), am = mb.getUDotMotionMethod(s_);
    const bool free = qm == SimTK::Motion::Free && um == SimTK::Motion::Free && am == SimTK::Motion::Free;
    const bool known = qm != SimTK::Motion::Free && um != SimTK::Motion::Free && am != SimTK::Motion::Free;
    if (!free && !known)
      throw InvalidArgument(std::string(where) + ": mobilized body " + std::to_string(int(b)) +
                            " has a Motion at velocity or acceleration level; the coupled stepper supports free "
                            "mobilizers and motions prescribed at position level (Motion::Level Position)");
    for (int k = 0; k < n; ++k) {
      if (free) {
        u_to_free_[first + k] = static_cast<int>(free_u_.size());
        free_u_.push_back(first + k);
      } else {
        prescribed_u_.push_back(first + k);
      }
    }
  }
  nr_ = static_cast<int>(free_u_.size());
  nf_ = m.num_unknowns();
  mf_ = m.num_multipliers();

  // Simbody's constraints: holonomic only (their position errors are index-3 rows).
  ms_ = 0;
  for (SimTK::ConstraintIndex c(0); c < matter_.getNumConstraints(); ++c) {
    const SimTK::Constraint& con = matter_.getConstraint(c);
    if (con.isDisabled(s_)) continue;
    int mp = 0, mv = 0, ma = 0;
    con.getNumConstraintEquationsInUse(s_, mp, mv, ma);
    if (mv != 0 || ma != 0)
      throw InvalidArgument(std::string(where) + ": Simbody constraint " + std::to_string(int(c)) +
                            " has velocity- or acceleration-level equations; only holonomic constraints are supported");
    ms_ += mp;
  }

  // Couplings: every node of the coupled layer (or the one node), geometry from the current poses.
  flex_unknown_.assign(m.num_coordinates(), -1);
  for (int i = 0; i < nf_; ++i) flex_unknown_[m.unknown_to_global()[i]] = i;
  ties_.clear();
  mc_ = 0;
  reels_.clear();
  for (int ci = 0; ci < flex_.getNumCouplings(); ++ci) {
    const Coupling& c = flex_.getCoupling(ci);
    const BoxMesh& mesh = m.mesh(c.body);
    if (c.kind == Coupling::Kind::kReel) {
      const SimTK::MobilizedBody& drum = matter_.getMobilizedBody(c.mobod);
      if (drum.getNumU(s_) < 1 || drum.getNumQ(s_) != drum.getNumU(s_))
        throw InvalidArgument(std::string(where) + ": " + c.name +
                              ": the drum's mobilizer must have q̇ = u (a pin, a slider); it has " +
                              std::to_string(drum.getNumQ(s_)) + " q and " + std::to_string(drum.getNumU(s_)) + " u");
      Reel r;
      r.mobod = c.mobod;
      r.h = m.body_offset(c.body) + mesh.layer_coordinate(mesh.num_layers() - 1);
      if (flex_unknown_[r.h] < 0)
        throw InvalidArgument(std::string(where) + ": " + c.name +
                              ": the exit's material coordinate is not free (the body's law must be MaterialLaw::Free())");
      r.u = drum.getFirstUIndex(s_);
      r.free_k = u_to_free_[r.u];
      r.radius = c.radius;
      r.h0 = m.q()[r.h];
      r.q0 = drum.getOneQ(s_, 0);
      r.row = mc_;
      mc_ += 1;
      reels_.push_back(r);
      continue;
    }
    const SimTK::MobilizedBody& mb = matter_.getMobilizedBody(c.mobod);
    const SimTK::Transform X_GB = mb.getBodyTransform(s_);
    std::vector<int> nodes;
    const bool face = c.kind != Coupling::Kind::kNodeBall;
    if (face) {
      const int layer = c.layer < 0 ? mesh.num_layers() - 1 : c.layer;
      if (layer >= mesh.num_layers())
        throw InvalidArgument(std::string(where) + ": " + c.name + ": layer " + std::to_string(layer) +
                              " no longer exists (" + std::to_string(mesh.num_layers()) + " layers)");
      nodes = mesh.LayerNodes(layer);
    } else {
      if (c.node >= mesh.num_nodes())
        throw InvalidArgument(std::string(where) + ": " + c.name + ": node " + std::to_string(c.node) +
                              " no longer exists (" + std::to_string(mesh.num_nodes()) + " nodes)");
      nodes = {c.node};
    }
    for (int n : nodes) {
      Tie t;
      t.mobod = c.mobod;
      t.coord = m.body_offset(c.body) + mesh.node_coordinate(n, 0);
      t.slopes = face;
      t.row = mc_;
      const int ncomp = face ? 9 : 3;
      for (int k = 0; k < ncomp; ++k)
        if (flex_unknown_[t.coord + k] < 0)
          throw InvalidArgument(std::string(where) + ": " + c.name + ": flexible coordinate " +
                                std::to_string(t.coord + k) +
                                " is fixed or prescribed in the model; a coupled coordinate must be free");
      const auto v3 = [&](int k) { return SimTK::Vec3(m.q()[t.coord + k], m.q()[t.coord + k + 1], m.q()[t.coord + k + 2]); };
      if (face) {
        t.s_B = ~X_GB * v3(0);
        t.ax_B = ~X_GB.R() * v3(3);
        t.ay_B = ~X_GB.R() * v3(6);
      } else {
        t.s_B = c.station;
      }
      mc_ += ncomp;
      ties_.push_back(t);
    }
  }

  // Is q̇ = u (pins, sliders, ...)? Then q = q_b + Δ exactly.
  trivial_n_ = s_.getNQ() == s_.getNU();
  if (trivial_n_) {
    SimTK::Vector probe(nu), out;
    for (int j = 0; j < nu; ++j) probe[j] = 1.0 + j;
    matter_.multiplyByN(s_, false, probe, out);
    for (int j = 0; j < nu; ++j) trivial_n_ = trivial_n_ && out[j] == probe[j];
  }
  mid_ = s_;

  x_ = Eigen::VectorXd::Zero(nr_);
  ur_.resize(nr_);
  for (int k = 0; k < nr_; ++k) ur_[k] = s_.getU()[free_u_[k]];
  ar_ = Eigen::VectorXd::Zero(nr_);
  x_base_ = x_;
  base_ = s_;
  system_.realize(base_, Stage::Velocity);  // a copied State does not keep its realization
  prescribed_t_ = std::numeric_limits<double>::quiet_NaN();
  have_pattern_ = false;
  ++pattern_version_;
}

void CoupledDae::SetRigid(double t, const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
  s_.setTime(t);
  const int nu = s_.getNU();
  SimTK::Vector du(nu, 0.0), dq;
  for (int k = 0; k < nr_; ++k) du[free_u_[k]] = x[k] - x_base_[k];
  matter_.multiplyByN(base_, false, du, dq);
  SimTK::Vector q = matter_.getQ(base_);
  if (!trivial_n_) {
    // q̇ = N(q) u is not the identity (quaternions, Euler angles): integrate it over the step by
    // the midpoint rule, q = q_b + N(q_b + ½ N(q_b) Δ) Δ, second order like the integrator.
    SimTK::Vector qm = q;
    qm += 0.5 * dq;
    mid_ = base_;
    matter_.updQ(mid_) = qm;
    system_.realize(mid_, Stage::Time);
    if (matter_.getNumQuaternionsInUse(mid_) > 0) matter_.normalizeQuaternions(mid_);
    system_.realize(mid_, Stage::Position);
    matter_.multiplyByN(mid_, false, du, dq);
  }
  q += dq;
  matter_.updQ(s_) = q;
  system_.realize(s_, Stage::Time);
  if (matter_.getNumQuaternionsInUse(s_) > 0) matter_.normalizeQuaternions(s_);
  system_.prescribeQ(s_);
  system_.realize(s_, Stage::Position);
  SimTK::Vector& us = matter_.updU(s_);
  for (int k = 0; k < nr_; ++k) us[free_u_[k]] = u[k];
  system_.prescribeU(s_);
  system_.realize(s_, Stage::Velocity);
}

void CoupledDae::PrescribedAccelerations(double t) {
  if (prescribed_u_.empty() || t == prescribed_t_) return;
  SimTK::State tmp = s_;
  system_.realize(tmp, Stage::Acceleration);
  udot_prescribed_ = tmp.getUDot();
  prescribed_t_ = t;
}

Eigen::VectorXd CoupledDae::RigidResidual(const Eigen::VectorXd& a, const Eigen::VectorXd& lam_s,
                                          const Eigen::VectorXd& lam_c, double* scale) {
  if (s_.getNU() == 0) {  // only Ground (Simbody's residual operators do not accept empty systems)
    if (scale) *scale = 0.0;
    return Eigen::VectorXd();
  }
  system_.realize(s_, Stage::Dynamics);
  SimTK::Vector_<SimTK::SpatialVec> fBody = system_.getRigidBodyForces(s_, Stage::Dynamics);
  SimTK::Vector fMob = system_.getMobilityForces(s_, Stage::Dynamics);
  const int nu = s_.getNU();
  SimTK::Vector udot(nu, 0.0), lam(ms_, 0.0), res;
  for (int k = 0; k < nr_; ++k) udot[free_u_[k]] = a[k];
  for (int j : prescribed_u_) udot[j] = udot_prescribed_[j];
  for (int i = 0; i < ms_; ++i) lam[i] = lam_s[i];
  Eigen::VectorXd r0;
  if (scale) {  // inertial − applied forces alone, for the force magnitude
    SimTK::Vector zero_udot(nu, 0.0), zero_lam(ms_, 0.0), res0;
    matter_.calcResidualForce(s_, fMob, fBody, zero_udot, zero_lam, res0);
    r0.resize(nr_);
    for (int k = 0; k < nr_; ++k) r0[k] = res0[free_u_[k]];
  }
  for (const Tie& t : ties_) {
    const SimTK::MobilizedBody& mb = matter_.getMobilizedBody(t.mobod);
    const SimTK::Vec3 f(lam_c[t.row], lam_c[t.row + 1], lam_c[t.row + 2]);
    mb.applyForceToBodyPoint(s_, t.s_B, f, fBody);  // reaction of Φ = r − p_station
    if (t.slopes) {
      const SimTK::Rotation& R = mb.getBodyRotation(s_);
      const SimTK::Vec3 lx(lam_c[t.row + 3], lam_c[t.row + 4], lam_c[t.row + 5]);
      const SimTK::Vec3 ly(lam_c[t.row + 6], lam_c[t.row + 7], lam_c[t.row + 8]);
      mb.applyBodyTorque(s_, (R * t.ax_B) % lx + (R * t.ay_B) % ly, fBody);
    }
  }
  for (const Reel& rl : reels_) fMob[rl.u] += rl.radius * lam_c[rl.row];  // reaction of Φ: −Φ_qᵀλ applied
  matter_.calcResidualForce(s_, fMob, fBody, udot, lam, res);
  Eigen::VectorXd r(nr_);
  for (int k = 0; k < nr_; ++k) r[k] = res[free_u_[k]];
  if (scale) *scale = r0.norm() + (r - r0).norm();
  return r;
}

void CoupledDae::CouplingRows(const SimTK::State& st, const Eigen::VectorXd& qf, Eigen::Ref<Eigen::VectorXd> phi_c,
                              std::vector<Eigen::Triplet<double>>* jac) const {
  const int row0 = nf_ + nr_ + mf_ + ms_;
  for (const Reel& rl : reels_) {
    const double q = matter_.getMobilizedBody(rl.mobod).getOneQ(st, 0);
    phi_c[rl.row] = (qf[rl.h] - rl.h0) - rl.radius * (q - rl.q0);
    if (jac && rl.free_k >= 0) jac->emplace_back(row0 + rl.row, nf_ + rl.free_k, -rl.radius);
  }
  SimTK::RowVector_<SimTK::SpatialVec> JF;
  for (const Tie& t : ties_) {
    const SimTK::MobilizedBody& mb = matter_.getMobilizedBody(t.mobod);
    const SimTK::Transform& X = mb.getBodyTransform(st);
    const SimTK::Vec3 p = X * t.s_B;
    for (int k = 0; k < 3; ++k) phi_c[t.row + k] = qf[t.coord + k] - p[k];
    SimTK::Vec3 dx, dy;
    if (t.slopes) {
      dx = X.R() * t.ax_B;
      dy = X.R() * t.ay_B;
      for (int k = 0; k < 3; ++k) {
        phi_c[t.row + 3 + k] = qf[t.coord + 3 + k] - dx[k];
        phi_c[t.row + 6 + k] = qf[t.coord + 6 + k] - dy[k];
      }
    }
    if (!jac) continue;
    matter_.calcFrameJacobian(st, t.mobod, SimTK::Vec3(0), JF);
    const SimTK::Vec3 d = p - X.p();
    for (int k = 0; k < nr_; ++k) {
      const SimTK::SpatialVec& J = JF[free_u_[k]];
      const SimTK::Vec3 js = J[1] + J[0] % d;  // station velocity per unit u
      const int col = nf_ + k;
      for (int i = 0; i < 3; ++i) jac->emplace_back(row0 + t.row + i, col, -js[i]);
      if (t.slopes) {
        const SimTK::Vec3 jx = J[0] % dx, jy = J[0] % dy;  // slope rates per unit u
        for (int i = 0; i < 3; ++i) {
          jac->emplace_back(row0 + t.row + 3 + i, col, -jx[i]);
          jac->emplace_back(row0 + t.row + 6 + i, col, -jy[i]);
        }
      }
    }
  }
}

namespace {
int FindSlot(const SparseMatrix& A, int row, int col) {
  const int* begin = A.innerIndexPtr() + A.outerIndexPtr()[col];
  const int* end = A.innerIndexPtr() + A.outerIndexPtr()[col + 1];
  const int* it = std::lower_bound(begin, end, row);
  return (it != end && *it == row) ? static_cast<int>(it - A.innerIndexPtr()) : -1;
}
}  // namespace

void CoupledDae::Evaluate(double t, const Eigen::VectorXd& z, const Eigen::VectorXd& zd, const Eigen::VectorXd& zdd,
                          const Eigen::VectorXd& lambda, double cM, double cC, double cK, Eigen::VectorXd* r,
                          Eigen::VectorXd* phi, SparseMatrix* A, double* force_scale) {
  const int n = nf_ + nr_, m = mf_ + ms_ + mc_;
  Model& mod = model();
  Eigen::VectorXd rf, phif;
  double fs_f = 0.0, fs_r = 0.0;
  mod.Evaluate(t, z.head(nf_), zd.head(nf_), zdd.head(nf_), lambda.head(mf_), cM, cC, cK, &rf, &phif,
               A ? &Af_ : nullptr, force_scale ? &fs_f : nullptr);
  const Eigen::VectorXd x = z.tail(nr_), u = zd.tail(nr_), a = zdd.tail(nr_);
  const Eigen::VectorXd lam_s = lambda.segment(mf_, ms_), lam_c = lambda.segment(mf_ + ms_, mc_);
  SetRigid(t, x, u);
  PrescribedAccelerations(t);
  const Eigen::VectorXd rr = RigidResidual(a, lam_s, lam_c, force_scale ? &fs_r : nullptr);

  Eigen::VectorXd phi_c(mc_);
  extra_.clear();
  CouplingRows(s_, mod.q(), phi_c, A ? &extra_ : nullptr);
  for (const Tie& tie : ties_)
    for (int k = 0; k < (tie.slopes ? 9 : 3); ++k) {
      const int uf = flex_unknown_[tie.coord + k];
      rf[uf] += lam_c[tie.row + k];
    }
  for (const Reel& rl : reels_) rf[flex_unknown_[rl.h]] += lam_c[rl.row];
  if (r) {
    r->resize(n);
    r->head(nf_) = rf;
    r->tail(nr_) = rr;
  }
  if (phi) {
    phi->resize(m);
    phi->head(mf_) = phif;
    const SimTK::Vector& qerr = matter_.getQErr(s_);
    for (int i = 0; i < ms_; ++i) (*phi)[mf_ + i] = qerr[i];
    phi->tail(mc_) = phi_c;
  }
  if (force_scale) *force_scale = std::hypot(fs_f, fs_r);
  if (!A) return;

  // ---- iteration matrix: the Model's block, then the extra blocks in a fixed order ----
  const int row_c = n + mf_ + ms_, row_s = n + mf_;
  const size_t n_coupling_rigid = extra_.size();
  for (size_t i = 0; i < n_coupling_rigid; ++i)  // transposes: ∂r_r/∂λ_c = Φ_c,xᵀ
    extra_.emplace_back(extra_[i].col(), extra_[i].row(), extra_[i].value());
  for (const Tie& tie : ties_)
    for (int k = 0; k < (tie.slopes ? 9 : 3); ++k) {
      const int uf = flex_unknown_[tie.coord + k];
      extra_.emplace_back(row_c + tie.row + k, uf, 1.0);
      extra_.emplace_back(uf, row_c + tie.row + k, 1.0);
    }
  for (const Reel& rl : reels_) {
    const int uf = flex_unknown_[rl.h];
    extra_.emplace_back(row_c + rl.row, uf, 1.0);
    extra_.emplace_back(uf, row_c + rl.row, 1.0);
  }
  if (ms_ > 0) {
    SimTK::Matrix G;
    matter_.calcG(s_, G);
    for (int i = 0; i < ms_; ++i)
      for (int k = 0; k < nr_; ++k) {
        extra_.emplace_back(row_s + i, nf_ + k, G(i, free_u_[k]));
        extra_.emplace_back(nf_ + k, row_s + i, G(i, free_u_[k]));
      }
  }
  if (nr_ > 0) {
    SimTK::Matrix M;
    matter_.calcM(s_, M);
    Eigen::MatrixXd Arr(nr_, nr_);
    for (int i = 0; i < nr_; ++i)
      for (int j = 0; j < nr_; ++j) Arr(i, j) = cM * M(free_u_[i], free_u_[j]);
    // ∂r_r/∂x and ∂r_r/∂u by central differences (Simbody gives no analytic tangent).
    const auto fd = [&](bool wrt_u, double c) {
      if (c == 0.0) return;
      for (int j = 0; j < nr_; ++j) {
        Eigen::VectorXd xp = x, up = u, xm = x, um = u;
        const double base = wrt_u ? u[j] : x[j];
        const double eps = 1e-6 * std::max(1.0, std::abs(base));
        (wrt_u ? up : xp)[j] += eps;
        (wrt_u ? um : xm)[j] -= eps;
        SetRigid(t, xp, up);
        const Eigen::VectorXd rp = RigidResidual(a, lam_s, lam_c, nullptr);
        SetRigid(t, xm, um);
        const Eigen::VectorXd rm = RigidResidual(a, lam_s, lam_c, nullptr);
        Arr.col(j) += c * (rp - rm) / (2 * eps);
      }
    };
    fd(true, cC);
    fd(false, cK);
    SetRigid(t, x, u);
    for (int i = 0; i < nr_; ++i)
      for (int j = 0; j < nr_; ++j) extra_.emplace_back(nf_ + i, nf_ + j, Arr(i, j));
  }

  const auto remap = [&](int i) { return i < nf_ ? i : i + nr_; };
  if (!have_pattern_ || model_pattern_ != mod.pattern_version() || static_cast<int>(extra_slots_.size()) != static_cast<int>(extra_.size())) {
    std::vector<Eigen::Triplet<double>> tr;
    tr.reserve(Af_.nonZeros() + extra_.size() + n + m);
    for (int c = 0; c < Af_.outerSize(); ++c)
      for (SparseMatrix::InnerIterator it(Af_, c); it; ++it) tr.emplace_back(remap(it.row()), remap(it.col()), 0.0);
    for (const auto& e : extra_) tr.emplace_back(e.row(), e.col(), 0.0);
    for (int i = 0; i < n + m; ++i) tr.emplace_back(i, i, 0.0);
    SparseMatrix P(n + m, n + m);
    P.setFromTriplets(tr.begin(), tr.end());
    P.makeCompressed();
    af_map_.resize(Af_.nonZeros());
    int k = 0;
    for (int c = 0; c < Af_.outerSize(); ++c)
      for (SparseMatrix::InnerIterator it(Af_, c); it; ++it) af_map_[k++] = FindSlot(P, remap(it.row()), remap(it.col()));
    extra_slots_.resize(extra_.size());
    for (size_t i = 0; i < extra_.size(); ++i) extra_slots_[i] = FindSlot(P, extra_[i].row(), extra_[i].col());
    for (int slot : af_map_)
      if (slot < 0) throw ComputationError("ale::bridge::CoupledDae: internal error: model entry missing from the pattern");
    for (int slot : extra_slots_)
      if (slot < 0) throw ComputationError("ale::bridge::CoupledDae: internal error: coupling entry missing from the pattern");
    *A = P;
    have_pattern_ = true;
    model_pattern_ = mod.pattern_version();
    ++pattern_version_;
  }
  if (A->rows() != n + m) throw ComputationError("ale::bridge::CoupledDae: iteration matrix of the wrong size");
  double* val = A->valuePtr();
  std::fill(val, val + A->nonZeros(), 0.0);
  const double* af = Af_.valuePtr();
  for (int k = 0; k < Af_.nonZeros(); ++k) val[af_map_[k]] += af[k];
  for (size_t i = 0; i < extra_.size(); ++i) val[extra_slots_[i]] += extra_[i].value();
}

void CoupledDae::GetState(Eigen::VectorXd* z, Eigen::VectorXd* zd, Eigen::VectorXd* zdd) const {
  Eigen::VectorXd q, v, a;
  model().GetState(&q, &v, &a);
  z->resize(nf_ + nr_);
  zd->resize(nf_ + nr_);
  zdd->resize(nf_ + nr_);
  *z << q, x_;
  *zd << v, ur_;
  *zdd << a, ar_;
}

void CoupledDae::SetState(double t, const Eigen::VectorXd& z, const Eigen::VectorXd& zd, const Eigen::VectorXd& zdd) {
  model().SetState(t, z.head(nf_), zd.head(nf_), zdd.head(nf_));
  x_ = z.tail(nr_);
  ur_ = zd.tail(nr_);
  ar_ = zdd.tail(nr_);
  SetRigid(t, x_, ur_);
  base_ = s_;
  system_.realize(base_, Stage::Velocity);
  x_base_ = x_;
  SyncFlexToState();
}

void CoupledDae::SyncFlexToState() {
  const Model& m = model();
  if (flex_.getFlexQ(base_).size() != m.num_coordinates()) return;
  flex_.setFlexQ(base_, m.q());
  flex_.setFlexQDot(base_, m.v());
  system_.realize(base_, Stage::Velocity);
}

void CoupledDae::CouplingErrors(double* position, double* slope) const {
  Eigen::VectorXd phi(mc_);
  CouplingRows(base_, model().q(), phi, nullptr);  // the accepted state
  *position = 0.0;
  *slope = 0.0;
  for (const Tie& t : ties_)
    for (int k = 0; k < (t.slopes ? 9 : 3); ++k)
      (k < 3 ? *position : *slope) = std::max(k < 3 ? *position : *slope, std::abs(phi[t.row + k]));
  for (const Reel& rl : reels_) *position = std::max(*position, std::abs(phi[rl.row]));
}

std::vector<double> CoupledDae::CouplingGeometry() const {
  std::vector<double> g;
  g.reserve(9 * ties_.size() + 2 * reels_.size());
  for (const Tie& t : ties_)
    for (const SimTK::Vec3* v : {&t.s_B, &t.ax_B, &t.ay_B})
      for (int k = 0; k < 3; ++k) g.push_back((*v)[k]);
  for (const Reel& r : reels_) g.push_back(r.h0), g.push_back(r.q0);
  return g;
}

void CoupledDae::SetCouplingGeometry(const std::vector<double>& g) {
  const std::size_t want = 9 * ties_.size() + 2 * reels_.size();
  if (g.size() != want)
    throw InvalidArgument("ale::bridge::GeneralizedAlphaStepper::restore: the checkpoint's coupling geometry has " +
                          std::to_string(g.size()) + " numbers, the couplings of this system need " + std::to_string(want) +
                          " (a system built otherwise?)");
  std::size_t i = 0;
  for (Tie& t : ties_)
    for (SimTK::Vec3* v : {&t.s_B, &t.ax_B, &t.ay_B})
      for (int k = 0; k < 3; ++k) (*v)[k] = g[i++];
  for (Reel& r : reels_) r.h0 = g[i++], r.q0 = g[i++];
}

void CoupledDae::GetRigid(Eigen::VectorXd* x, Eigen::VectorXd* u, Eigen::VectorXd* a) const {
  *x = x_;
  *u = ur_;
  *a = ar_;
}

void CoupledDae::SetRigidHistory(const Eigen::VectorXd& x, const Eigen::VectorXd& u, const Eigen::VectorXd& a) {
  if (x.size() != nr_ || u.size() != nr_ || a.size() != nr_)
    throw InvalidArgument("ale::bridge::GeneralizedAlphaStepper::restore: the checkpoint has " + std::to_string(x.size()) +
                          " rigid unknowns, this system " + std::to_string(nr_) + " free mobilities");
  // x is measured in u-space from the last Build; the accepted State (base_) is at x.
  x_ = x;
  x_base_ = x;
  ur_ = u;
  ar_ = a;
}

double CoupledDae::SimbodyConstraintError() const {
  const SimTK::Vector& qerr = matter_.getQErr(base_);
  double e = 0.0;
  for (int i = 0; i < ms_; ++i) e = std::max(e, std::abs(qerr[i]));
  return e;
}

}  // namespace ale::bridge::detail
