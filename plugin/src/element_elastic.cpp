// Elastic force and tangent of the fixed-length element by Gauss quadrature (seed Eqs. 9, 15).
//
// Per Gauss point g with D_g = ∂S/∂X (32 x 3) and weight w_g:
//   F = e D_g,  E = ½(FᵀF − I),  S = λ tr(E) I + 2μ E  [+ β C:Ė, Ė = sym(Fᵀ Ḟ), Ḟ = ė D_g]
//   F^e (3 x 32) = Σ_g w_g F S D_gᵀ                                   (∂U/∂e)
// Stresses and force are evaluated L points at a time (one vector lane per point, L = 8 with
// AVX-512, 4 with AVX2; simd.hpp). The 96 x 96 tangent in 3 x 3 blocks (a, b), with G = F D_gᵀ
// (3 x 32), C = F Fᵀ:
//   K_ab = Σ_g w_g [ λ G_a G_bᵀ + μ G_b G_aᵀ + μ (D_a·D_b) C + (D_aᵀ S D_b) I ]
// evaluated as three dense products instead of 96² per-point updates:
//   T = Σ_g w_g vec(Gᵀ) vec(Gᵀ)ᵀ (one symmetric rank-n update, 96 x 96, coordinates in component
//                                  order 32 i + A so that the assembly reads with unit stride),
//   Σ_g (D_a·D_b)_g (w μ C)_g    (the geometry-only pair products Q times a n x 6 matrix),
//   Σ_g D_g (w S)_g D_gᵀ          (32 x 32),
// each by a register-tiled kernel (no heap allocation, unlike Eigen's blocked GEMM at these sizes)
// whose tile shape follows from the ISA's lane and register counts.
// Kelvin–Voigt damping adds β[λ G_a Ġ_bᵀ + μ G_b Ġ_aᵀ] + μβ (D_a·D_b) F Ḟᵀ (Ė depends on e through F).
// Locking::kDecoupled (material.hpp) replaces λ G_a G_bᵀ by λ_t G^t_a G^tᵀ_b + κ_h G^h_a G^hᵀ_b with
// G^t = F P_t D_g, G^h = F e_h e_hᵀ D_g: the same rank update on 2n point columns (√λ_t X^t, √κ_h X^h).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include <Eigen/Dense>

#include "ale/element.hpp"
#include "ale/errors.hpp"
#include "ale/invariant_elastic.hpp"
#include "ale/shape_functions.hpp"
#include "element_kernels.hpp"
#include "simd.hpp"

namespace ale {
namespace {

using simd::LoadU;
using simd::Splat;
using simd::StoreU;

// The tables of a FixedLengthTables the kernels read (Dv, wv: its private point-vectorised copies).
struct TablesView {
  int np, npad;  // points, and points padded to the 8-point blocks of Dv
  const double* Dv;
  const double* wv;
  const double* D;  // 32 x 3np
  const double* Q;  // 528 x np
};
constexpr int kPointBlock = 8;  // point block of Dv (FixedLengthTables::Dv_)

// Per-thread scratch, sized on first use for the largest rule seen: no allocation afterwards.
// Fv, Fdv, Sv, Cw, Cwd hold one column per entry, one row per (padded) point.
struct Workspace {
  Eigen::MatrixXd Fv, Fdv, Sv, Cw, Cwd, X, Xd, Y, T, Td, TdT, QC, QCd, QU, QUd, Kg;
  Eigen::MatrixXd Xv, Xvd, Tv, Tvd;  // Locking::kDecoupled: the split λ term
  int np = -1;
  void Reserve(int n) {
    if (n == np) return;
    np = n;
    const int npad = (n + kPointBlock - 1) / kPointBlock * kPointBlock;
    Fv.resize(npad, 9);
    Fdv.resize(npad, 9);
    Sv.resize(npad, 9);
    Cw.resize(npad, 6);
    Cwd.resize(npad, 9);
    X.resize(96, n);
    Xd.resize(96, n);
    Y.resize(32, 3 * n);
    T.resize(96, 96);
    Td.resize(96, 96);
    TdT.resize(96, 96);
    QC.resize(528, 6);
    QCd.resize(528, 9);
    QU.resize(32, 6 * 32);
    QUd.resize(32, 9 * 32);
    Kg.resize(32, 32);
    Xv.resize(96, 2 * n);
    Xvd.resize(96, 2 * n);
    Tv.resize(96, 96);
    Tvd.resize(96, 96);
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
// Register-tiled kernels on L-wide double vectors (simd::Vec<L>) for R vector registers.

// C(0:L·MV, 0:NR) (+)= Σ_k A(0:L·MV, k) B(c, k): A column-major (leading dimension lda), B(c, k) at
// B[c·bsc + k·bsk], C column-major (ldc), added to C with `add`. MV·NR accumulators + MV loads +
// 1 broadcast registers.
template <int L, int MV, int NR>
inline void TileABt(const double* A, int lda, const double* B, int bsc, int bsk, int K, double* C, int ldc,
                    bool add) {
  using V = simd::Vec<L>;
  V acc[NR][MV];
  for (int c = 0; c < NR; ++c)
    for (int v = 0; v < MV; ++v) acc[c][v] = Splat<L>(0.0);
  int k = 0;
  do {  // K ≥ 1 (a loop that may run zero times makes GCC keep the accumulators on the stack)
    V a[MV];
    for (int v = 0; v < MV; ++v) a[v] = LoadU<L>(A + static_cast<std::ptrdiff_t>(k) * lda + L * v);
    const double* b = B + static_cast<std::ptrdiff_t>(k) * bsk;
    for (int c = 0; c < NR; ++c) {
      const V bc = Splat<L>(b[c * bsc]);
      for (int v = 0; v < MV; ++v) acc[c][v] += a[v] * bc;
    }
  } while (++k < K);
  for (int c = 0; c < NR; ++c)
    for (int v = 0; v < MV; ++v) {
      double* p = C + static_cast<std::ptrdiff_t>(c) * ldc + L * v;
      StoreU<L>(p, add ? acc[c][v] + LoadU<L>(p) : acc[c][v]);
    }
}

// Rows r .. M−1 (M − r a multiple of L) of one NR-column block of C = A Bᵀ (arguments as TileABt,
// A and C at row 0): tiles of MV vectors, the remainder by the next smaller tile height.
template <int L, int MV, int NR>
void ColumnBlock(const double* A, int lda, const double* B, int bsc, int bsk, int K, double* C, int ldc, int r, int M,
                 bool add = false) {
  for (; M - r >= L * MV; r += L * MV) TileABt<L, MV, NR>(A + r, lda, B, bsc, bsk, K, C + r, ldc, add);
  if constexpr (MV > 1)
    if (r < M) ColumnBlock<L, MV - 1, NR>(A, lda, B, bsc, bsk, K, C, ldc, r, M, add);
}

// Tile of the square products: NR = R/4 columns, MV = (R − 1)/(NR + 1) row vectors (AVX-512:
// 24 x 8, 28 registers; AVX2: 12 x 4, 16 registers).
template <int L, int R>
struct SquareTile {
  static constexpr int NR = R / 4, MV = (R - 1) / (NR + 1);
  static_assert(NR % L == 0 && MV * NR + MV + 1 <= R, "SquareTile: tile does not fit");
};

// C = A Bᵀ (n x n, n a multiple of NR) for A (lda) and B (ldb) n x K column-major. With `sym`
// (C symmetric) only the column blocks' rows from the diagonal down, then the upper triangle
// mirrored. K in panels whose A and B columns fit in 24 KB (L1): every tile re-reads the panel.
template <int L, int R>
void ProductABt(const double* A, int lda, const double* B, int ldb, int K, double* C, int n, bool sym) {
  constexpr int NR = SquareTile<L, R>::NR, MV = SquareTile<L, R>::MV;
  const int kc = std::max(8, 24 * 1024 / (8 * (A == B ? n : 2 * n)));
  for (int k0 = 0; k0 < K; k0 += kc) {
    const std::ptrdiff_t a0 = static_cast<std::ptrdiff_t>(k0) * lda, b0 = static_cast<std::ptrdiff_t>(k0) * ldb;
    for (int c0 = 0; c0 < n; c0 += NR)
      ColumnBlock<L, MV, NR>(A + a0, lda, B + b0 + c0, 1, ldb, std::min(kc, K - k0),
                             C + static_cast<std::ptrdiff_t>(n) * c0, n, sym ? c0 : 0, n, k0 > 0);
  }
  if (sym) simd::MirrorLowerTiles<L>(C, n, true);
}

// QC(:, 0:N) = Q W(:, 0:N) for Q 528 x np and W npad x N (column-major, ld ldw): tiles of 2 row
// vectors by NC columns (2NC + 3 ≤ R registers), the N columns in equal chunks.
template <int L, int R, int N>
void PairColumns(const double* Q, int np, const double* W, int ldw, double* QC) {
  constexpr int kMax = (R - 3) / 2, chunks = (N + kMax - 1) / kMax, NC = (N + chunks - 1) / chunks;
  ColumnBlock<L, 2, NC>(Q, 528, W, ldw, 1, np, QC, 528, 0, 528);
  if constexpr (N > NC) PairColumns<L, R, N - NC>(Q, np, W + static_cast<std::ptrdiff_t>(NC) * ldw, ldw, QC + 528 * NC);
}

// QU_s = unpacked Σ_g Q_g W_g(s) for the NS columns s of W: the packed product (528 x NS) into QC,
// then each column spread over a full symmetric 32 x 32 matrix QU_s (packed row a = column a of
// QU_s down to the diagonal, then mirrored).
template <int L, int R, int NS>
void PairProducts(const TablesView& t, const Eigen::MatrixXd& W, Eigen::MatrixXd* QC, Eigen::MatrixXd* QU) {
  PairColumns<L, R, NS>(t.Q, t.np, W.data(), static_cast<int>(W.rows()), QC->data());
  for (int s = 0; s < NS; ++s) {
    double* U = QU->data() + 1024 * s;
    const double* qc = QC->data() + 528 * s;
    for (int a = 0; a < 32; ++a) std::copy(qc + a * (a + 1) / 2, qc + a * (a + 1) / 2 + a + 1, U + 32 * a);
    simd::MirrorUpperTiles<L>(U, 32);
  }
}

// F_m = e_m D at the L points of Db (entry (k, A) at Db[(32k + A)·8]) for NM nodal matrices at
// once: NM (9 accumulators + 3 broadcasts) + 1 load registers, so two at once only with 32.
template <int L, int NM>
inline void Gradients(const Mat3x32* const* e, const double* Db, simd::Vec<L> (*F)[3][3]) {
  using V = simd::Vec<L>;
  for (int m = 0; m < NM; ++m)
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) F[m][i][k] = Splat<L>(0.0);
  for (int A = 0; A < 32; ++A) {
    V b[NM][3];
    for (int m = 0; m < NM; ++m)
      for (int i = 0; i < 3; ++i) b[m][i] = Splat<L>((*e[m])(i, A));
    for (int k = 0; k < 3; ++k) {
      const V d = LoadU<L>(Db + (32 * k + A) * kPointBlock);
      for (int m = 0; m < NM; ++m)
        for (int i = 0; i < 3; ++i) F[m][i][k] += b[m][i] * d;
    }
  }
}

// Per-point fields of the tangent, point-vectorised (one row per padded point): F, Ḟ, w S (with
// the mixed-stress correction), w μ C (6, kSym order) and w μ β F Ḟᵀ (9, row-major).
struct PointFields {
  double *F, *Fd, *S, *Cw, *Cwd;
  int ld;
};

// Stresses and force with the Gauss points vectorised L at a time (the tables' Dv layout; padded
// points have zero D and weight). f = Σ_g w F S D_gᵀ; with `out`, the per-point fields.
// D = law.decoupled (Locking::kDecoupled), a template parameter so that the plain element's
// instantiation is the plain element's code, operation for operation (same bits as before).
template <int L, int R, bool D>
void StressesAndForce(const TablesView& t, const Mat3x32& e_abs, const Mat3x32* e_dot, const Mat3x32* de,
                      const ElasticLaw& law, double beta, const PointFields* out, Vec96* f) {
  const double lambda = law.lambda, mu = law.mu;
  // decoupled: S += λ_t (X_xx + X_yy) P_t + κ_h X_hh e_h⊗e_h (lower triangle), scaled by `s`
  using Vt = simd::Vec<L>;
  [[maybe_unused]] const auto add_decoupled = [&law](Vt (&S)[3][3], const Vt& x00, const Vt& x11, const Vt& x22,
                                                     double s) {
    const Vt tt = (s * law.lambda_t) * (x00 + x11);
    S[0][0] += tt;
    S[1][1] += tt;
    S[2][2] += (s * law.kappa_h) * x22;
  };
  static_assert(kPointBlock % L == 0, "point blocks of Dv must hold whole vectors");
  using V = simd::Vec<L>;
  const Mat3x32 e = CenteredNodalVectors(e_abs);
  const Mat3x32* const m[2] = {&e, e_dot};
  const int nvec = (t.np + L - 1) / L;
  V acc[96];  // acc[3A + i]: per-lane partial sums of f(i, A)
  for (int r = 0; r < 96; ++r) acc[r] = Splat<L>(0.0);
  const double two_mu = 2.0 * mu;
  for (int pv = 0; pv < nvec; ++pv) {
    const int p0 = L * pv;
    const double* Db = t.Dv + static_cast<std::ptrdiff_t>(p0 / kPointBlock) * 3 * 32 * kPointBlock + p0 % kPointBlock;
    V FF[2][3][3];  // F, Ḟ
    if (e_dot && 2 * (9 + 3) + 1 <= R) {
      Gradients<L, 2>(m, Db, FF);
    } else {
      Gradients<L, 1>(m, Db, FF);
      if (e_dot) Gradients<L, 1>(m + 1, Db, FF + 1);
    }
    const V (&F)[3][3] = FF[0];
    const V (&Fd)[3][3] = FF[1];
    // S = λ tr E I + 2μ E, E = ½(FᵀF − I)  [+ β (λ tr Ė I + 2μ Ė), Ė = sym(FᵀḞ)]; lower triangle, then mirrored
    V S[3][3];
    for (int k = 0; k < 3; ++k)
      for (int l = 0; l <= k; ++l) S[k][l] = 0.5 * (F[0][k] * F[0][l] + F[1][k] * F[1][l] + F[2][k] * F[2][l]);
    for (int k = 0; k < 3; ++k) S[k][k] -= Splat<L>(0.5);
    if constexpr (!D) {
      const V tr = S[0][0] + S[1][1] + S[2][2];
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l <= k; ++l) S[k][l] = two_mu * S[k][l];
      for (int k = 0; k < 3; ++k) S[k][k] += lambda * tr;
    } else {
      const V E00 = S[0][0], E11 = S[1][1], E22 = S[2][2];
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l <= k; ++l) S[k][l] = two_mu * S[k][l];
      add_decoupled(S, E00, E11, E22, 1.0);
    }
    if (e_dot) {
      V Ed[3][3];
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l <= k; ++l)
          Ed[k][l] = 0.5 * (F[0][k] * Fd[0][l] + F[1][k] * Fd[1][l] + F[2][k] * Fd[2][l] + Fd[0][k] * F[0][l] +
                            Fd[1][k] * F[1][l] + Fd[2][k] * F[2][l]);
      if constexpr (!D) {
        const V trd = Ed[0][0] + Ed[1][1] + Ed[2][2];
        for (int k = 0; k < 3; ++k)
          for (int l = 0; l <= k; ++l) S[k][l] += (beta * two_mu) * Ed[k][l];
        for (int k = 0; k < 3; ++k) S[k][k] += (beta * lambda) * trd;
      } else {
        for (int k = 0; k < 3; ++k)
          for (int l = 0; l <= k; ++l) S[k][l] += (beta * two_mu) * Ed[k][l];
        add_decoupled(S, Ed[0][0], Ed[1][1], Ed[2][2], beta);
      }
    }
    for (int k = 0; k < 3; ++k)
      for (int l = k + 1; l < 3; ++l) S[k][l] = S[l][k];
    const V w = LoadU<L>(t.wv + p0);
    V P[3][3];  // w F S
    for (int i = 0; i < 3; ++i)
      for (int l = 0; l < 3; ++l) P[i][l] = w * (F[i][0] * S[0][l] + F[i][1] * S[1][l] + F[i][2] * S[2][l]);
    for (int A = 0; A < 32; ++A) {
      const V d0 = LoadU<L>(Db + A * kPointBlock), d1 = LoadU<L>(Db + (32 + A) * kPointBlock),
              d2 = LoadU<L>(Db + (64 + A) * kPointBlock);
      for (int i = 0; i < 3; ++i) acc[3 * A + i] += P[i][0] * d0 + P[i][1] * d1 + P[i][2] * d2;
    }
    if (!out) continue;
    const auto put = [&](double* base, int col, const V& v) {
      StoreU<L>(base + static_cast<std::ptrdiff_t>(col) * out->ld + p0, v);
    };
    V wS[3][3];
    for (int k = 0; k < 3; ++k)
      for (int l = 0; l < 3; ++l) wS[k][l] = w * S[k][l];
    if (de) {  // mixed-stress tangent: S* = C : (E − ½ ΔFᵀΔF), ΔF = de D
      V dF[1][3][3], dE[3][3];
      Gradients<L, 1>(&de, Db, dF);
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l < 3; ++l)
          dE[k][l] = -0.5 * (dF[0][0][k] * dF[0][0][l] + dF[0][1][k] * dF[0][1][l] + dF[0][2][k] * dF[0][2][l]);
      if constexpr (!D) {
        const V trd = lambda * (dE[0][0] + dE[1][1] + dE[2][2]);
        for (int k = 0; k < 3; ++k)
          for (int l = 0; l < 3; ++l) wS[k][l] += w * (k == l ? trd + two_mu * dE[k][l] : two_mu * dE[k][l]);
      } else {
        V dS[3][3];
        for (int k = 0; k < 3; ++k)
          for (int l = 0; l < 3; ++l) dS[k][l] = two_mu * dE[k][l];
        add_decoupled(dS, dE[0][0], dE[1][1], dE[2][2], 1.0);
        for (int k = 0; k < 3; ++k)
          for (int l = 0; l < 3; ++l) wS[k][l] += w * dS[k][l];
      }
    }
    const V wmu = mu * w;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) {
        put(out->F, 3 * i + k, F[i][k]);
        put(out->S, 3 * i + k, wS[i][k]);
      }
    for (int s = 0; s < 6; ++s) {
      const int i = kSym[s][0], j = kSym[s][1];
      put(out->Cw, s, wmu * (F[i][0] * F[j][0] + F[i][1] * F[j][1] + F[i][2] * F[j][2]));
    }
    if (e_dot) {
      const V wmub = beta * wmu;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          put(out->Fd, 3 * i + j, Fd[i][j]);
          put(out->Cwd, 3 * i + j, wmub * (F[i][0] * Fd[j][0] + F[i][1] * Fd[j][1] + F[i][2] * Fd[j][2]));
        }
    }
  }
  // horizontal sums, L rows at a time by a register transpose
  for (int r = 0; r < 96; r += L) {
    V blk[L];
    for (int k = 0; k < L; ++k) blk[k] = acc[r + k];
    simd::Transpose<L>(blk);
    StoreU<L>(f->data() + r, simd::SumRows<L>(blk));
  }
}

// out(a + 32r) = Σ_k Dg(a + 32k) c(r, k) for a < 32, r < 3 (Dg 32 x 3 column-major; c(r, k) =
// column 3r + k of the point-vectorised field, row g): one point's 32 x 3 · 3 x 3 product.
template <int L>
inline void PointProduct(const double* Dg, const double* field, int ld, int g, double scale, double* out) {
  using V = simd::Vec<L>;
  V c[9];
  for (int q = 0; q < 9; ++q) c[q] = Splat<L>(scale * field[static_cast<std::ptrdiff_t>(q) * ld + g]);
  for (int a = 0; a < 32; a += L) {
    const V d0 = LoadU<L>(Dg + a), d1 = LoadU<L>(Dg + 32 + a), d2 = LoadU<L>(Dg + 64 + a);
    for (int r = 0; r < 3; ++r) StoreU<L>(out + 32 * r + a, d0 * c[3 * r] + d1 * c[3 * r + 1] + d2 * c[3 * r + 2]);
  }
}

// PointProduct split by the column k of the field: out_t(a + 32r) = st Σ_{k<2} Dg(a + 32k) c(r, k),
// out_h(a + 32r) = sh Dg(a + 64) c(r, 2) (Locking::kDecoupled: section and axial parts of F D_gᵀ).
template <int L>
inline void SplitPointProduct(const double* Dg, const double* field, int ld, int g, double st, double sh,
                              double* out_t, double* out_h) {
  using V = simd::Vec<L>;
  V ct[6], ch[3];
  for (int r = 0; r < 3; ++r) {
    ct[2 * r] = Splat<L>(st * field[static_cast<std::ptrdiff_t>(3 * r) * ld + g]);
    ct[2 * r + 1] = Splat<L>(st * field[static_cast<std::ptrdiff_t>(3 * r + 1) * ld + g]);
    ch[r] = Splat<L>(sh * field[static_cast<std::ptrdiff_t>(3 * r + 2) * ld + g]);
  }
  for (int a = 0; a < 32; a += L) {
    const V d0 = LoadU<L>(Dg + a), d1 = LoadU<L>(Dg + 32 + a), d2 = LoadU<L>(Dg + 64 + a);
    for (int r = 0; r < 3; ++r) {
      StoreU<L>(out_t + 32 * r + a, d0 * ct[2 * r] + d1 * ct[2 * r + 1]);
      StoreU<L>(out_h + 32 * r + a, d2 * ch[r]);
    }
  }
}

// (Dv, wv: FixedLengthTables' private Dv_, wv_, passed in by detail::KernelAccess.)
TablesView View(const FixedLengthTables& t, const Eigen::VectorXd& Dv, const Eigen::VectorXd& wv) {
  const int np = t.num_points();
  return TablesView{np, (np + kPointBlock - 1) / kPointBlock * kPointBlock, Dv.data(), wv.data(), t.D().data(),
                    t.pair_products().data()};
}

template <int L, int R, bool D>
void QuadratureForceAndTangent(const TablesView& t, const double* weights, const Mat3x32& e, const Mat3x32* e_dot,
                               const Mat3x32* de, const ElasticLaw& law, double beta, Vec96* f, Mat96* K,
                               Mat96* R_out) {
  const int np = t.np;
  const double lambda = law.lambda, mu = law.mu;
  Workspace& ws = GetWorkspace(np);
  const PointFields pf{ws.Fv.data(), ws.Fdv.data(), ws.Sv.data(), ws.Cw.data(), ws.Cwd.data(), t.npad};
  StressesAndForce<L, R, D>(t, e, e_dot, de, law, beta, &pf, f);

  // Coordinates in component order: row 32 i + A of X is G(i, A) = √w (F D_A)_i at the point of
  // its column, so T(32i+a, 32j+b) = Σ_g w G(i,a) G(j,b) and K(3a+i, 3b+j) reads every term with
  // unit stride in a. Per point also Y_g = D_g (wS)_g for Kg = Σ_g D_g (wS)_g D_gᵀ.
  for (int g = 0; g < np; ++g) {
    const double sw = std::sqrt(weights[g]);
    const double* Dg = t.D + 96 * static_cast<std::ptrdiff_t>(g);
    PointProduct<L>(Dg, pf.F, pf.ld, g, sw, ws.X.col(g).data());
    PointProduct<L>(Dg, pf.S, pf.ld, g, 1.0, ws.Y.col(3 * g).data());
    if (e_dot) PointProduct<L>(Dg, pf.Fd, pf.ld, g, sw, ws.Xd.col(g).data());
    if constexpr (D) {  // columns g: √(w λ_t) F P_t D_gᵀ, np + g: √(w κ_h) F e_h e_hᵀ D_gᵀ
      const double st = sw * std::sqrt(law.lambda_t), sh = sw * std::sqrt(law.kappa_h);
      SplitPointProduct<L>(Dg, pf.F, pf.ld, g, st, sh, ws.Xv.col(g).data(), ws.Xv.col(np + g).data());
      if (e_dot)
        SplitPointProduct<L>(Dg, pf.Fd, pf.ld, g, st, sh, ws.Xvd.col(g).data(), ws.Xvd.col(np + g).data());
    }
  }
  ProductABt<L, R>(ws.Y.data(), 32, t.D, 32, 3 * np, ws.Kg.data(), 32, true);
  ProductABt<L, R>(ws.X.data(), 96, ws.X.data(), 96, np, ws.T.data(), 96, true);
  // decoupled: the λ term λ T becomes Tv = Σ_g w [λ_t vec(G^t) vec(G^t)ᵀ + κ_h vec(G^h) vec(G^h)ᵀ]
  if constexpr (D) ProductABt<L, R>(ws.Xv.data(), 96, ws.Xv.data(), 96, 2 * np, ws.Tv.data(), 96, true);
  PairProducts<L, R, 6>(t, ws.Cw, &ws.QC, &ws.QU);
  if (e_dot) {
    // Σ w vec(G)vec(Ġ)ᵀ and its transpose
    ProductABt<L, R>(ws.X.data(), 96, ws.Xd.data(), 96, np, ws.Td.data(), 96, false);
    simd::TransposeMatrix<L>(ws.Td.data(), ws.TdT.data(), 96);
    PairProducts<L, R, 9>(t, ws.Cwd, &ws.QCd, &ws.QUd);
    if constexpr (D) ProductABt<L, R>(ws.Xv.data(), 96, ws.Xvd.data(), 96, 2 * np, ws.Tvd.data(), 96, false);
  }
  // K(3a+i, 3b+j) = Km + δ_ij Kg(a,b) [+ viscous part], R = β Km, with the material part
  //   Km = λ T(32i+a, 32j+b) + μ T(32j+a, 32i+b) + μ Σ_g Q_g(ab) C_g(ij)
  // and, with damping (Ė = sym(FᵀḞ) depends on e through F),
  //   β [λ Td(32i+a, 32j+b) + μ Td(32i+b, 32j+a)] + μβ Σ_g Q_g(ab) (F Ḟᵀ)_g(ij).
  using V = simd::Vec<L>;
  const double* T = ws.T.data();
  const bool want_R = R_out != nullptr && e_dot != nullptr;
  for (int b = 0; b < 32; ++b)
    for (int j = 0; j < 3; ++j)
      for (int a = 0; a < 32; a += L) {
        V kv[3], rv[3];
        for (int i = 0; i < 3; ++i) {
          const V t1 = LoadU<L>(T + 96 * (32 * j + b) + 32 * i + a);  // T(32i+a, 32j+b)
          const V t2 = LoadU<L>(T + 96 * (32 * i + b) + 32 * j + a);  // T(32j+a, 32i+b)
          V km;
          if constexpr (!D) {
            km = lambda * t1 + mu * t2 + LoadU<L>(ws.QU.data() + 1024 * kSymIndex[i][j] + 32 * b + a);
          } else {
            km = LoadU<L>(ws.Tv.data() + 96 * (32 * j + b) + 32 * i + a) + mu * t2 +
                 LoadU<L>(ws.QU.data() + 1024 * kSymIndex[i][j] + 32 * b + a);
          }
          kv[i] = i == j ? km + LoadU<L>(ws.Kg.data() + 32 * b + a) : km;
          if (!e_dot) continue;
          if (want_R) rv[i] = beta * km;
          const V u1 = LoadU<L>(ws.Td.data() + 96 * (32 * j + b) + 32 * i + a);   // Td(32i+a, 32j+b)
          const V u2 = LoadU<L>(ws.TdT.data() + 96 * (32 * i + b) + 32 * j + a);  // Td(32i+b, 32j+a)
          if constexpr (!D) {
            kv[i] += beta * (lambda * u1 + mu * u2) + LoadU<L>(ws.QUd.data() + 1024 * (3 * i + j) + 32 * b + a);
          } else {
            kv[i] += beta * (LoadU<L>(ws.Tvd.data() + 96 * (32 * j + b) + 32 * i + a) + mu * u2) +
                     LoadU<L>(ws.QUd.data() + 1024 * (3 * i + j) + 32 * b + a);
          }
        }
        simd::Interleave3<L>(kv, K->data() + 96 * (3 * b + j) + 3 * a);
        if (want_R) simd::Interleave3<L>(rv, R_out->data() + 96 * (3 * b + j) + 3 * a);
      }
  if (R_out && !e_dot) R_out->setZero();
}

}  // namespace

namespace detail {

void KernelAccess::ElasticForce(const SolidElement& el, const FixedLengthTables& t, const Mat3x32& e,
                                const Mat3x32* e_dot, Vec96* f, KernelShape shape, double* energy) {
  const double beta = el.options().stiffness_damping;
  if (beta == 0.0) e_dot = nullptr;
  if (t.invariant()) {
    InvariantForce(*t.invariant(), e, e_dot, beta, f, shape, energy);
    return;
  }
  if (energy) *energy = std::numeric_limits<double>::quiet_NaN();  // (quadrature: not formed with the force)
  const ElasticLaw law = ElasticLaw::Of(el.material(), el.options().locking);
  const TablesView v = View(t, t.Dv_, t.wv_);
  constexpr int L512 = simd::kAvx512Lanes, R512 = simd::kAvx512Registers;
  constexpr int LN = simd::kLanes, RN = simd::kRegisters;
  const bool avx512 = shape == KernelShape::kAvx512;
  if (law.decoupled) {
    if (avx512) StressesAndForce<L512, R512, true>(v, e, e_dot, nullptr, law, beta, nullptr, f);
    else StressesAndForce<LN, RN, true>(v, e, e_dot, nullptr, law, beta, nullptr, f);
  } else {
    if (avx512) StressesAndForce<L512, R512, false>(v, e, e_dot, nullptr, law, beta, nullptr, f);
    else StressesAndForce<LN, RN, false>(v, e, e_dot, nullptr, law, beta, nullptr, f);
  }
}

void KernelAccess::ElasticForceAndTangent(const SolidElement& el, const FixedLengthTables& t, const Mat3x32& e,
                                          const Mat3x32* e_dot, Vec96* f, Mat96* K, Mat96* R, const Mat3x32* de,
                                          KernelShape shape) {
  const double beta = el.options().stiffness_damping;
  if (beta == 0.0) e_dot = nullptr;
  if (t.invariant()) {
    InvariantForceAndTangent(*t.invariant(), e, e_dot, beta, f, K, R, de, shape);
    return;
  }
  const ElasticLaw law = ElasticLaw::Of(el.material(), el.options().locking);
  const TablesView v = View(t, t.Dv_, t.wv_);
  const double* w = t.weights().data();
  constexpr int L512 = simd::kAvx512Lanes, R512 = simd::kAvx512Registers;
  constexpr int LN = simd::kLanes, RN = simd::kRegisters;
  const bool avx512 = shape == KernelShape::kAvx512;
  if (law.decoupled) {
    if (avx512) QuadratureForceAndTangent<L512, R512, true>(v, w, e, e_dot, de, law, beta, f, K, R);
    else QuadratureForceAndTangent<LN, RN, true>(v, w, e, e_dot, de, law, beta, f, K, R);
  } else {
    if (avx512) QuadratureForceAndTangent<L512, R512, false>(v, w, e, e_dot, de, law, beta, f, K, R);
    else QuadratureForceAndTangent<LN, RN, false>(v, w, e, e_dot, de, law, beta, f, K, R);
  }
}

}  // namespace detail

void SolidElement::CalcElasticForce(const FixedLengthTables& t, const Mat3x32& e, const Mat3x32* e_dot, Vec96* f,
                                    double* energy) const {
  detail::KernelAccess::ElasticForce(*this, t, e, e_dot, f, detail::KernelShape::kNative, energy);
}

void SolidElement::CalcElasticForceAndTangent(const FixedLengthTables& t, const Mat3x32& e, const Mat3x32* e_dot,
                                              Vec96* f, Mat96* K, Mat96* R, const Mat3x32* de) const {
  detail::KernelAccess::ElasticForceAndTangent(*this, t, e, e_dot, f, K, R, de, detail::KernelShape::kNative);
}

double SolidElement::CalcStrainEnergy(const FixedLengthTables& t, const Mat3x32& e) const {
  if (t.invariant()) return t.invariant()->CalcEnergy(e);
  const ElasticLaw law = ElasticLaw::Of(material_, options_.locking);
  const double lambda = law.lambda, mu = law.mu;
  const Mat3x32 ec = CenteredNodalVectors(e);
  double U = 0.0;
  for (int g = 0; g < t.num_points(); ++g) {
    const Mat3 F = ec * t.D().middleCols<3>(3 * g);
    const Mat3 E = 0.5 * (F.transpose() * F - Mat3::Identity());
    if (law.decoupled) {
      const double tt = E(0, 0) + E(1, 1);
      U += t.weights()[g] * (0.5 * law.lambda_t * tt * tt + 0.5 * law.kappa_h * E(2, 2) * E(2, 2) + mu * E.squaredNorm());
    } else {
      U += t.weights()[g] * (0.5 * lambda * E.trace() * E.trace() + mu * E.squaredNorm());
    }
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
