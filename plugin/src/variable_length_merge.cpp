// Conservative remap of a boundary-element merge: see variable_length_merge.hpp.
#include "variable_length_merge.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <Eigen/Dense>

#include "ale/errors.hpp"
#include "ale/quadrature.hpp"
#include "ale/shape_functions.hpp"

namespace ale::detail {
namespace {

double LayerH(const Model& m, int body, int l) { return m.q()[m.body_offset(body) + m.mesh(body).layer_coordinate(l)]; }

// The new mesh at a sample: the global base index (x component) of each of the element's 32
// nodal vectors, its shape data, and the rates of its two material coordinates.
struct NewPoint {
  std::array<int, 32> base;
  MaterialPointShape s;
  double hd[2];
};

NewPoint Evaluate(const Model& m, int body, int first, const Vec3& X) {
  const BoxMesh& mesh = m.mesh(body);
  const int off = m.body_offset(body);
  const int iz = X[2] < LayerH(m, body, first + 1) ? first : first + 1;
  int ix, iy;
  double xi, eta;
  mesh.LocateInSection(X[0], X[1], &ix, &iy, &xi, &eta);
  const auto dofs = mesh.element_coordinates(mesh.element(ix, iy, iz));
  NewPoint p;
  for (int A = 0; A < 32; ++A) p.base[A] = off + dofs[3 * A];
  const double h1 = m.q()[off + dofs[96]], h2 = m.q()[off + dofs[97]];
  p.hd[0] = m.v()[off + dofs[96]];
  p.hd[1] = m.v()[off + dofs[97]];
  const double a = mesh.element_a(), b = mesh.element_b();
  p.s = EvaluateShape(a, b, h1, h2, 0.5 * (xi + 1) * a, 0.5 * (eta + 1) * b, X[2]);
  return p;
}

}  // namespace

MergePatch::MergePatch(const Model& m, int body, int first) : body_(body), first_(first) {
  const BoxMesh& mesh = m.mesh(body);
  ThrowIfNot(first >= 0 && first + 3 < mesh.num_layers(), "ale::detail::MergePatch", "first", first,
             "must leave three elements up to the exit");
  const GaussRule1D& g = GaussLegendre(4);
  const double a = mesh.element_a(), b = mesh.element_b(), rho = m.element(body).material().rho;
  for (int k = first; k < first + 3; ++k) {
    const double h1 = LayerH(m, body, k), h2 = LayerH(m, body, k + 1), c = h2 - h1;
    for (int iy = 0; iy < mesh.ny(); ++iy)
      for (int ix = 0; ix < mesh.nx(); ++ix)
        for (int i = 0; i < 4; ++i)
          for (int j = 0; j < 4; ++j)
            for (int l = 0; l < 4; ++l) {
              Sample s;
              // strictly inside the cell, so that the containing element is unambiguous
              s.X = Vec3(a * (ix + 0.5 * (1 + g.points[i])), b * (iy + 0.5 * (1 + g.points[j])),
                         h1 + 0.5 * (1 + g.points[l]) * c);
              s.w = rho * g.weights[i] * g.weights[j] * g.weights[l] * a * b * c / 8.0;
              m.Interpolate(body, s.X, m.q(), false, &s.r, &s.F);
              m.Interpolate(body, s.X, m.v(), true, &s.rd, nullptr);
              samples_.push_back(s);
            }
  }
}

void MergePatch::Remap(Model* model, const Vec3& about, double e_target) const {
  Model& m = *model;
  const BoxMesh& mesh = m.mesh(body_);
  const int off = m.body_offset(body_);
  const int interior = first_ + 1, exit = first_ + 2;
  ThrowIfNot(exit == mesh.num_layers() - 1, "ale::detail::MergePatch::Remap", "layers", mesh.num_layers(),
             "do not match the merged patch");
  // Unknown nodal vectors: all four of each interior node, the axial slope of each exit node.
  std::map<int, int> unknown;  // global base index -> unknown number
  for (int n : mesh.LayerNodes(interior))
    for (int k = 0; k < 4; ++k) unknown.emplace(off + mesh.node_coordinate(n, 3 * k), static_cast<int>(unknown.size()));
  for (int n : mesh.LayerNodes(exit)) unknown.emplace(off + mesh.node_coordinate(n, 9), static_cast<int>(unknown.size()));
  const int nd = static_cast<int>(unknown.size());
  std::vector<NewPoint> pts;
  pts.reserve(samples_.size());
  for (const Sample& s : samples_) pts.push_back(Evaluate(m, body_, first_, s.X));
  const double ell = LayerH(m, body_, exit) - LayerH(m, body_, interior);

  // Per sample: the unknowns it touches (unknown number, slot) and the fixed slots.
  struct Touch {
    std::vector<std::pair<int, int>> un;
    std::vector<int> fixed;
  };
  std::vector<Touch> touch(samples_.size());
  for (size_t g = 0; g < samples_.size(); ++g)
    for (int sl = 0; sl < 32; ++sl) {
      const auto it = unknown.find(pts[g].base[sl]);
      if (it != unknown.end())
        touch[g].un.emplace_back(it->second, sl);
      else
        touch[g].fixed.push_back(sl);
    }
  // The mass-type matrix Σ w S_u S_v of the unknowns (the same for every component).
  Eigen::MatrixXd Ms = Eigen::MatrixXd::Zero(nd, nd);
  for (size_t g = 0; g < samples_.size(); ++g)
    for (const auto& [u, su] : touch[g].un)
      for (const auto& [v, sv] : touch[g].un) Ms(u, v) += samples_[g].w * pts[g].s.S[su] * pts[g].s.S[sv];

  // ---- positions: min over the unknowns of the strain energy of the difference field,
  //      ½ Σ dV ΔE : C : ΔE with ΔE = sym(F_oldᵀ ΔF) (the Green strain of r_new − r_old,
  //      linearised at the old state), plus a vanishing position term for definiteness
  Eigen::VectorXd q = m.q();
  {
    const Material& mat = m.element(body_).material();
    const double lam = mat.Lambda(), mu = mat.Mu(), rho = mat.rho;
    const ElasticLaw law = ElasticLaw::Of(mat, m.element(body_).options().locking);  // the element's own law
    const double reg = 1e-9 * mu / (ell * ell);
    const int nu = 3 * nd;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(nu, nu);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(nu);
    Eigen::MatrixXd B(6, nu);
    for (size_t gi = 0; gi < samples_.size(); ++gi) {
      const Sample& s = samples_[gi];
      const NewPoint& p = pts[gi];
      const double dV = s.w / rho;
      // the difference field at the sample, with the unknowns at zero
      Vec3 r0 = Vec3::Zero();
      Mat3 F0 = Mat3::Zero();
      for (int sl : touch[gi].fixed) {
        const Vec3 e = q.segment<3>(p.base[sl]);
        r0 += p.s.S[sl] * e;
        F0 += e * p.s.D.row(sl);
      }
      const Mat3 dF0 = F0 - s.F;
      const Vec3 dr0 = r0 - s.r;
      // ΔE = sym(Fᵀ ΔF) in Voigt order xx, yy, hh, 2xy, 2yh, 2hx as a linear function B U + e0
      const auto strain = [&](const Mat3& dF) {
        const Mat3 E = 0.5 * (s.F.transpose() * dF + dF.transpose() * s.F);
        Eigen::Matrix<double, 6, 1> v;
        v << E(0, 0), E(1, 1), E(2, 2), 2 * E(0, 1), 2 * E(1, 2), 2 * E(2, 0);
        return v;
      };
      const Eigen::Matrix<double, 6, 1> e0 = strain(dF0);
      B.setZero();
      for (const auto& [u, su] : touch[gi].un)
        for (int i = 0; i < 3; ++i) {
          Mat3 dF = Mat3::Zero();
          dF.row(i) = p.s.D.row(su);  // ∂F/∂e_{u,i}: e_i ⊗ D_u
          B.col(3 * u + i) = strain(dF);
        }
      Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Zero();
      if (law.decoupled) {  // Locking::kDecoupled (material.hpp)
        C.topLeftCorner<2, 2>().setConstant(law.lambda_t);
        C(2, 2) = law.kappa_h;
      } else {
        C.topLeftCorner<3, 3>().setConstant(lam);
      }
      for (int k = 0; k < 3; ++k) C(k, k) += 2 * mu;
      for (int k = 3; k < 6; ++k) C(k, k) = mu;
      H.noalias() += dV * B.transpose() * C * B;
      g.noalias() += dV * B.transpose() * (C * e0);
      for (const auto& [u, su] : touch[gi].un)
        for (const auto& [v, sv] : touch[gi].un)
          for (int i = 0; i < 3; ++i) H(3 * u + i, 3 * v + i) += reg * dV * p.s.S[su] * p.s.S[sv];
      for (const auto& [u, su] : touch[gi].un) g.segment<3>(3 * u) += reg * dV * p.s.S[su] * dr0;
    }
    const Eigen::VectorXd U = H.ldlt().solve(-g);
    for (const auto& [base, u] : unknown) q.segment<3>(base) = U.segment<3>(3 * u);
  }
  m.upd_q() = q;

  // ---- velocities: mass-weighted projection with the patch's momenta kept (KKT, 3 nd + 6)
  const Eigen::VectorXd& vq = m.v();
  std::vector<Vec3> known(samples_.size());  // ṙ of the fixed slots and of the material-coordinate rates
  std::vector<Vec3> rnew(samples_.size());
  for (size_t g = 0; g < samples_.size(); ++g) {
    const NewPoint& p = pts[g];
    Vec3 k = Vec3::Zero(), r = Vec3::Zero();
    for (int sl = 0; sl < 32; ++sl) {
      const Vec3 e = q.segment<3>(p.base[sl]);
      r += p.s.S[sl] * e;
      k += (p.hd[0] * p.s.S_h[0][sl] + p.hd[1] * p.s.S_h[1][sl]) * e;
    }
    for (int sl : touch[g].fixed) k += p.s.S[sl] * vq.segment<3>(p.base[sl]);
    known[g] = k;
    rnew[g] = r;
  }
  const int nv = 3 * nd;
  Eigen::MatrixXd Av = Eigen::MatrixXd::Zero(nv, nv);
  for (int u = 0; u < nd; ++u)
    for (int v = 0; v < nd; ++v)
      for (int i = 0; i < 3; ++i) Av(3 * u + i, 3 * v + i) = Ms(u, v);
  Eigen::VectorXd bv = Eigen::VectorXd::Zero(nv);
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(6, nv);
  Eigen::VectorXd d = Eigen::VectorXd::Zero(6);
  for (size_t g = 0; g < samples_.size(); ++g) {
    const Sample& s = samples_[g];
    const Vec3 target = s.rd - known[g];
    const Vec3 rho = rnew[g] - about;
    Mat3 skew;
    skew << 0, -rho.z(), rho.y(), rho.z(), 0, -rho.x(), -rho.y(), rho.x(), 0;
    for (const auto& [u, su] : touch[g].un) {
      const double wS = s.w * pts[g].s.S[su];
      bv.segment<3>(3 * u) += wS * target;
      C.block<3, 3>(0, 3 * u) += wS * Mat3::Identity();
      C.block<3, 3>(3, 3 * u) += wS * skew;
    }
    d.head<3>() += s.w * (s.rd - known[g]);
    d.tail<3>() += s.w * ((s.r - about).cross(s.rd) - rho.cross(known[g]));
  }
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(nv + 6, nv + 6);
  K.topLeftCorner(nv, nv) = Av;
  K.topRightCorner(nv, 6) = C.transpose();
  K.bottomLeftCorner(6, nv) = C;
  Eigen::VectorXd rhs(nv + 6);
  rhs << bv, d;
  const Eigen::PartialPivLU<Eigen::MatrixXd> kkt(K);
  Eigen::VectorXd U = kkt.solve(rhs).head(nv);
  const auto set_velocities = [&](const Eigen::VectorXd& Uv) {
    Eigen::VectorXd v = m.v();
    for (const auto& [base, u] : unknown) v.segment<3>(base) = Uv.segment<3>(3 * u);
    m.upd_v() = v;
  };
  set_velocities(U);

  // ---- energy: scale the momentum-free part of the patch velocity (see the header)
  {
    const double delta = e_target - m.CalcEnergies().total();
    // gradient of the patch's kinetic energy ½ Σ w |ṙ|² with respect to U
    Eigen::VectorXd grad = Av * U;
    for (size_t g = 0; g < samples_.size(); ++g)
      for (const auto& [u, su] : touch[g].un) grad.segment<3>(3 * u) += samples_[g].w * pts[g].s.S[su] * known[g];
    const Eigen::LDLT<Eigen::MatrixXd> Al(Av);
    const Eigen::VectorXd y = Al.solve(grad);
    const Eigen::MatrixXd AiCt = Al.solve(C.transpose());
    const Eigen::VectorXd dir = y - AiCt * (C * AiCt).ldlt().solve(C * y);
    const double kappa = dir.dot(Av * dir);
    // Only a modest correction is made: the deformation velocity of the patch scaled by at most
    // 1 ± 1/2. A larger one (the energy jump exceeds what the patch's motion can carry: a stiffer
    // coarse mesh, see docs/variable_length.md) would change the motion, not restore the energy.
    const double disc = kappa > 0.0 && std::isfinite(delta) ? 1.0 + 2.0 * delta / kappa : -1.0;
    if (disc >= 0.25 && disc <= 2.25) {
      U += (std::sqrt(disc) - 1.0) * dir;
      set_velocities(U);
    }
  }

  // The integrator's history (accelerations, pseudo-accelerations) stays that of the surviving
  // coordinates: a projection of it measured worse (a step cut and 2 % more Newton iterations on
  // the oscillating deployment) than keeping the values the same material layers had.
}

}  // namespace ale::detail
