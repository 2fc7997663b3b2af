// Elastic force and tangent of the fixed-length element by Gauss quadrature (seed Eqs. 9, 15).
//
// Per Gauss point g with D_g = ∂S/∂X (32 x 3) and weight w_g:
//   F = e D_g,  E = ½(FᵀF − I),  S = λ tr(E) I + 2μ E  [+ β C:Ė, Ė = sym(Fᵀ Ḟ), Ḟ = ė D_g]
//   F^e (3 x 32) = Σ_g w_g F S D_gᵀ                                   (∂U/∂e)
// Stresses and force are evaluated 8 points at a time (one vector lane per point).
// The 96 x 96 tangent in 3 x 3 blocks (a, b), with G = F D_gᵀ (3 x 32), C = F Fᵀ:
//   K_ab = Σ_g w_g [ λ G_a G_bᵀ + μ G_b G_aᵀ + μ (D_a·D_b) C + (D_aᵀ S D_b) I ]
// evaluated as three dense products instead of 96² per-point updates:
//   T = Σ_g w_g vec(Gᵀ) vec(Gᵀ)ᵀ (one symmetric rank-n update, 96 x 96, coordinates in component
//                                  order 32 i + A so that the assembly reads with unit stride),
//   Σ_g (D_a·D_b)_g (w μ C)_g    (the geometry-only pair products Q times a n x 6 matrix),
//   Σ_g D_g (w S)_g D_gᵀ          (32 x 32),
// each by a register-tiled kernel (no heap allocation, unlike Eigen's blocked GEMM at these sizes).
// Kelvin–Voigt damping adds β[λ G_a Ġ_bᵀ + μ G_b Ġ_aᵀ] + μβ (D_a·D_b) F Ḟᵀ (Ė depends on e through F).
#include <algorithm>
#include <cmath>
#include <cstddef>

#include <Eigen/Dense>

#include "ale/element.hpp"
#include "ale/errors.hpp"
#include "ale/invariant_elastic.hpp"
#include "ale/shape_functions.hpp"

namespace ale {
namespace {

// The point-vectorised tables of a FixedLengthTables (its private Dv_, wv_).
struct FixedLengthTablesView {
  int np;
  const double* Dv;
  const double* wv;
};

// Per-thread scratch, sized on first use for the largest rule seen: no allocation afterwards.
struct Workspace {
  Eigen::MatrixXd F, Fd, Y, X, Xd, T, Td, TdT, QC, QCd, QU, QUd, Cw, Cwd, Kg;
  int np = -1;
  void Reserve(int n) {
    if (n == np) return;
    np = n;
    F.resize(3, 3 * n);
    Fd.resize(3, 3 * n);
    Y.resize(32, 3 * n);
    X.resize(96, n);
    Xd.resize(96, n);
    T.resize(96, 96);
    Td.resize(96, 96);
    TdT.resize(96, 96);
    QC.resize(528, 6);
    QCd.resize(528, 9);
    QU.resize(32, 6 * 32);
    QUd.resize(32, 9 * 32);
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
constexpr int kSymIndex[3][3] = {{0, 3, 4}, {3, 1, 5}, {4, 5, 2}};  // (i, j) -> s of kSym

// ---------------------------------------------------------------------------------------------
// Register-tiled kernels on 8-wide double vectors (GCC/Clang vector extensions: AVX-512 zmm
// registers under -march=native on this machine, lowered to narrower instructions elsewhere).
typedef double v8d __attribute__((vector_size(64), __may_alias__, aligned(8)));
inline v8d Splat8(double x) { return v8d{x, x, x, x, x, x, x, x}; }
inline v8d Load8(const double* p) { return *reinterpret_cast<const v8d*>(p); }
inline void Store8(double* p, v8d v) { *reinterpret_cast<v8d*>(p) = v; }

// C(0:8MV, 0:NR) = Σ_k A(0:8MV, k) B(c, k): A column-major (leading dimension lda), B(c, k) at
// B[c·bsc + k·bsk], C column-major (ldc). 8MV·NR accumulators stay in registers.
template <int MV, int NR>
inline void TileABt(const double* A, int lda, const double* B, int bsc, int bsk, int K, double* C, int ldc) {
  v8d acc[NR][MV];
  for (int c = 0; c < NR; ++c)
    for (int v = 0; v < MV; ++v) acc[c][v] = Splat8(0.0);
  for (int k = 0; k < K; ++k) {
    v8d a[MV];
    for (int v = 0; v < MV; ++v) a[v] = Load8(A + static_cast<std::ptrdiff_t>(k) * lda + 8 * v);
    const double* b = B + static_cast<std::ptrdiff_t>(k) * bsk;
    for (int c = 0; c < NR; ++c) {
      const v8d bc = Splat8(b[c * bsc]);
      for (int v = 0; v < MV; ++v) acc[c][v] += a[v] * bc;
    }
  }
  for (int c = 0; c < NR; ++c)
    for (int v = 0; v < MV; ++v) Store8(C + static_cast<std::ptrdiff_t>(c) * ldc + 8 * v, acc[c][v]);
}

// T = X Xᵀ (96 x 96, full symmetric) for X 96 x K column-major: the 8-column tiles of the lower
// triangle (rows from the tile's first column down), then the strict upper triangle mirrored.
inline void SymRankK96(const double* X, int K, double* T) {
  for (int C = 0; C < 12; ++C) {
    int r = 8 * C;
    for (; 96 - r >= 24; r += 24) TileABt<3, 8>(X + r, 96, X + 8 * C, 1, 96, K, T + 96 * 8 * C + r, 96);
    if (96 - r == 16) TileABt<2, 8>(X + r, 96, X + 8 * C, 1, 96, K, T + 96 * 8 * C + r, 96);
    if (96 - r == 8) TileABt<1, 8>(X + r, 96, X + 8 * C, 1, 96, K, T + 96 * 8 * C + r, 96);
  }
  for (int c = 0; c < 96; ++c)
    for (int r = 0; r < c; ++r) T[96 * c + r] = T[96 * r + c];
}

// U = X Zᵀ (96 x 96, general) for X, Z 96 x K column-major, and Ut = its transpose.
inline void RankK96(const double* X, const double* Z, int K, double* U, double* Ut) {
  for (int C = 0; C < 12; ++C)
    for (int r = 0; r < 96; r += 24) TileABt<3, 8>(X + r, 96, Z + 8 * C, 1, 96, K, U + 96 * 8 * C + r, 96);
  for (int c = 0; c < 96; ++c)
    for (int r = 0; r < 96; ++r) Ut[96 * r + c] = U[96 * c + r];
}

// Kg = Y Dᵀ (32 x 32, full symmetric) for Y, D 32 x K column-major (lower 8-column tiles, mirrored).
inline void SymProduct32(const double* Y, const double* D, int K, double* Kg) {
  TileABt<2, 8>(Y, 32, D, 1, 32, K, Kg, 32);
  TileABt<2, 8>(Y + 16, 32, D, 1, 32, K, Kg + 16, 32);
  TileABt<3, 8>(Y + 8, 32, D + 8, 1, 32, K, Kg + 32 * 8 + 8, 32);
  TileABt<2, 8>(Y + 16, 32, D + 16, 1, 32, K, Kg + 32 * 16 + 16, 32);
  TileABt<1, 8>(Y + 24, 32, D + 24, 1, 32, K, Kg + 32 * 24 + 24, 32);
  for (int c = 0; c < 32; ++c)
    for (int r = 0; r < c; ++r) Kg[32 * c + r] = Kg[32 * r + c];
}

// QU_s = unpacked Σ_g Q_g W_g(s) for the NS columns s of W (np x NS): the packed product
// (528 x NS) into QC, then each column spread over a full symmetric 32 x 32 matrix QU_s.
template <int NS>
void PairProducts(const Eigen::MatrixXd& Q, const Eigen::MatrixXd& W, Eigen::MatrixXd* QC, Eigen::MatrixXd* QU) {
  const int np = static_cast<int>(Q.cols());
  for (int r = 0; r < 528; r += 16) TileABt<2, NS>(Q.data() + r, 528, W.data(), np, 1, np, QC->data() + r, 528);
  for (int s = 0; s < NS; ++s) {
    double* U = QU->data() + 1024 * s;
    const double* qc = QC->data() + 528 * s;
    int row = 0;
    for (int a = 0; a < 32; ++a)
      for (int b = 0; b <= a; ++b, ++row) U[32 * b + a] = U[32 * a + b] = qc[row];
  }
}

// Stresses and force with the Gauss points vectorised 8 at a time (the tables' Dv layout; padded
// points have zero D and weight). f = Σ_g w F S D_gᵀ; with `per_point`, F (and Ḟ) of every point
// into ws.F (ws.Fd) and w S into ws.Y (3 x 3 blocks in its first three rows).
void StressesAndForce(const FixedLengthTablesView& t, const Mat3x32& e_abs, const Mat3x32* e_dot, double lambda,
                      double mu, double beta, Workspace& ws, bool per_point, Vec96* f) {
  const Mat3x32 e = CenteredNodalVectors(e_abs);
  const int np = t.np, nblk = (np + 7) / 8;
  alignas(64) v8d acc[96];  // acc[3A + i]: per-lane partial sums of f(i, A)
  for (int r = 0; r < 96; ++r) acc[r] = Splat8(0.0);
  const double two_mu = 2.0 * mu;
  for (int blk = 0; blk < nblk; ++blk) {
    const double* Db = t.Dv + static_cast<std::ptrdiff_t>(blk) * 3 * 32 * 8;
    v8d F[3][3], Fd[3][3];
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) F[i][k] = Fd[i][k] = Splat8(0.0);
    for (int k = 0; k < 3; ++k)
      for (int A = 0; A < 32; ++A) {
        const v8d d = Load8(Db + (k * 32 + A) * 8);
        for (int i = 0; i < 3; ++i) F[i][k] += e(i, A) * d;
        if (e_dot)
          for (int i = 0; i < 3; ++i) Fd[i][k] += (*e_dot)(i, A) * d;
      }
    // S = λ tr E I + 2μ E, E = ½(FᵀF − I)  [+ β (λ tr Ė I + 2μ Ė), Ė = sym(FᵀḞ)]; lower triangle, then mirrored
    v8d S[3][3];
    for (int k = 0; k < 3; ++k)
      for (int l = 0; l <= k; ++l) S[k][l] = 0.5 * (F[0][k] * F[0][l] + F[1][k] * F[1][l] + F[2][k] * F[2][l]);
    for (int k = 0; k < 3; ++k) S[k][k] -= Splat8(0.5);
    const v8d tr = S[0][0] + S[1][1] + S[2][2];
    for (int k = 0; k < 3; ++k)
      for (int l = 0; l <= k; ++l) S[k][l] = two_mu * S[k][l];
    for (int k = 0; k < 3; ++k) S[k][k] += lambda * tr;
    if (e_dot) {
      v8d Ed[3][3];
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l <= k; ++l)
          Ed[k][l] = 0.5 * (F[0][k] * Fd[0][l] + F[1][k] * Fd[1][l] + F[2][k] * Fd[2][l] + Fd[0][k] * F[0][l] +
                            Fd[1][k] * F[1][l] + Fd[2][k] * F[2][l]);
      const v8d trd = Ed[0][0] + Ed[1][1] + Ed[2][2];
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l <= k; ++l) S[k][l] += (beta * two_mu) * Ed[k][l];
      for (int k = 0; k < 3; ++k) S[k][k] += (beta * lambda) * trd;
    }
    for (int k = 0; k < 3; ++k)
      for (int l = k + 1; l < 3; ++l) S[k][l] = S[l][k];
    const v8d w = Load8(t.wv + 8 * blk);
    v8d P[3][3];  // w F S
    for (int i = 0; i < 3; ++i)
      for (int l = 0; l < 3; ++l) P[i][l] = w * (F[i][0] * S[0][l] + F[i][1] * S[1][l] + F[i][2] * S[2][l]);
    for (int A = 0; A < 32; ++A) {
      const v8d d0 = Load8(Db + A * 8), d1 = Load8(Db + (32 + A) * 8), d2 = Load8(Db + (64 + A) * 8);
      for (int i = 0; i < 3; ++i) acc[3 * A + i] += P[i][0] * d0 + P[i][1] * d1 + P[i][2] * d2;
    }
    if (per_point) {
      const int lanes = std::min(8, np - 8 * blk);
      for (int lane = 0; lane < lanes; ++lane) {
        const int g = 8 * blk + lane;
        for (int k = 0; k < 3; ++k)
          for (int i = 0; i < 3; ++i) {
            ws.F(i, 3 * g + k) = F[i][k][lane];
            if (e_dot) ws.Fd(i, 3 * g + k) = Fd[i][k][lane];
            ws.Y(i, 3 * g + k) = w[lane] * S[i][k][lane];
          }
      }
    }
  }
  double* fp = f->data();
  for (int r = 0; r < 96; ++r) {
    const v8d a = acc[r];
    fp[r] = ((a[0] + a[4]) + (a[1] + a[5])) + ((a[2] + a[6]) + (a[3] + a[7]));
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
  StressesAndForce(FixedLengthTablesView{t.num_points(), t.Dv_.data(), t.wv_.data()}, e, e_dot, material_.Lambda(),
                   material_.Mu(), beta, ws, false, f);
}

void SolidElement::CalcElasticForceAndTangent(const FixedLengthTables& t, const Mat3x32& e, const Mat3x32* e_dot,
                                              Vec96* f, Mat96* K, Mat96* R, const Mat3x32* de) const {
  const double beta = options_.stiffness_damping;
  if (beta == 0.0) e_dot = nullptr;
  if (t.invariant()) {
    t.invariant()->CalcForceAndTangent(e, e_dot, beta, f, K, R, de);
    return;
  }
  const double lambda = material_.Lambda(), mu = material_.Mu();
  const int np = t.num_points();
  const auto& D = t.D();
  Workspace& ws = GetWorkspace(np);
  StressesAndForce(FixedLengthTablesView{np, t.Dv_.data(), t.wv_.data()}, e, e_dot, lambda, mu, beta, ws, true, f);

  // Coordinates in component order: row 32 i + A of X is G(i, A) = √w (F D_A)_i at the point of
  // its column, so T(32i+a, 32j+b) = Σ_g w G(i,a) G(j,b) and K(3a+i, 3b+j) reads every term with
  // unit stride in a. Per point also Y_g = D_g (wS)_g for Kg = Σ_g D_g (wS)_g D_gᵀ.
  for (int g = 0; g < np; ++g) {
    const double w = t.weights()[g];
    const double sw = std::sqrt(w);
    const Mat3 F = ws.F.block<3, 3>(0, 3 * g);
    const Eigen::Map<const Mat32x3> Dg(D.data() + 96 * g);
    Eigen::Map<Mat32x3>(ws.X.col(g).data()).noalias() = Dg * (sw * F).transpose();
    const Mat3 C = F * F.transpose();
    for (int s = 0; s < 6; ++s) ws.Cw(g, s) = w * mu * C(kSym[s][0], kSym[s][1]);
    Mat3 wS = ws.Y.block<3, 3>(0, 3 * g);
    if (de) {  // mixed-stress tangent: S* = C : (E − ½ ΔFᵀΔF)
      const Mat3 dF = *de * Dg;
      const Mat3 dE = -0.5 * dF.transpose() * dF;
      wS += w * (lambda * dE.trace() * Mat3::Identity() + 2.0 * mu * dE);
    }
    ws.Y.middleCols<3>(3 * g).noalias() = Dg * wS;
    if (e_dot) {
      const Mat3 Fd = ws.Fd.block<3, 3>(0, 3 * g);
      Eigen::Map<Mat32x3>(ws.Xd.col(g).data()).noalias() = Dg * (sw * Fd).transpose();
      const Mat3 Cd = F * Fd.transpose();  // F Ḟᵀ
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) ws.Cwd(g, 3 * i + j) = w * mu * beta * Cd(i, j);
    }
  }
  SymProduct32(ws.Y.data(), D.data(), 3 * np, ws.Kg.data());
  SymRankK96(ws.X.data(), np, ws.T.data());
  PairProducts<6>(t.pair_products(), ws.Cw, &ws.QC, &ws.QU);
  if (e_dot) {
    RankK96(ws.X.data(), ws.Xd.data(), np, ws.Td.data(), ws.TdT.data());  // Σ w vec(G)vec(Ġ)ᵀ and its transpose
    PairProducts<9>(t.pair_products(), ws.Cwd, &ws.QCd, &ws.QUd);
  }
  // K(3a+i, 3b+j) = Km + δ_ij Kg(a,b) [+ viscous part], R = β Km, with the material part
  //   Km = λ T(32i+a, 32j+b) + μ T(32j+a, 32i+b) + μ Σ_g Q_g(ab) C_g(ij)
  // and, with damping (Ė = sym(FᵀḞ) depends on e through F),
  //   β [λ Td(32i+a, 32j+b) + μ Td(32i+b, 32j+a)] + μβ Σ_g Q_g(ab) (F Ḟᵀ)_g(ij).
  const double* T = ws.T.data();
  const bool want_R = R != nullptr && e_dot != nullptr;
  for (int b = 0; b < 32; ++b) {
    for (int j = 0; j < 3; ++j) {
      alignas(64) double kv[3][32], rv[3][32];
      for (int i = 0; i < 3; ++i) {
        const double* t1 = T + 96 * (32 * j + b) + 32 * i;  // T(32i+a, 32j+b)
        const double* t2 = T + 96 * (32 * i + b) + 32 * j;  // T(32j+a, 32i+b)
        const double* qu = ws.QU.data() + 1024 * kSymIndex[i][j] + 32 * b;
        const double* kg = ws.Kg.data() + 32 * b;
        const double d = i == j ? 1.0 : 0.0;
        for (int a = 0; a < 32; ++a) {
          const double km = lambda * t1[a] + mu * t2[a] + qu[a];
          kv[i][a] = km + d * kg[a];
          rv[i][a] = beta * km;
        }
        if (e_dot) {
          const double* u1 = ws.Td.data() + 96 * (32 * j + b) + 32 * i;   // Td(32i+a, 32j+b)
          const double* u2 = ws.TdT.data() + 96 * (32 * i + b) + 32 * j;  // Td(32i+b, 32j+a)
          const double* qd = ws.QUd.data() + 1024 * (3 * i + j) + 32 * b;
          for (int a = 0; a < 32; ++a) kv[i][a] += beta * (lambda * u1[a] + mu * u2[a]) + qd[a];
        }
      }
      double* kc = K->data() + 96 * (3 * b + j);
      for (int a = 0; a < 32; ++a) {
        kc[3 * a] = kv[0][a];
        kc[3 * a + 1] = kv[1][a];
        kc[3 * a + 2] = kv[2][a];
      }
      if (want_R) {
        double* rc = R->data() + 96 * (3 * b + j);
        for (int a = 0; a < 32; ++a) {
          rc[3 * a] = rv[0][a];
          rc[3 * a + 1] = rv[1][a];
          rc[3 * a + 2] = rv[2][a];
        }
      }
    }
  }
  if (R && !e_dot) R->setZero();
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
