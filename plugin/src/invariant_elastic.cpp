// Invariant-tensor elastic path (seed Eq. 14, Appendix A.1) over the 32 shape functions.
// Math and conventions: see ale/invariant_elastic.hpp.
//
// Symmetry reduction. The box is symmetric under the reflections ξ → −ξ, η → −η, ζ → −ζ, and
// the St. Venant–Kirchhoff energy is isotropic, so U(e P_t) = U(e) for the signed permutations
// P_t the reflections induce on the nodal vectors (node ↔ mirror node, the slope along the
// reflected axis changes sign). In the "hat" basis
//   ê = e' H,  H = Hd ⊗ I4,  Hd[n][χ] = (1/√8) Π_d ν_d(n)^{χ_d}   (ν = node parametric signs),
// hat function a = 4χ + k (χ ∈ 0..7 a character of Z2³, k the kind) is an eigenfunction of every
// reflection, with character κ(a) = χ ⊕ kbit(k) (kbit = 0, 1, 2, 4). A Gram entry Γ̂_ab then
// transforms with κ(a) ⊕ κ(b), and invariance forces the tensor to be block diagonal:
//   𝕂̂_{ab,de} = 0 unless κ(a) ⊕ κ(b) = κ(d) ⊕ κ(e)  (8 blocks over the 528 pairs: 80 + 7 x 64).
// 𝕂̂ has 35,072 stored entries (full blocks, 281 KB) instead of 139,656 unique ones (1.1 MB),
// and inside a block each hat function pairs with only 4 others. (Gauss–Legendre rules are
// symmetric, so this holds for every `points`, not only the exact one.)
//
// Per call, in hat space (H is orthogonal; multiply-adds, "FMA"):
//   x̂ = packed (Γ̂ − Γ̂0) [+ β Γ̂̇], off-diagonals doubled (Γ̂ formed full, 32 x 32, vectorised;
//   counted for its 528 unique entries);  Ĝ = 𝕂̂ x̂ (block mat-vec, 35 k);
//   f = 2 ê Ĝ Hᵀ (3 k)                                        -> force ≈ 41 k FMA in all;
//   stage 1   Ŷ[ia][q] = Σ_b ê_ib 𝕂̂[p(a,b)][q]: 4 terms per entry, 203 k, vectorised over the
//             block columns q, then register transposes into Ŷ[q][ia];
//   stage 2   K̂[:, 3d+j] = Σ_e 4û_je Ŷ[p(d,e)][:]: register-blocked axpys, 295 k, or 149 k for
//             the lower triangle of a symmetric result (computed in L-row tiles on/below the
//             diagonal, 157 k with 4 lanes, 163 k with 8, then mirrored);
//             û = ê + βė̂ (damped K), û = ê (undamped K, and R = β T̂(e,e));
//   K̂ += 2Ĝ⊗I, then K = (Hd⊗I12) K̂ (Hd⊗I12)ᵀ by Walsh–Hadamard butterflies (55 k adds + 9 k scalings).
// Stages 1 and 2 go through Ŷ in column slabs sized for the L2 cache (see kSlabGroups) or, with
// 16 registers (AVX2), in panels of L hat functions (3L columns of Ŷ, see kPanels).
// Undamped tangent ≈ 0.39 M FMA + 0.07 M adds + 22 k shuffles; damped K 0.54 M, K and R 0.69 M.
// For comparison: T_{iA,jD} = 4 Σ_{B,E} e_iB 𝕂_{AB,DE} e_jE done naively is 32⁴·9 = 9.4 M FMA;
// contracting once (Y = Jᵀ𝕂, 1.6 M) then again (0.3 M) 1.9 M; with the split 𝕂 = Kˡ + Kˡᵀ
// (Y = JᵀKˡ, X = Y J, T = X + Xᵀ) 1.15 M but streaming 1.2 MB per call; the paper's 96⁴
// form Σ_km K1_kmji q_k q_m is 85 M.
#include "ale/invariant_elastic.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <new>

#include <Eigen/Core>

#include "ale/errors.hpp"
#include "ale/quadrature.hpp"
#include "ale/shape_functions.hpp"
#include "element_kernels.hpp"
#include "simd.hpp"

namespace ale {
namespace {

constexpr int kNP = InvariantElastic::kPairs;  // 528
constexpr int kBlocks = 8;
constexpr int kBlockSize[kBlocks] = {80, 64, 64, 64, 64, 64, 64, 64};
constexpr int kBlockOffset[kBlocks + 1] = {0, 80, 144, 208, 272, 336, 400, 464, 528};
constexpr size_t BlockStorageOffset(int c) { return c == 0 ? 0 : 6400 + static_cast<size_t>(c - 1) * 4096; }
constexpr size_t kStorage = BlockStorageOffset(kBlocks);  // 35,072 doubles
constexpr int kKindBit[4] = {0, 1, 2, 4};

constexpr int Kappa(int a) { return (a / 4) ^ kKindBit[a % 4]; }

using simd::Load;
using simd::LoadU;
using simd::Splat;
using simd::Store;
using simd::StoreU;

// Largest divisor of n that is at most m (tile widths that cover a row exactly).
constexpr int LargestDivisor(int n, int m) {
  for (int d = m < n ? m : n; d > 1; --d)
    if (n % d == 0) return d;
  return 1;
}

// ---------------------------------------------------------------------------------------------
// 64-byte aligned buffer of doubles.
struct AlignedBuffer {
  double* p = nullptr;
  size_t n = 0;
  AlignedBuffer() = default;
  explicit AlignedBuffer(size_t count) { Reset(count); }
  ~AlignedBuffer() { Release(); }
  AlignedBuffer(const AlignedBuffer&) = delete;
  AlignedBuffer& operator=(const AlignedBuffer&) = delete;
  void Reset(size_t count) {
    Release();
    p = static_cast<double*>(::operator new(count * sizeof(double), std::align_val_t(64)));
    n = count;
    std::fill(p, p + n, 0.0);
  }
  void Release() {
    if (p) ::operator delete(p, std::align_val_t(64));
    p = nullptr;
    n = 0;
  }
};

// Per-thread scratch of the tangent (allocated on the first call on a thread): Ŷ (up to 528 x 96),
// the 24 x 80 stage-1 block and the two 96 x 96 hat-space matrices of K and R (≈ 0.56 MB).
struct Scratch {
  AlignedBuffer y, yblk, x, xr;
  Scratch() : y(static_cast<size_t>(kNP) * 96), yblk(24 * 80), x(96 * 96), xr(96 * 96) {}
};
Scratch& GetScratch() {
  thread_local Scratch s;
  return s;
}

// ---------------------------------------------------------------------------------------------
// Index tables of the hat basis (built once).
struct Tables {
  double hd[8][8];        // Hd[n][χ]
  int beta_of_node[8];    // binary index of node n in the Walsh–Hadamard transform
  int node_of_beta[8];
  short pidx[32][32];     // global packed index of the unordered hat pair {a, b}
  short local[32][32];    // index of the pair inside its block
  unsigned char pa[kNP], pb[kNP];  // members (a ≥ b) of global pair g
  short full[kNP];                 // 32·pa + pb
  double twice[kNP];               // 1 on the diagonal (pa = pb), 2 off it
  // stage 1: for hat function a and block c, the 4 partners b_m (kind m) and their rows
  unsigned char partner[32][kBlocks][4];
  short row[32][kBlocks][4];
  Tables() {
    for (int n = 0; n < 8; ++n) {
      const auto nu = NodeParametric(n);
      beta_of_node[n] = (nu[0] < 0 ? 1 : 0) | (nu[1] < 0 ? 2 : 0) | (nu[2] < 0 ? 4 : 0);
      node_of_beta[beta_of_node[n]] = n;
      for (int chi = 0; chi < 8; ++chi) {
        double s = 1.0;
        for (int d = 0; d < 3; ++d)
          if (chi & (1 << d)) s *= nu[d];
        hd[n][chi] = s / std::sqrt(8.0);
      }
    }
    int count[kBlocks] = {};
    for (int a = 0; a < 32; ++a)
      for (int b = 0; b <= a; ++b) {
        const int c = Kappa(a) ^ Kappa(b);
        const int l = count[c]++;
        const int g = kBlockOffset[c] + l;
        local[a][b] = local[b][a] = static_cast<short>(l);
        pidx[a][b] = pidx[b][a] = static_cast<short>(g);
        pa[g] = static_cast<unsigned char>(a);
        pb[g] = static_cast<unsigned char>(b);
        full[g] = static_cast<short>(32 * a + b);
        twice[g] = a == b ? 1.0 : 2.0;
      }
    for (int c = 0; c < kBlocks; ++c)
      if (count[c] != kBlockSize[c]) throw ComputationError("ale::InvariantElastic: inconsistent hat-pair blocks");
    for (int a = 0; a < 32; ++a)
      for (int c = 0; c < kBlocks; ++c)
        for (int m = 0; m < 4; ++m) {
          const int chi_b = Kappa(a) ^ c ^ kKindBit[m];
          const int b = 4 * chi_b + m;
          partner[a][c][m] = static_cast<unsigned char>(b);
          row[a][c][m] = local[a][b];
        }
  }
};
const Tables& T() {
  static const Tables t;
  return t;
}

// e' = e with the mean of the 8 position vectors removed (translation invariance), then the hat
// transform ê = e' (Hd ⊗ I4); both 3 x 32 column-major (3a + i).
inline void HatCentred(const Mat3x32& e, double* out) {
  const Tables& t = T();
  double tr[3] = {0, 0, 0};
  for (int n = 0; n < 8; ++n)
    for (int i = 0; i < 3; ++i) tr[i] += e(i, 4 * n);
  for (int i = 0; i < 3; ++i) tr[i] *= 0.125;
  double ec[96];
  for (int A = 0; A < 32; ++A)
    for (int i = 0; i < 3; ++i) ec[3 * A + i] = e(i, A) - (A % 4 == 0 ? tr[i] : 0.0);
  for (int chi = 0; chi < 8; ++chi)
    for (int r = 0; r < 12; ++r) {
      double s = 0.0;
      for (int n = 0; n < 8; ++n) s += t.hd[n][chi] * ec[12 * n + r];
      out[12 * chi + r] = s;
    }
}

// x̂ = packed (Γ̂ − Γ̂0) + β Γ̂̇, off-diagonals doubled (global pair order). The full 32 x 32
// Γ̂ + βΓ̂̇ = Σ_i (ê_i + βė̂_i) ⊗ ê_i + β ê_i ⊗ ė̂_i first, vectorised over its columns, then
// packed (row pa ≥ column pb of every pair).
template <int L>
void PackedStrainGram(const double* eh, const double* edh, double beta, const double* gamma0, double* x) {
  using V = simd::Vec<L>;
  const Tables& t = T();
  alignas(64) double et[3][32], dt[3][32], gf[32 * 32];
  for (int b = 0; b < 32; ++b)
    for (int i = 0; i < 3; ++i) et[i][b] = eh[3 * b + i];
  if (edh)
    for (int b = 0; b < 32; ++b)
      for (int i = 0; i < 3; ++i) dt[i][b] = edh[3 * b + i];
  for (int a = 0; a < 32; ++a) {
    V u[3], s[3];
    for (int i = 0; i < 3; ++i) {
      u[i] = Splat<L>(edh ? eh[3 * a + i] + beta * edh[3 * a + i] : eh[3 * a + i]);
      s[i] = Splat<L>(edh ? beta * eh[3 * a + i] : 0.0);
    }
    for (int b = 0; b < 32; b += L) {
      V v = u[0] * Load<L>(et[0] + b) + u[1] * Load<L>(et[1] + b) + u[2] * Load<L>(et[2] + b);
      if (edh) v += s[0] * Load<L>(dt[0] + b) + s[1] * Load<L>(dt[1] + b) + s[2] * Load<L>(dt[2] + b);
      Store<L>(gf + 32 * a + b, v);
    }
  }
  for (int g = 0; g < kNP; ++g) x[g] = t.twice[g] * (gf[t.full[g]] - gamma0[g]);
}

// Ĝ = 𝕂̂ x̂, block by block (𝕂̂^c symmetric, nc = L·NV columns), in column chunks of CV vectors
// (2CV + 3 ≤ R registers: CV accumulators, CV vectors of x̂, two dot products, a broadcast, a load
// fed to memory operands). Chunk columns [c0, c1) take the column form Σ_q x̂_q 𝕂̂[q][c0..c1) over
// the rows q < c1 only, and each row q < c0 also returns its dot product 𝕂̂[q][c0..c1)·x̂[c0..c1)
// to Ĝ_q: the part of 𝕂̂^c above the diagonal chunks is read once for both of its uses and the
// part below not at all (62 % of the block read with 16 registers). The mat-vec streams the
// tensor from L2, so the traffic sets its speed. With 32 registers one chunk (the column form).
template <int L, int R, int NV>
inline void BlockMatVec(const double* Kc, const double* xc, double* gc) {
  using V = simd::Vec<L>;
  constexpr int nc = L * NV, CV = LargestDivisor(NV, (R - 3) / 2), chunks = NV / CV;
  V dot[chunks > 1 ? nc : 1];  // rows' dot products with the chunks right of them (per lane)
  if constexpr (chunks > 1)
    for (int q = 0; q < nc - L * CV; ++q) dot[q] = Splat<L>(0);
  for (int ch = 0; ch < chunks; ++ch) {
    const int c0 = L * CV * ch, c1 = c0 + L * CV;
    V acc[CV], xv[CV];
    for (int v = 0; v < CV; ++v) {
      acc[v] = Splat<L>(0);
      xv[v] = LoadU<L>(xc + c0 + L * v);
    }
    for (int q = 0; q < c0; ++q) {
      const V xq = Splat<L>(xc[q]);
      const double* r = Kc + nc * q + c0;
      V d[2] = {Splat<L>(0), Splat<L>(0)};
      for (int v = 0; v < CV; ++v) {
        const V k = Load<L>(r + L * v);
        acc[v] += xq * k;
        d[v % 2] += k * xv[v];
      }
      dot[q] += d[0] + d[1];
    }
    for (int q = c0; q < c1; ++q) {
      const double xq = xc[q];
      const double* r = Kc + nc * q + c0;
      for (int v = 0; v < CV; ++v) acc[v] += xq * Load<L>(r + L * v);
    }
    for (int v = 0; v < CV; ++v) StoreU<L>(gc + c0 + L * v, acc[v]);
  }
  if constexpr (chunks > 1)
    for (int q = 0; q < nc - L * CV; q += L) {  // horizontal sums, L rows at a time
      simd::Transpose<L>(dot + q);
      StoreU<L>(gc + q, LoadU<L>(gc + q) + simd::SumRows<L>(dot + q));
    }
}
template <int L, int R>
void MatVec(const double* K, const double* x, double* G) {
  BlockMatVec<L, R, 80 / L>(K, x, G);
  for (int c = 1; c < kBlocks; ++c)
    BlockMatVec<L, R, 64 / L>(K + BlockStorageOffset(c), x + kBlockOffset[c], G + kBlockOffset[c]);
}

// f = 2 ê Ĝ, back to nodal vectors: f_{4n+k} = Σ_χ Hd[n][χ] f̂_{4χ+k}. The 32 columns in chunks
// of CV vectors: 3CV accumulators + 3 broadcasts + 1 load ≤ R.
template <int L, int R>
void ForceFromG(const double* eh, const double* Gf, Vec96* f) {
  using V = simd::Vec<L>;
  constexpr int CV = LargestDivisor(32 / L, (R - 4) / 3);
  const Tables& t = T();
  alignas(64) double fa[3][32];
  for (int q0 = 0; q0 < 32; q0 += L * CV) {
    V acc[3][CV];
    for (int i = 0; i < 3; ++i)
      for (int v = 0; v < CV; ++v) acc[i][v] = Splat<L>(0);
    for (int b = 0; b < 32; ++b) {
      V s[3];
      for (int i = 0; i < 3; ++i) s[i] = Splat<L>(2.0 * eh[3 * b + i]);
      for (int v = 0; v < CV; ++v) {
        const V g = Load<L>(Gf + 32 * b + q0 + L * v);
        for (int i = 0; i < 3; ++i) acc[i][v] += s[i] * g;
      }
    }
    for (int i = 0; i < 3; ++i)
      for (int v = 0; v < CV; ++v) Store<L>(fa[i] + q0 + L * v, acc[i][v]);
  }
  double* fp = f->data();
  for (int n = 0; n < 8; ++n)
    for (int k = 0; k < 4; ++k)
      for (int i = 0; i < 3; ++i) {
        double s = 0.0;
        for (int chi = 0; chi < 8; ++chi) s += t.hd[n][chi] * fa[i][4 * chi + k];
        fp[12 * n + 3 * k + i] = s;
      }
}

// Stage 1 for block c (NC columns) and hat function a: yb[3(a−a0)+i][q] =
// Σ_m ê_{i,b_m} 𝕂̂^c[row(a,c,m)][q]. The 12 factors ê_{i,b_m} stay in registers while the 4 rows
// row(a,c,m) stream by in chunks of NV vectors (12 broadcasts + 3NV accumulators + 1 load ≤ R).
template <int L, int R, int NC>
inline void Stage1Row(const Tables& t, const double* Kc, int c, int a, int a0, const double* eh, double* yb) {
  using V = simd::Vec<L>;
  constexpr int NV = LargestDivisor(NC / L, (R - 13) / 3);
  static_assert(12 + 3 * NV + 1 <= R, "Stage1Row: tile does not fit");
  const double* r[4];
  V s[4][3];
  for (int m = 0; m < 4; ++m) {
    r[m] = Kc + static_cast<size_t>(t.row[a][c][m]) * NC;
    const double* eb = eh + 3 * t.partner[a][c][m];
    for (int i = 0; i < 3; ++i) s[m][i] = Splat<L>(eb[i]);
  }
  double* y = yb + 3 * (a - a0) * NC;
  for (int q0 = 0; q0 < NC; q0 += L * NV) {
    V acc[3][NV];
    for (int i = 0; i < 3; ++i)
      for (int v = 0; v < NV; ++v) acc[i][v] = Splat<L>(0);
    for (int m = 0; m < 4; ++m)
      for (int v = 0; v < NV; ++v) {
        const V k = Load<L>(r[m] + q0 + L * v);
        for (int i = 0; i < 3; ++i) acc[i][v] += s[m][i] * k;
      }
    for (int i = 0; i < 3; ++i)
      for (int v = 0; v < NV; ++v) Store<L>(y + i * NC + q0 + L * v, acc[i][v]);
  }
}

// Stage 1 of one block (NC columns) and group of 8 hat functions.
template <int L, int R, int NC>
inline void Stage1Block(const Tables& t, const double* Kc, int c, int a0, const double* eh, double* yb) {
  for (int a = a0; a < a0 + 8; ++a) Stage1Row<L, R, NC>(t, Kc, c, a, a0, eh, yb);
}

// Stages 1 and 2 run in slabs of G groups of 8 hat functions: the slab's 24G columns of Ŷ (528
// rows, leading dimension 24G) feed rows 24·g0 .. 24·(g0+G)−1 of X. With G = 4 Ŷ is formed whole
// (405 KB); with G = 1 a slab (101 KB) stays in a 512 KB L2 cache next to 𝕂̂ (281 KB) and X. The
// AVX-512 cores this targets have ≥ 1 MB of L2, the AVX2 ones (Zen 2/3) 512 KB: the ISA decides.
template <int R>
constexpr int kSlabGroups = R >= 32 ? 4 : 1;

// Ŷ[g][24(grp − g0) ..] for all 528 pairs and the groups g0 .. g0+G−1: stage 1 per block and group,
// then L x L transposes of the 24 x nc block into rows kBlockOffset[c] + q.
template <int L, int R>
void Stage1(const double* K, const double* eh, int g0, double* yb, double* Y) {
  using V = simd::Vec<L>;
  constexpr int G = kSlabGroups<R>, ld = 24 * G;
  const Tables& t = T();
  for (int c = 0; c < kBlocks; ++c) {
    const int nc = kBlockSize[c];
    const double* Kc = K + BlockStorageOffset(c);
    for (int grp = g0; grp < g0 + G; ++grp) {
      if (nc == 80)
        Stage1Block<L, R, 80>(t, Kc, c, 8 * grp, eh, yb);
      else
        Stage1Block<L, R, 64>(t, Kc, c, 8 * grp, eh, yb);
      V b[L];
      for (int rb = 0; rb < 24 / L; ++rb)
        for (int vb = 0; vb < nc / L; ++vb) {
          for (int k = 0; k < L; ++k) b[k] = Load<L>(yb + (L * rb + k) * nc + L * vb);
          simd::Transpose<L>(b);
          for (int k = 0; k < L; ++k)
            Store<L>(Y + (kBlockOffset[c] + L * vb + k) * ld + 24 * (grp - g0) + L * rb, b[k]);
        }
    }
  }
}

// X[:, 3d+j] = Σ_e w(j,e) Ŷ[p(d,e)][:]   (X 96 x 96 column-major, w 3 x 32 column-major),
// rows L·v0 .. L·(v0+N)−1 of the three columns 3d .. 3d+2 (3N accumulators + 3 broadcasts + 1
// load). Ŷ's row p(d,e) starts at Y + p·ld + shift: a slab of Ŷ (ld = 24·kSlabGroups, shift
// −24·g0 for its first row) or a panel's part of it (ld = 3L, shift 0).
template <int L, int N>
inline void ChunkAxpy(const Tables& t, const double* Y, long ld, long shift, const double* w, int d, int v0,
                      double* X) {
  using V = simd::Vec<L>;
  V acc[3][N];
  for (int j = 0; j < 3; ++j)
    for (int v = 0; v < N; ++v) acc[j][v] = Splat<L>(0);
  for (int e = 0; e < 32; ++e) {
    const double* y = Y + (t.pidx[d][e] * ld + L * v0 + shift);
    V wj[3];
    for (int j = 0; j < 3; ++j) wj[j] = Splat<L>(w[3 * e + j]);
    for (int v = 0; v < N; ++v) {
      const V yv = Load<L>(y + L * v);
      for (int j = 0; j < 3; ++j) acc[j][v] += wj[j] * yv;
    }
  }
  for (int j = 0; j < 3; ++j)
    for (int v = 0; v < N; ++v) StoreU<L>(X + (3 * d + j) * 96 + L * (v0 + v), acc[j][v]);
}
// Vectors v .. vend − 1 of column group d: chunks of N, the remainder by the next smaller chunk.
template <int L, int R, int N>
inline void Stage2Rows(const Tables& t, const double* Y, int g0, const double* w, int d, int v, int vend, double* X) {
  for (; vend - v >= N; v += N) ChunkAxpy<L, N>(t, Y, 24 * kSlabGroups<R>, -24 * g0, w, d, v, X);
  if constexpr (N > 1)
    if (v < vend) Stage2Rows<L, R, N - 1>(t, Y, g0, w, d, v, vend, X);
}
// The slab's rows of X: all, or (`lower`) only the L-row tiles on or below the diagonal
// (simd::MirrorLowerTiles completes X once every slab is done).
template <int L, int R>
void Stage2(const double* Y, int g0, const double* w, double* X, bool lower) {
  constexpr int rows = 24 * kSlabGroups<R> / L, N = LargestDivisor(rows, (R - 4) / 3);
  const int vbeg = 24 * g0 / L, vend = vbeg + rows;
  const Tables& t = T();
  for (int d = 0; d < 32; ++d) {
    const int v = lower ? std::max(vbeg, (3 * d) / L) : vbeg;
    if (v < vend) Stage2Rows<L, R, N>(t, Y, g0, w, d, v, vend, X);
  }
}
// Panels (the 16-register path): stages 1 and 2 for L hat functions a0 = L·P .. a0+L−1 at a
// time, i.e. rows 3L·P .. 3L·P+3L−1 of X. Stage 1 of every block for those hat functions (3L x nc,
// Stage1Row), L x L transposes into the panel's part of Ŷ (528 x 3L, 50 KB with 4 lanes: it stays
// close to L1, where a slab of 8 hat functions, 101 KB, streamed from L2); then stage 2 over all
// 32 partners with one chunk of 3 vectors per column group (9 accumulators + 3 broadcasts + 1
// load). With `lower` only the vectors on or below the diagonal tile of column 3d (as Stage2).
// Same flops as the slabs; 𝕂̂ is still read once per member of each pair.
template <int R>
constexpr bool kPanels = R < 32;

// Stage 2 of a panel over all 32 partners: the panel's 3 vectors of each column group d (from
// the diagonal tile on with `lower`).
template <int L>
inline void PanelStage2(const Tables& t, const double* yp, const double* w, int P, double* X, bool lower) {
  const int dend = lower ? std::min(32, L * (P + 1)) : 32;  // 3d < 3L(P+1)
  for (int d = 0; d < dend; ++d) {
    const int v0 = lower ? std::max(0, (3 * d) / L - 3 * P) : 0;
    if (v0 == 0)
      ChunkAxpy<L, 3>(t, yp, 3 * L, 0, w, d, 0, X);
    else if (v0 == 1)
      ChunkAxpy<L, 2>(t, yp, 3 * L, 0, w, d, 1, X);
    else
      ChunkAxpy<L, 1>(t, yp, 3 * L, 0, w, d, 2, X);
  }
}
// T̂(e, wK) into Xk (lower tiles with lowerK) and, if Xr, T̂(e, wR) into Xr (lower tiles); yb: 3L x 80
// stage-1 block, yp: the panel's Ŷ (528 x 3L).
template <int L, int R>
void PanelTangent(const double* K, const double* eh, const double* wK, const double* wR, double* Xk, double* Xr,
                  bool lowerK, double* yb, double* yp) {
  using V = simd::Vec<L>;
  const Tables& t = T();
  for (int P = 0; P < 32 / L; ++P) {
    const int a0 = L * P;
    for (int c = 0; c < kBlocks; ++c) {
      const int nc = kBlockSize[c];
      const double* Kc = K + BlockStorageOffset(c);
      for (int a = a0; a < a0 + L; ++a) {
        if (nc == 80)
          Stage1Row<L, R, 80>(t, Kc, c, a, a0, eh, yb);
        else
          Stage1Row<L, R, 64>(t, Kc, c, a, a0, eh, yb);
      }
      V b[L];
      double* yc = yp + kBlockOffset[c] * (3 * L);
      for (int rb = 0; rb < 3; ++rb)
        for (int vb = 0; vb < nc / L; ++vb) {
          for (int k = 0; k < L; ++k) b[k] = Load<L>(yb + (L * rb + k) * nc + L * vb);
          simd::Transpose<L>(b);
          for (int k = 0; k < L; ++k) Store<L>(yc + (L * vb + k) * (3 * L) + L * rb, b[k]);
        }
    }
    PanelStage2<L>(t, yp, wK, P, Xk + 3 * L * P, lowerK);
    if (Xr) PanelStage2<L>(t, yp, wR, P, Xr + 3 * L * P, true);
  }
}
// Ĝ as a full symmetric 32 x 32 matrix (row-major, 64-aligned rows).
void FullG(const double* G, double* Gf) {
  const Tables& t = T();
  for (int a = 0; a < 32; ++a)
    for (int b = 0; b < 32; ++b) Gf[32 * a + b] = G[t.pidx[a][b]];
}

// X̂ += 2Ĝ ⊗ I3 (hat space).
void AddGeometric(const double* Gf, double* X) {
  for (int d = 0; d < 32; ++d)
    for (int i = 0; i < 3; ++i) {
      double* col = X + (3 * d + i) * 96 + i;
      const double* g = Gf + 32 * d;
      for (int a = 0; a < 32; ++a) col[3 * a] += 2.0 * g[a];
    }
}

// K = s (Hd ⊗ I12) X (Hd ⊗ I12)ᵀ (all 96 x 96 column-major; X is used as workspace).
// Hd[n][χ] = (−1)^{β(n)·χ}/√8: Walsh–Hadamard butterflies over χ on the 8 block columns and the
// 8 block rows (blocks of 12), all three stages in registers, transform index β -> node n,
// overall factor s/8. With `symmetric` the strict upper triangle is then overwritten by the
// transpose of the lower one (exact symmetry).
template <class V>
inline void Butterfly8(V x[8]) {
  for (int h = 1; h < 8; h <<= 1)
    for (int chi = 0; chi < 8; ++chi) {
      if (chi & h) continue;
      const V p = x[chi], q = x[chi + h];
      x[chi] = p + q;
      x[chi + h] = p - q;
    }
}
// Block-row butterflies of rows off .. off+W−1 of the 12 in every block (χ): column c -> column o.
template <int W>
inline void RowButterfly(const Tables& t, const double* c, double* o, int off, double f) {
  simd::Vec<W> x[8];
  for (int chi = 0; chi < 8; ++chi) x[chi] = LoadU<W>(c + 12 * chi + off);
  Butterfly8(x);
  for (int beta = 0; beta < 8; ++beta) StoreU<W>(o + 12 * t.node_of_beta[beta] + off, f * x[beta]);
}
template <int L, int R>
void HatToNodal(double* X, double* out, double s, bool symmetric) {
  using V = simd::Vec<L>;
  const Tables& t = T();
  // block columns (column 12χ + cc), L rows at a time, in place with the β -> n permutation
  for (int cc = 0; cc < 12; ++cc)
    for (int v = 0; v < 96; v += L) {
      V x[8];
      for (int chi = 0; chi < 8; ++chi) x[chi] = Load<L>(X + (12 * chi + cc) * 96 + v);
      Butterfly8(x);
      for (int beta = 0; beta < 8; ++beta) Store<L>(X + (12 * t.node_of_beta[beta] + cc) * 96 + v, x[beta]);
    }
  // block rows (rows 12χ .. 12χ+11 of every column) into out: 12 = 8 + 4 with 8 lanes
  const double f = 0.125 * s;
  for (int col = 0; col < 96; ++col) {
    const double* c = X + col * 96;
    double* o = out + col * 96;
    if constexpr (12 % L == 0) {
      for (int off = 0; off < 12; off += L) RowButterfly<L>(t, c, o, off, f);
    } else {
      RowButterfly<8>(t, c, o, 0, f);
      RowButterfly<4>(t, c, o, 8, f);
    }
  }
  if (symmetric) simd::MirrorLowerTiles<L>(out, 96, true);
}

}  // namespace

// =============================================================================================

struct InvariantElastic::Impl {
  AlignedBuffer K;       // 𝕂̂, 8 full symmetric blocks, row-major
  double gamma0[kNP];    // packed Γ̂0 of the centred undeformed box
};

InvariantElastic::~InvariantElastic() = default;
InvariantElastic::InvariantElastic(InvariantElastic&&) noexcept = default;
InvariantElastic& InvariantElastic::operator=(InvariantElastic&&) noexcept = default;

InvariantElastic::InvariantElastic(double a, double b, double c, const Material& m, int points, Locking locking)
    : a_(a), b_(b), c_(c), points_(points), locking_(locking) {
  const char* where = "ale::InvariantElastic";
  ThrowIfNotPositive(where, "a", a);
  ThrowIfNotPositive(where, "b", b);
  ThrowIfNotPositive(where, "c", c);
  m.Validate();
  ThrowIfNot(points >= kMinQuadrature && points <= kMaxQuadrature, where, "points", points,
             "must be between 1 and 10 Gauss points per direction (7 integrates exactly)");
  lambda_ = m.Lambda();
  mu_ = m.Mu();
  const ElasticLaw law = ElasticLaw::Of(m, locking);
  const Tables& t = T();

  impl_ = std::make_unique<Impl>();
  Impl& I = *impl_;
  I.K.Reset(kStorage);

  // 𝕂̂ = Σ_g w_g [λ/4 P̂_g P̂_gᵀ + μ/8 Σ_{k,l} ŝ^{kl}_g ŝ^{kl}_gᵀ] over hat pairs, with P̂_(ab) = D̂_a·D̂_b,
  // ŝ^{kl}_(ab) = D̂_ak D̂_bl + D̂_al D̂_bk (Σ_kl ŝŝ = 2(P̂_ad P̂_be + P̂_ae P̂_bd)), D̂ = (Hd⊗I4)ᵀ D: per
  // block, as symmetric rank updates, one ζ-layer of points at a time. Cross-block sums vanish
  // (the Gauss rule is symmetric) and are not formed.
  const GaussRule1D& rule = GaussLegendre(points);
  const int n = points;
  const double jac = a * b * c / 8.0;
  const double sigma[4] = {1.0, a, b, c};
  const double scale[3] = {2.0 / a, 2.0 / b, 2.0 / c};
  const int layer = n * n;
  // Locking::kDecoupled (material.hpp): the λ term over the section's normal strains only (λ_t, P̂ without
  // its h part) and κ_h/4 Ĥ Ĥᵀ, Ĥ_(ab) = D̂_ah D̂_bh, for ½κ_h E_hh².
  Eigen::MatrixXd Pm(kNP, layer), Sm(kNP, 6 * layer), Hm(law.decoupled ? kNP : 0, layer);
  std::array<Eigen::MatrixXd, kBlocks> Kb;
  for (int cb = 0; cb < kBlocks; ++cb) Kb[cb] = Eigen::MatrixXd::Zero(kBlockSize[cb], kBlockSize[cb]);
  const int kl[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
  const double klw[6] = {1.0, 1.0, 1.0, std::sqrt(2.0), std::sqrt(2.0), std::sqrt(2.0)};
  double D[32][3], Dh[32][3];
  for (int kz = 0; kz < n; ++kz) {
    int col = 0;
    for (int ix = 0; ix < n; ++ix)
      for (int iy = 0; iy < n; ++iy, ++col) {
        const ParentBasis pb = EvaluateParentBasis(rule.points[ix], rule.points[iy], rule.points[kz]);
        for (int A = 0; A < 32; ++A) {
          const double s = sigma[A % 4];
          D[A][0] = scale[0] * s * pb.n_xi[A];
          D[A][1] = scale[1] * s * pb.n_eta[A];
          D[A][2] = scale[2] * s * pb.n_zeta[A];
        }
        for (int chi = 0; chi < 8; ++chi)
          for (int k = 0; k < 4; ++k)
            for (int d = 0; d < 3; ++d) {
              double s = 0.0;
              for (int node = 0; node < 8; ++node) s += t.hd[node][chi] * D[4 * node + k][d];
              Dh[4 * chi + k][d] = s;
            }
        const double sw = std::sqrt(rule.weights[ix] * rule.weights[iy] * rule.weights[kz] * jac);
        for (int g = 0; g < kNP; ++g) {
          const double* da = Dh[t.pa[g]];
          const double* db = Dh[t.pb[g]];
          if (law.decoupled) {
            Pm(g, col) = sw * (da[0] * db[0] + da[1] * db[1]);
            Hm(g, col) = sw * (da[2] * db[2]);
          } else {
            Pm(g, col) = sw * (da[0] * db[0] + da[1] * db[1] + da[2] * db[2]);
          }
          for (int s = 0; s < 6; ++s) {
            const int k = kl[s][0], l = kl[s][1];
            Sm(g, 6 * col + s) = sw * klw[s] * (da[k] * db[l] + da[l] * db[k]);
          }
        }
      }
    for (int cb = 0; cb < kBlocks; ++cb) {
      const int r0 = kBlockOffset[cb], nr = kBlockSize[cb];
      Kb[cb].selfadjointView<Eigen::Lower>().rankUpdate(Pm.middleRows(r0, nr),
                                                       0.25 * (law.decoupled ? law.lambda_t : lambda_));
      if (law.decoupled) Kb[cb].selfadjointView<Eigen::Lower>().rankUpdate(Hm.middleRows(r0, nr), 0.25 * law.kappa_h);
      Kb[cb].selfadjointView<Eigen::Lower>().rankUpdate(Sm.middleRows(r0, nr), 0.125 * mu_);
    }
  }
  for (int cb = 0; cb < kBlocks; ++cb) {
    const int nc = kBlockSize[cb];
    double* dst = I.K.p + BlockStorageOffset(cb);
    for (int r = 0; r < nc; ++r)
      for (int q = 0; q < nc; ++q) dst[r * nc + q] = r >= q ? Kb[cb](r, q) : Kb[cb](q, r);
  }

  // Γ̂0 of the centred undeformed box: positions (±a/2, ±b/2, ±c/2), slopes the unit vectors.
  Mat3x32 e0 = Mat3x32::Zero();
  for (int node = 0; node < 8; ++node) {
    const auto xi = NodeParametric(node);
    e0.col(4 * node) = Vec3(0.5 * a * xi[0], 0.5 * b * xi[1], 0.5 * c * xi[2]);
    e0(0, 4 * node + 1) = 1.0;
    e0(1, 4 * node + 2) = 1.0;
    e0(2, 4 * node + 3) = 1.0;
  }
  double eh0[96];
  HatCentred(e0, eh0);
  for (int g = 0; g < kNP; ++g) {
    const double* ea = eh0 + 3 * t.pa[g];
    const double* eb = eh0 + 3 * t.pb[g];
    I.gamma0[g] = ea[0] * eb[0] + ea[1] * eb[1] + ea[2] * eb[2];
  }
}

double InvariantElastic::TensorEntry(int p, int q) const {
  const char* where = "ale::InvariantElastic::TensorEntry";
  ThrowIfNot(p >= 0 && p < kNP, where, "p", p, "must be in 0..527");
  ThrowIfNot(q >= 0 && q < kNP, where, "q", q, "must be in 0..527");
  // 𝕂 in the nodal basis: 𝕂_{AB,CD} = Σ H_Aa H_Bb H_Cd H_De 𝕂̂_{ab,de} over the 4 unordered-pair
  // orderings (slow; for tests).
  const Tables& t = T();
  auto unpack = [](int g, int* A, int* B) {
    int L = 0;
    while ((L + 1) * (L + 2) / 2 <= g) ++L;
    *A = L;
    *B = g - L * (L + 1) / 2;
  };
  int A, B, C, D;
  unpack(p, &A, &B);
  unpack(q, &C, &D);
  auto H = [&](int A_, int a_) { return (A_ % 4 == a_ % 4) ? t.hd[A_ / 4][a_ / 4] : 0.0; };
  auto Khat = [&](int a_, int b_, int d_, int e_) {
    const int c1 = Kappa(a_) ^ Kappa(b_), c2 = Kappa(d_) ^ Kappa(e_);
    if (c1 != c2) return 0.0;
    const int nc = kBlockSize[c1];
    return impl_->K.p[BlockStorageOffset(c1) + static_cast<size_t>(t.local[a_][b_]) * nc + t.local[d_][e_]];
  };
  double s = 0.0;
  for (int a = A % 4; a < 32; a += 4)
    for (int b = B % 4; b < 32; b += 4)
      for (int d = C % 4; d < 32; d += 4)
        for (int e = D % 4; e < 32; e += 4) s += H(A, a) * H(B, b) * H(C, d) * H(D, e) * Khat(a, b, d, e);
  return s;
}

size_t InvariantElastic::MemoryBytes() const {
  return sizeof(*this) + sizeof(Impl) + impl_->K.n * sizeof(double);
}

namespace {

template <int L, int R>
void ForceKernel(const double* Kt, const double* gamma0, const Mat3x32& e, const Mat3x32* e_dot, double beta,
                 Vec96* f, double* energy) {
  alignas(64) double eh[96], edh[96], x[kNP], G[kNP];
  const bool damped = e_dot != nullptr && beta != 0.0;
  HatCentred(e, eh);
  if (damped) HatCentred(*e_dot, edh);
  PackedStrainGram<L>(eh, damped ? edh : nullptr, beta, gamma0, x);
  MatVec<L, R>(Kt, x, G);
  if (energy) {
    // U = ½ ΔΓ : 𝕂 : ΔΓ = ½ x·G (the off-diagonal pairs doubled in x), as CalcEnergy forms it
    alignas(64) double xe[kNP], Ge[kNP];
    const double* xu = x;
    const double* Gu = G;
    if (damped) {  // x and G hold the Kelvin–Voigt stress: the elastic ones apart
      PackedStrainGram<L>(eh, nullptr, 0.0, gamma0, xe);
      MatVec<L, R>(Kt, xe, Ge);
      xu = xe;
      Gu = Ge;
    }
    double U = 0.0;
    for (int g = 0; g < kNP; ++g) U += xu[g] * Gu[g];
    *energy = 0.5 * U;
  }
  alignas(64) double Gf[32 * 32];
  FullG(G, Gf);
  ForceFromG<L, R>(eh, Gf, f);
}

template <int L, int R>
void ForceAndTangentKernel(const double* Kt, const double* gamma0, const Mat3x32& e, const Mat3x32* e_dot,
                           double beta, Vec96* f, Mat96* K, Mat96* R_out, const Mat3x32* de) {
  alignas(64) double eh[96], edh[96], x[kNP], G[kNP];
  const bool damped = e_dot != nullptr && beta != 0.0;
  HatCentred(e, eh);
  if (damped) HatCentred(*e_dot, edh);
  PackedStrainGram<L>(eh, damped ? edh : nullptr, beta, gamma0, x);
  MatVec<L, R>(Kt, x, G);
  alignas(64) double Gf[32 * 32];
  FullG(G, Gf);
  if (f) ForceFromG<L, R>(eh, Gf, f);
  if (!K) {
    if (R_out) R_out->setZero();
    return;
  }
  Scratch& s = GetScratch();
  alignas(64) double wK[96], wR[96];
  const bool want_R = damped && R_out;
  for (int k = 0; k < 96; ++k) {
    wR[k] = 4.0 * eh[k];
    wK[k] = 4.0 * (damped ? eh[k] + beta * edh[k] : eh[k]);
  }
  // T̂(e, u), u = e + βė (u = e undamped: symmetric) into x; with R also T̂(e, e) into xr
  if constexpr (kPanels<R>) {
    PanelTangent<L, R>(Kt, eh, wK, want_R ? wR : nullptr, s.x.p, want_R ? s.xr.p : nullptr, !damped, s.yblk.p,
                       s.y.p);
  } else {
    for (int g0 = 0; g0 < 4; g0 += kSlabGroups<R>) {
      Stage1<L, R>(Kt, eh, g0, s.yblk.p, s.y.p);
      if (want_R) Stage2<L, R>(s.y.p, g0, wR, s.xr.p, true);
      Stage2<L, R>(s.y.p, g0, wK, s.x.p, !damped);
    }
  }
  if (want_R) {
    simd::MirrorLowerTiles<L>(s.xr.p, 96, false);
    HatToNodal<L, R>(s.xr.p, R_out->data(), beta, true);  // R = β T(e, e)
  } else if (R_out) {
    R_out->setZero();
  }
  double* X = s.x.p;
  if (!damped) simd::MirrorLowerTiles<L>(X, 96, false);  // X symmetric up to round-off
  if (de) {
    // G* = G − 𝕂 : (d̂ᵀd̂): the hat transform is orthogonal (Hd) and centring is linear, so
    // the Gram matrix of the hat-transformed increment is the hat transform of deᵀde.
    alignas(64) double dh[96], xd[kNP], Gd[kNP];
    HatCentred(*de, dh);
    static const double kNoReference[kNP] = {};
    PackedStrainGram<L>(dh, nullptr, 0.0, kNoReference, xd);
    MatVec<L, R>(Kt, xd, Gd);
    for (int g = 0; g < kNP; ++g) G[g] -= Gd[g];
    FullG(G, Gf);
  }
  AddGeometric(Gf, X);
  HatToNodal<L, R>(X, K->data(), 1.0, !damped);
}

}  // namespace

namespace detail {

void KernelAccess::InvariantForce(const InvariantElastic& inv, const Mat3x32& e, const Mat3x32* e_dot, double beta,
                                  Vec96* f, KernelShape shape, double* energy) {
  const auto& I = *inv.impl_;
  constexpr int L512 = simd::kAvx512Lanes, R512 = simd::kAvx512Registers;
  if (shape == KernelShape::kAvx512)
    ForceKernel<L512, R512>(I.K.p, I.gamma0, e, e_dot, beta, f, energy);
  else
    ForceKernel<simd::kLanes, simd::kRegisters>(I.K.p, I.gamma0, e, e_dot, beta, f, energy);
}

void KernelAccess::InvariantForceAndTangent(const InvariantElastic& inv, const Mat3x32& e, const Mat3x32* e_dot,
                                            double beta, Vec96* f, Mat96* K, Mat96* R, const Mat3x32* de,
                                            KernelShape shape) {
  const auto& I = *inv.impl_;
  constexpr int L512 = simd::kAvx512Lanes, R512 = simd::kAvx512Registers;
  if (shape == KernelShape::kAvx512)
    ForceAndTangentKernel<L512, R512>(I.K.p, I.gamma0, e, e_dot, beta, f, K, R, de);
  else
    ForceAndTangentKernel<simd::kLanes, simd::kRegisters>(I.K.p, I.gamma0, e, e_dot, beta, f, K, R, de);
}

}  // namespace detail

void InvariantElastic::CalcForce(const Mat3x32& e, const Mat3x32* e_dot, double beta, Vec96* f, double* energy) const {
  detail::KernelAccess::InvariantForce(*this, e, e_dot, beta, f, detail::KernelShape::kNative, energy);
}

double InvariantElastic::CalcEnergy(const Mat3x32& e) const {
  alignas(64) double eh[96], x[kNP], G[kNP];
  HatCentred(e, eh);
  PackedStrainGram<simd::kLanes>(eh, nullptr, 0.0, impl_->gamma0, x);
  MatVec<simd::kLanes, simd::kRegisters>(impl_->K.p, x, G);
  double U = 0.0;
  for (int g = 0; g < kNP; ++g) U += x[g] * G[g];
  return 0.5 * U;
}

void InvariantElastic::CalcForceAndTangent(const Mat3x32& e, const Mat3x32* e_dot, double beta, Vec96* f, Mat96* K,
                                           Mat96* R, const Mat3x32* de) const {
  detail::KernelAccess::InvariantForceAndTangent(*this, e, e_dot, beta, f, K, R, de, detail::KernelShape::kNative);
}

}  // namespace ale
