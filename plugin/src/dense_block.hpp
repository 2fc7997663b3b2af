// Small dense factorisations for the diagonal blocks of blocklu (block_tridiagonal_lu.cpp): the
// blocks are 40–300 wide (a node layer of a beam: 48), where Eigen's PartialPivLU, LLT and
// triangular solves with many right-hand sides spend most of their time outside the arithmetic
// (measured at 48: 4–9 GFLOP/s against 22 for its GEMM on the same core). These are left-looking
// blocked algorithms whose inner work is one register tile, (2 × lanes) rows × 4 columns of
// accumulators fed by a column of one matrix and broadcasts from the other (simd.hpp): GEMM-like
// speed for the factorisation and the solves. Column-major storage with leading dimensions;
// the arithmetic of every entry is fixed by the sizes alone (no dependence on threads).
#pragma once

#include <algorithm>
#include <cmath>
#include <utility>

#include "simd.hpp"

namespace ale::detail::dense {

using simd::Native;
constexpr int kL = simd::kLanes;
constexpr int kMR = 2 * kL;  // tile rows
constexpr int kNR = 4;       // tile columns

// c(r, j) −= Σ_{k < kc} a[r + k·lda] · b[k·bk + j·bj] for r < rows ≤ kMR, j < cols ≤ kNR.
inline void TileUpdate(int rows, int cols, int kc, const double* a, long lda, const double* b, long bk, long bj,
                       double* c, long ldc) {
  if (kc <= 0) return;
  if (rows == kMR && cols == kNR) {
    Native acc[kNR][2];
    for (int j = 0; j < kNR; ++j) acc[j][0] = acc[j][1] = simd::Splat<kL>(0.0);
    for (int k = 0; k < kc; ++k) {
      const Native a0 = simd::LoadU<kL>(a + k * lda), a1 = simd::LoadU<kL>(a + k * lda + kL);
      const double* bb = b + k * bk;
      for (int j = 0; j < kNR; ++j) {
        const Native s = simd::Splat<kL>(bb[j * bj]);
        acc[j][0] += a0 * s;
        acc[j][1] += a1 * s;
      }
    }
    for (int j = 0; j < kNR; ++j) {
      double* cc = c + j * ldc;
      simd::StoreU<kL>(cc, simd::LoadU<kL>(cc) - acc[j][0]);
      simd::StoreU<kL>(cc + kL, simd::LoadU<kL>(cc + kL) - acc[j][1]);
    }
    return;
  }
  for (int j = 0; j < cols; ++j)
    for (int r = 0; r < rows; ++r) {
      double s = 0.0;
      for (int k = 0; k < kc; ++k) s += a[r + k * lda] * b[k * bk + j * bj];
      c[r + j * ldc] -= s;
    }
}

constexpr int kMaxSize = 1024;  // largest block (blocklu refuses levels wider than 512)

// B (n × m) ← T⁻¹ B for T lower triangular (n × n; unit diagonal if `unit`). (The diagonal is
// inverted once: a division in the dependent chain of every row measured 4x slower.)
inline void TrsmLower(int n, int m, const double* T, long ldt, bool unit, double* B, long ldb) {
  double inv[kMaxSize];
  for (int k = 0; k < n; ++k) inv[k] = unit ? 1.0 : 1.0 / T[k + k * ldt];
  for (int c0 = 0; c0 < m; c0 += kNR) {
    const int cb = std::min(kNR, m - c0);
    for (int i0 = 0; i0 < n; i0 += kMR) {
      const int rb = std::min(kMR, n - i0);
      TileUpdate(rb, cb, i0, T + i0, ldt, B + c0 * ldb, 1, ldb, B + i0 + c0 * ldb, ldb);
      // the rb × rb diagonal triangle, the columns interleaved (independent chains)
      double* b = B + c0 * ldb;
      for (int k = i0; k < i0 + rb; ++k) {
        double x[kNR];
        for (int j = 0; j < cb; ++j) x[j] = unit ? b[k + j * ldb] : (b[k + j * ldb] *= inv[k]);
        for (int r = k + 1; r < i0 + rb; ++r) {
          const double t = T[r + k * ldt];
          for (int j = 0; j < cb; ++j) b[r + j * ldb] -= t * x[j];
        }
      }
    }
  }
}

// Y (m × n) ← Y T⁻ᵀ for T lower triangular (`lower_t`), or Y ← Y T⁻¹ for T upper triangular
// (n × n; unit diagonal if `unit`): column k of the result is
//   Y(:, k) = (Y(:, k) − Σ_{i<k} Y(:, i) c(i, k)) / T(k, k),   c(i, k) = T(k, i) or T(i, k),
// whole columns at a time: the dependent chain is one of vector operations over the m rows.
inline void TrsmRight(int m, int n, const double* T, long ldt, bool lower_t, bool unit, double* Y, long ldy) {
  double inv[kMaxSize];
  for (int k = 0; k < n; ++k) inv[k] = unit ? 1.0 : 1.0 / T[k + k * ldt];
  const long bk = lower_t ? ldt : 1, bj = lower_t ? 1 : ldt;
  for (int k0 = 0; k0 < n; k0 += kNR) {
    const int kb = std::min(kNR, n - k0);
    const double* b = lower_t ? T + k0 : T + k0 * ldt;  // c(i, k0 + j) = b[i·bk + j·bj]
    for (int r = 0; r < m; r += kMR) TileUpdate(std::min(kMR, m - r), kb, k0, Y + r, ldy, b, bk, bj, Y + r + k0 * ldy, ldy);
    for (int jj = 0; jj < kb; ++jj) {
      const int k = k0 + jj;
      double* yk = Y + k * ldy;
      for (int ii = 0; ii < jj; ++ii) {
        const int i = k0 + ii;
        const double c = lower_t ? T[k + i * ldt] : T[i + k * ldt];
        const double* yi = Y + i * ldy;
        for (int r = 0; r < m; ++r) yk[r] -= yi[r] * c;
      }
      if (!unit)
        for (int r = 0; r < m; ++r) yk[r] *= inv[k];
    }
  }
}

// In-place symmetric factorisation A = C S Cᵀ of the lower triangle of A (n × n): C lower
// triangular with a positive diagonal, S = diag(sign) with entries ±1 (LDLᵀ without pivoting,
// D = S diag(C)², for a symmetric block that may be indefinite; the Cholesky when every sign
// is +1). The strict upper triangle receives S Cᵀ (A(j, i) = sign_j C(i, j)),
// which the updates read. Without pivoting the factors can grow on an indefinite block: false
// on a pivot |d_j| below 1e-13 of the largest diagonal entry, on a column of C with
// C(i, j)² > kMaxGrowth × that entry (on a definite block C(i, j)² ≤ A(i, i): never).
// *negative: the number of −1 signs.
constexpr double kMaxGrowth = 1e6;  // |C| |C|ᵀ ≤ n 1e6 max|A_ii|: a backward error ≲ 1e-8 |A|
inline bool SignedCholesky(int n, double* A, long lda, double* sign, int* negative) {
  double scale = 0.0;
  for (int i = 0; i < n; ++i) scale = std::max(scale, std::abs(A[i + i * lda]));
  *negative = 0;
  for (int j0 = 0; j0 < n; j0 += kNR) {
    const int jb = std::min(kNR, n - j0);
    for (int i = j0; i < n; i += kMR)
      TileUpdate(std::min(kMR, n - i), jb, j0, A + i, lda, A + j0 * lda, 1, lda, A + i + j0 * lda, lda);
    for (int jj = 0; jj < jb; ++jj) {
      const int j = j0 + jj;
      double* cj = A + j * lda;
      const double p = cj[j];
      if (!(std::abs(p) > 1e-13 * scale)) return false;
      const double s = p > 0.0 ? 1.0 : -1.0;
      if (s < 0.0) ++*negative;
      const double d = std::sqrt(std::abs(p)), r = s / d;  // C(i, j) = A(i, j) / (s_j C(j, j))
      cj[j] = d;
      sign[j] = s;
      double grow = 0.0;
      for (int i = j + 1; i < n; ++i) {
        cj[i] *= r;
        grow = std::max(grow, cj[i] * cj[i]);
        A[j + i * lda] = s * cj[i];
      }
      if (!(grow <= kMaxGrowth * scale)) return false;
      for (int kk = jj + 1; kk < jb; ++kk) {
        const int col = j0 + kk;
        double* ck = A + col * lda;
        const double b = s * cj[col];
        for (int i = col; i < n; ++i) ck[i] -= cj[i] * b;
      }
    }
  }
  return true;
}

// In-place LU with partial pivoting, P A = L U (L unit lower, U upper, LAPACK row interchanges:
// row k swapped with piv[k], k = 0, 1, ...). False if a pivot is below 1e-13 of the largest |entry|.
inline bool LU(int n, double* A, long lda, int* piv) {
  double scale = 0.0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) scale = std::max(scale, std::abs(A[i + j * lda]));
  for (int j0 = 0; j0 < n; j0 += kNR) {
    const int jb = std::min(kNR, n - j0);
    double* P = A + j0 * lda;  // the panel, columns j0 .. j0 + jb − 1
    for (int k = 0; k < j0; ++k)
      if (piv[k] != k)
        for (int c = 0; c < jb; ++c) std::swap(P[k + c * lda], P[piv[k] + c * lda]);
    TrsmLower(j0, jb, A, lda, true, P, lda);  // rows above the panel: the U part
    for (int i = j0; i < n; i += kMR) TileUpdate(std::min(kMR, n - i), jb, j0, A + i, lda, P, 1, lda, P + i, lda);
    for (int jj = 0; jj < jb; ++jj) {
      const int j = j0 + jj;
      double* cj = A + j * lda;
      int p = j;
      double amax = std::abs(cj[j]);
      for (int i = j + 1; i < n; ++i)
        if (std::abs(cj[i]) > amax) amax = std::abs(cj[i]), p = i;
      piv[j] = p;
      if (!(amax > 1e-13 * scale)) return false;
      if (p != j)
        for (int c = 0; c < j0 + jb; ++c) std::swap(A[j + c * lda], A[p + c * lda]);
      const double r = 1.0 / cj[j];
      for (int i = j + 1; i < n; ++i) cj[i] *= r;
      for (int kk = jj + 1; kk < jb; ++kk) {
        double* ck = A + (j0 + kk) * lda;
        const double b = ck[j];
        for (int i = j + 1; i < n; ++i) ck[i] -= cj[i] * b;
      }
    }
  }
  return true;
}

// Y (m × n) ← Y Pᵀ: the column interchanges of LU()'s row interchanges (Y = (P B)ᵀ from Bᵀ).
inline void PermuteColumns(int m, int n, const int* piv, double* Y, long ldy) {
  for (int k = 0; k < n; ++k)
    if (piv[k] != k) std::swap_ranges(Y + k * ldy, Y + k * ldy + m, Y + piv[k] * ldy);
}

// 1 / the diagonal of a factor (the vector solves below multiply by it: a division in their
// dependent chain costs its latency at every row).
inline void InvertDiagonal(int n, const double* A, long lda, double* inv) {
  for (int k = 0; k < n; ++k) inv[k] = 1.0 / A[k + k * lda];
}

// x ← L⁻¹ P x and x ← U⁻¹ x with the factors of LU() (inv: InvertDiagonal of them).
inline void LUForward(int n, const double* A, long lda, const int* piv, double* x) {
  for (int k = 0; k < n; ++k)
    if (piv[k] != k) std::swap(x[k], x[piv[k]]);
  for (int k = 0; k < n; ++k) {
    const double xk = x[k];
    const double* c = A + k * lda;
    for (int i = k + 1; i < n; ++i) x[i] -= c[i] * xk;
  }
}
inline void LUBackward(int n, const double* A, long lda, const double* inv, double* x) {
  for (int k = n - 1; k >= 0; --k) {
    x[k] *= inv[k];
    const double xk = x[k];
    const double* c = A + k * lda;
    for (int i = 0; i < k; ++i) x[i] -= c[i] * xk;
  }
}

// x ← C⁻¹ x with the factor of SignedCholesky() (inv: InvertDiagonal of it).
inline void CholeskyForward(int n, const double* C, long ldc, const double* inv, double* x) {
  for (int k = 0; k < n; ++k) {
    x[k] *= inv[k];
    const double xk = x[k];
    const double* c = C + k * ldc;
    for (int i = k + 1; i < n; ++i) x[i] -= c[i] * xk;
  }
}
// x ← C⁻ᵀ x with the factor of SignedCholesky() (inv: InvertDiagonal of it; sign: its S, or
// null for S = I). Column k of its strict upper triangle holds row k of S Cᵀ... i.e. A(i, k) =
// s_i C(k, i): the substitution runs down contiguous columns (vector axpys) instead of dot
// products along the rows of C, whose single accumulator is a chain of dependent adds:
//   x_k = (Σ…) / C(k, k);  w_i −= C(k, i) x_k  ⇔  s_i w_i −= A(i, k) x_k   (i < k).
inline void CholeskyBackward(int n, const double* A, long lda, const double* inv, const double* sign, double* x) {
  if (sign)
    for (int i = 0; i < n; ++i) x[i] *= sign[i];
  for (int k = n - 1; k >= 0; --k) {
    double xk = x[k] * inv[k];
    if (sign) xk *= sign[k];
    x[k] = xk;
    const double* u = A + k * lda;
    for (int i = 0; i < k; ++i) x[i] -= u[i] * xk;
  }
}

}  // namespace ale::detail::dense
