// Elastic force and tangent of the fixed-length element by Gauss quadrature (seed Eqs. 9, 15).
//
// Per Gauss point g with D_g = ∂S/∂X (32 x 3) and weight w_g:
//   F = e D_g,  E = ½(FᵀF − I),  S = λ tr(E) I + 2μ E  [+ β C:Ė, Ė = sym(Fᵀ Ḟ), Ḟ = ė D_g]
//   F^e (3 x 32) = Σ_g w_g F S D_gᵀ                                   (∂U/∂e)
// The 96 x 96 tangent in 3 x 3 blocks (a, b), with G = F D_gᵀ (3 x 32), C = F Fᵀ:
//   K_ab = Σ_g w_g [ λ G_a G_bᵀ + μ G_b G_aᵀ + μ (D_a·D_b) C + (D_aᵀ S D_b) I ]
// evaluated as three dense products instead of 96² per-point updates:
//   T = Σ_g w_g vec(G) vec(G)ᵀ  (one symmetric rank-n update, 96 x 96),
//   Σ_g (D_a·D_b)_g (w μ C)_g   (the geometry-only pair products Q times a n x 6 matrix),
//   Σ_g D_g (w S)_g D_gᵀ         (32 x 32).
// Kelvin–Voigt damping adds β[λ G_a Ġ_bᵀ + μ G_b Ġ_aᵀ... ]: see AddViscousTangent below.
#include <cmath>

#include <Eigen/Dense>

#include "ale/element.hpp"
#include "ale/errors.hpp"
#include "ale/invariant_elastic.hpp"
#include "ale/shape_functions.hpp"

namespace ale {
namespace {

// Per-thread scratch, sized on first use for the largest rule seen: no allocation afterwards.
struct Workspace {
  Eigen::MatrixXd F, Fd, P, X, Xd, Y, T, Td, QC, QCd, Cw, Cwd, Kg;
  int np = -1;
  bool damped = false;
  void Reserve(int n) {
    if (n == np) return;
    np = n;
    F.resize(3, 3 * n);
    Fd.resize(3, 3 * n);
    P.resize(3, 3 * n);
    X.resize(96, n);
    Xd.resize(96, n);
    Y.resize(32, 3 * n);
    T.resize(96, 96);
    Td.resize(96, 96);
    QC.resize(528, 6);
    QCd.resize(528, 9);
    Cw.resize(n, 6);
    Cwd.resize(n, 9);
    Kg.resize(32, 32);
  }
};
Workspace& GetWorkspace(int np) {
  thread_local Workspace ws;
  ws.Reserve(np);
  return ws;
}

// F = e D is a sum of 32 terms whose position part cancels (Σ ∂S_position = 0 by the
// partition of unity): with absolute positions far from the origin the cancellation costs
// digits (measured: force noise ∝ E·ε·|r|). Positions relative to the element's first node give
// the same F (and the same derivatives) with round-off of the element's size only.
inline Mat3x32 CenteredNodalVectors(const Mat3x32& e) {
  Mat3x32 c = e;
  const Vec3 r0 = e.col(0);
  for (int A = 0; A < 32; A += 4) c.col(A) -= r0;
  return c;
}

constexpr int kSym[6][2] = {{0, 0}, {1, 1}, {2, 2}, {1, 0}, {2, 0}, {2, 1}};

inline Mat3 StVenantStress(const Mat3& E, double lambda, double mu) {
  return lambda * E.trace() * Mat3::Identity() + 2.0 * mu * E;
}

// Stresses at every point into ws.P (= w F S), also returning nothing else; F in ws.F.
void StressesAtPoints(const FixedLengthTables& t, const Mat3x32& e_abs, const Mat3x32* e_dot, double lambda, double mu,
                      double beta, Workspace& ws, bool keep_S, Eigen::MatrixXd* S_out) {
  const int np = t.num_points();
  const auto& D = t.D();
  const Mat3x32 e = CenteredNodalVectors(e_abs);
  ws.F.noalias() = e * D;
  if (e_dot) ws.Fd.noalias() = (*e_dot) * D;
  for (int g = 0; g < np; ++g) {
    const Mat3 F = ws.F.block<3, 3>(0, 3 * g);
    const Mat3 E = 0.5 * (F.transpose() * F - Mat3::Identity());
    Mat3 S = StVenantStress(E, lambda, mu);
    if (e_dot) {
      const Mat3 Fd = ws.Fd.block<3, 3>(0, 3 * g);
      const Mat3 FtFd = F.transpose() * Fd;
      const Mat3 Ed = 0.5 * (FtFd + FtFd.transpose());
      S += beta * StVenantStress(Ed, lambda, mu);
    }
    const double w = t.weights()[g];
    ws.P.block<3, 3>(0, 3 * g).noalias() = w * F * S;
    if (keep_S) S_out->block<3, 3>(0, 3 * g) = w * S;
  }
}

}  // namespace

void SolidElement::CalcElasticForce(const FixedLengthTables& t, const Mat3x32& e, const Mat3x32* e_dot,
                                    Vec96* f) const {
  const double beta = options_.stiffness_damping;
  if (beta == 0.0) e_dot = nullptr;
  if (t.invariant()) {
    t.invariant()->CalcForce(e, e_dot, beta, f);
    return;
  }
  Workspace& ws = GetWorkspace(t.num_points());
  StressesAtPoints(t, e, e_dot, material_.Lambda(), material_.Mu(), beta, ws, false, nullptr);
  Eigen::Map<Mat3x32> fm(f->data());
  fm.noalias() = ws.P * t.D().transpose();
}

void SolidElement::CalcElasticForceAndTangent(const FixedLengthTables& t, const Mat3x32& e, const Mat3x32* e_dot,
                                              Vec96* f, Mat96* K, Mat96* R) const {
  const double beta = options_.stiffness_damping;
  if (beta == 0.0) e_dot = nullptr;
  if (t.invariant()) {
    t.invariant()->CalcForceAndTangent(e, e_dot, beta, f, K, R);
    return;
  }
  const double lambda = material_.Lambda(), mu = material_.Mu();
  const int np = t.num_points();
  const auto& D = t.D();
  Workspace& ws = GetWorkspace(np);
  StressesAtPoints(t, e, e_dot, lambda, mu, beta, ws, true, &ws.Y);  // ws.Y holds w S per point for now
  Eigen::Map<Mat3x32> fm(f->data());
  fm.noalias() = ws.P * D.transpose();

  // Geometric part D (wS) Dᵀ, and the per-point vectors of G = F D_gᵀ.
  for (int g = 0; g < np; ++g) {
    const double sw = std::sqrt(t.weights()[g]);
    const Mat3 F = ws.F.block<3, 3>(0, 3 * g);
    Eigen::Map<Mat3x32> G(ws.X.col(g).data());
    G.noalias() = (sw * F) * D.middleCols<3>(3 * g).transpose();
    const Mat3 C = ws.F.block<3, 3>(0, 3 * g) * F.transpose();
    for (int s = 0; s < 6; ++s) ws.Cw(g, s) = t.weights()[g] * mu * C(kSym[s][0], kSym[s][1]);
    if (e_dot) {
      const Mat3 Fd = ws.Fd.block<3, 3>(0, 3 * g);
      Eigen::Map<Mat3x32> Gd(ws.Xd.col(g).data());
      Gd.noalias() = (sw * Fd) * D.middleCols<3>(3 * g).transpose();
      const Mat3 Cd = F * Fd.transpose();  // F Ḟᵀ
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) ws.Cwd(g, 3 * i + j) = t.weights()[g] * mu * beta * Cd(i, j);
    }
  }
  // Y <- D_g (w S)_g, then Kg = Y Dᵀ (symmetric; only the lower triangle is used).
  for (int g = 0; g < np; ++g) {
    const Mat3 wS = ws.Y.block<3, 3>(0, 3 * g);
    ws.Y.middleCols<3>(3 * g).noalias() = D.middleCols<3>(3 * g) * wS;
  }
  ws.Kg.triangularView<Eigen::Lower>() = ws.Y * D.transpose();
  ws.T.setZero();
  ws.T.selfadjointView<Eigen::Lower>().rankUpdate(ws.X);
  ws.QC.noalias() = t.pair_products() * ws.Cw;
  if (e_dot) {
    ws.Td.noalias() = ws.X * ws.Xd.transpose();  // Σ w vec(G) vec(Ġ)ᵀ
    ws.QCd.noalias() = t.pair_products() * ws.Cwd;
  }
  const auto Tl = [&](int r, int s) { return r >= s ? ws.T(r, s) : ws.T(s, r); };
  int row = 0;
  for (int a = 0; a < 32; ++a) {
    for (int b = 0; b <= a; ++b, ++row) {
      Mat3 Km;  // material part (λ, μ terms); symmetric overall, block(b,a) = block(a,b)ᵀ
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) Km(i, j) = lambda * Tl(3 * a + i, 3 * b + j) + mu * Tl(3 * b + i, 3 * a + j);
      for (int s = 0; s < 6; ++s) {
        const int i = kSym[s][0], j = kSym[s][1];
        Km(i, j) += ws.QC(row, s);
        if (i != j) Km(j, i) += ws.QC(row, s);
      }
      Mat3 Kab = Km;
      Kab.diagonal().array() += ws.Kg(a, b);
      K->block<3, 3>(3 * a, 3 * b) = Kab;
      K->block<3, 3>(3 * b, 3 * a) = Kab.transpose();
      if (R) {
        R->block<3, 3>(3 * a, 3 * b) = beta * Km;
        R->block<3, 3>(3 * b, 3 * a) = beta * Km.transpose();
      }
    }
  }
  if (R && !e_dot) R->setZero();
  if (e_dot) {
    // Viscous stress depends on F through Ė = sym(FᵀḞ): ∂/∂e adds, for block (a, b),
    // β Σ_g w [λ G_a Ġ_bᵀ + μ Ġ_a G_bᵀ... ] written with Td = Σ w vec(G)vec(Ġ)ᵀ:
    //   β λ Td(3a+i, 3b+j) + β μ Td(3b+i, 3a+j)... see derivation in docs; plus μβ (D_a·D_b)(FḞᵀ)_ij.
    row = 0;
    for (int a = 0; a < 32; ++a) {
      for (int b = 0; b <= a; ++b, ++row) {
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) {
            (*K)(3 * a + i, 3 * b + j) +=
                beta * (lambda * ws.Td(3 * a + i, 3 * b + j) + mu * ws.Td(3 * b + i, 3 * a + j)) +
                ws.QCd(row, 3 * i + j);
            if (a != b) {
              (*K)(3 * b + i, 3 * a + j) +=
                  beta * (lambda * ws.Td(3 * b + i, 3 * a + j) + mu * ws.Td(3 * a + i, 3 * b + j)) +
                  ws.QCd(row, 3 * i + j);
            }
          }
      }
    }
  }
}

double SolidElement::CalcStrainEnergy(const FixedLengthTables& t, const Mat3x32& e) const {
  if (t.invariant()) return t.invariant()->CalcEnergy(e);
  const double lambda = material_.Lambda(), mu = material_.Mu();
  Workspace& ws = GetWorkspace(t.num_points());
  ws.F.noalias() = CenteredNodalVectors(e) * t.D();
  double U = 0.0;
  for (int g = 0; g < t.num_points(); ++g) {
    const Mat3 F = ws.F.block<3, 3>(0, 3 * g);
    const Mat3 E = 0.5 * (F.transpose() * F - Mat3::Identity());
    U += t.weights()[g] * (0.5 * lambda * E.trace() * E.trace() + mu * E.squaredNorm());
  }
  return U;
}

}  // namespace ale

namespace ale {

Eigen::Matrix<double, 6, 1> SolidElement::CalcGreenStrain(double c, const Mat3x32& e, double xi, double eta,
                                                          double zeta) const {
  ThrowIfNotPositive("ale::SolidElement::CalcGreenStrain", "c", c);
  const MaterialPointShape s = EvaluateShape(a_, b_, 0.0, c, 0.5 * (xi + 1) * a_, 0.5 * (eta + 1) * b_, 0.5 * (zeta + 1) * c);
  const Mat3 F = CenteredNodalVectors(e) * s.D;
  const Mat3 C = F.transpose() * F;
  Eigen::Matrix<double, 6, 1> eps;  // seed Eq. 13 order: xx, yy, hh, xy, yh, hx (engineering shear)
  eps << 0.5 * (C(0, 0) - 1), 0.5 * (C(1, 1) - 1), 0.5 * (C(2, 2) - 1), C(0, 1), C(1, 2), C(2, 0);
  return eps;
}

}  // namespace ale
