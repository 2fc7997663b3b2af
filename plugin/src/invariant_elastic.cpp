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
//   x̂ = packed (Γ̂ − Γ̂0) [+ β Γ̂̇], off-diagonals doubled;  Ĝ = 𝕂̂ x̂ (block mat-vec, 35 k);
//   f = 2 ê Ĝ Hᵀ (3 k)                                        -> force ≈ 41 k FMA in all;
//   stage 1   Ŷ[ia][q] = Σ_b ê_ib 𝕂̂[p(a,b)][q]: 4 terms per entry, 203 k, vectorised over the
//             block columns q, then 8 x 8 register transposes into Ŷ[q][ia];
//   stage 2   K̂[:, 3d+j] = Σ_e 4û_je Ŷ[p(d,e)][:]: 96-wide register-blocked axpys, 295 k, or
//             163 k for a symmetric result (tiles on/below the diagonal, then mirrored);
//             û = ê + βė̂ (damped K), û = ê (undamped K, and R = β T̂(e,e));
//   K̂ += 2Ĝ⊗I, then K = (Hd⊗I12) K̂ (Hd⊗I12)ᵀ by Walsh–Hadamard butterflies (55 k adds).
// Undamped tangent ≈ 0.40 M FMA + 0.06 M adds + 22 k shuffles; damped K 0.53 M, K and R 0.70 M.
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

// The 8-wide vector type below is internal (anonymous namespace); without AVX-512 GCC warns that
// passing it by value "changes the ABI", which cannot matter here.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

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

// ---------------------------------------------------------------------------------------------
// 8-wide double vectors. With AVX-512, a GCC/Clang vector-extension type (one zmm register);
// otherwise a struct of native 4- (AVX) or 2-wide (SSE2) vectors: GCC lowers 64-byte vector
// types very poorly on narrower targets (10x slower), the struct form keeps them in registers.
// may_alias: the types are used to access double arrays.
#if defined(__has_builtin)
#if __has_builtin(__builtin_shufflevector)
#define ALE_HAVE_SHUFFLEVECTOR 1
#endif
#endif

#if defined(__AVX512F__)
typedef double v8d __attribute__((vector_size(64), __may_alias__));
typedef double v8du __attribute__((vector_size(64), __may_alias__, aligned(8)));
typedef double v4d __attribute__((vector_size(32), __may_alias__));
typedef double v4du __attribute__((vector_size(32), __may_alias__, aligned(8)));

inline v8d Load(const double* p) { return *reinterpret_cast<const v8d*>(p); }  // 64-aligned
inline void Store(double* p, v8d v) { *reinterpret_cast<v8d*>(p) = v; }        // 64-aligned
inline v8d LoadU(const double* p) { return *reinterpret_cast<const v8du*>(p); }
inline void StoreU(double* p, v8d v) { *reinterpret_cast<v8du*>(p) = v; }
inline v4d Load4U(const double* p) { return *reinterpret_cast<const v4du*>(p); }
inline void Store4U(double* p, v4d v) { *reinterpret_cast<v4du*>(p) = v; }
inline v8d Splat(double s) { return v8d{s, s, s, s, s, s, s, s}; }

#ifdef ALE_HAVE_SHUFFLEVECTOR
#define ALE_SHUF(a, b, ...) __builtin_shufflevector(a, b, __VA_ARGS__)
#else
typedef long long v8i __attribute__((vector_size(64)));
#define ALE_SHUF(a, b, ...) __builtin_shuffle(a, b, v8i{__VA_ARGS__})
#endif

// In-register 8 x 8 transpose: r[k] (row k) -> r[k] (column k).
inline void Transpose8(v8d r[8]) {
  v8d t[8], u[8];
  for (int k = 0; k < 8; k += 2) {
    t[k] = ALE_SHUF(r[k], r[k + 1], 0, 8, 2, 10, 4, 12, 6, 14);
    t[k + 1] = ALE_SHUF(r[k], r[k + 1], 1, 9, 3, 11, 5, 13, 7, 15);
  }
  for (int k = 0; k < 8; k += 4) {
    for (int m = 0; m < 2; ++m) {
      u[k + m] = ALE_SHUF(t[k + m], t[k + m + 2], 0, 1, 8, 9, 4, 5, 12, 13);
      u[k + m + 2] = ALE_SHUF(t[k + m], t[k + m + 2], 2, 3, 10, 11, 6, 7, 14, 15);
    }
  }
  for (int m = 0; m < 4; ++m) {
    r[m] = ALE_SHUF(u[m], u[m + 4], 0, 1, 2, 3, 8, 9, 10, 11);
    r[m + 4] = ALE_SHUF(u[m], u[m + 4], 4, 5, 6, 7, 12, 13, 14, 15);
  }
}

#else  // no AVX-512

#if defined(__AVX__)
constexpr int kLanes = 4;
#else
constexpr int kLanes = 2;
#endif
typedef double vn __attribute__((vector_size(8 * kLanes), __may_alias__));
typedef double vnu __attribute__((vector_size(8 * kLanes), __may_alias__, aligned(8)));

template <int W>
struct VecW {  // W doubles as W / kLanes native vectors
  static constexpr int P = W / kLanes;
  vn p[P];
  VecW& operator+=(const VecW& o) {
    for (int i = 0; i < P; ++i) p[i] += o.p[i];
    return *this;
  }
};
template <int W>
inline VecW<W> operator+(VecW<W> a, const VecW<W>& b) { return a += b; }
template <int W>
inline VecW<W> operator-(VecW<W> a, const VecW<W>& b) {
  for (int i = 0; i < VecW<W>::P; ++i) a.p[i] -= b.p[i];
  return a;
}
template <int W>
inline VecW<W> operator*(VecW<W> a, const VecW<W>& b) {
  for (int i = 0; i < VecW<W>::P; ++i) a.p[i] *= b.p[i];
  return a;
}
template <int W>
inline VecW<W> operator*(double s, VecW<W> a) {
  for (int i = 0; i < VecW<W>::P; ++i) a.p[i] *= s;
  return a;
}
template <int W>
inline VecW<W> LoadW(const double* p) {
  VecW<W> v;
  for (int i = 0; i < VecW<W>::P; ++i) v.p[i] = *reinterpret_cast<const vnu*>(p + kLanes * i);
  return v;
}
template <int W>
inline void StoreW(double* p, const VecW<W>& v) {
  for (int i = 0; i < VecW<W>::P; ++i) *reinterpret_cast<vnu*>(p + kLanes * i) = v.p[i];
}
typedef VecW<8> v8d;
typedef VecW<4> v4d;
inline v8d Load(const double* p) { return LoadW<8>(p); }
inline void Store(double* p, const v8d& v) { StoreW<8>(p, v); }
inline v8d LoadU(const double* p) { return LoadW<8>(p); }
inline void StoreU(double* p, const v8d& v) { StoreW<8>(p, v); }
inline v4d Load4U(const double* p) { return LoadW<4>(p); }
inline void Store4U(double* p, const v4d& v) { StoreW<4>(p, v); }
inline v8d Splat(double s) {
  v8d v;
  for (int i = 0; i < v8d::P; ++i)
    for (int l = 0; l < kLanes; ++l) v.p[i][l] = s;
  return v;
}

// kLanes x kLanes transpose of native vectors.
inline void TransposeNative(vn r[kLanes]) {
#if defined(__AVX__)
#ifdef ALE_HAVE_SHUFFLEVECTOR
#define ALE_SHUF4(a, b, ...) __builtin_shufflevector(a, b, __VA_ARGS__)
#else
  typedef long long v4i __attribute__((vector_size(32)));
#define ALE_SHUF4(a, b, ...) __builtin_shuffle(a, b, v4i{__VA_ARGS__})
#endif
  const vn t0 = ALE_SHUF4(r[0], r[1], 0, 4, 2, 6), t1 = ALE_SHUF4(r[0], r[1], 1, 5, 3, 7);
  const vn t2 = ALE_SHUF4(r[2], r[3], 0, 4, 2, 6), t3 = ALE_SHUF4(r[2], r[3], 1, 5, 3, 7);
  r[0] = ALE_SHUF4(t0, t2, 0, 1, 4, 5);
  r[1] = ALE_SHUF4(t1, t3, 0, 1, 4, 5);
  r[2] = ALE_SHUF4(t0, t2, 2, 3, 6, 7);
  r[3] = ALE_SHUF4(t1, t3, 2, 3, 6, 7);
#else
#ifdef ALE_HAVE_SHUFFLEVECTOR
#define ALE_SHUF2(a, b, ...) __builtin_shufflevector(a, b, __VA_ARGS__)
#else
  typedef long long v2i __attribute__((vector_size(16)));
#define ALE_SHUF2(a, b, ...) __builtin_shuffle(a, b, v2i{__VA_ARGS__})
#endif
  const vn t0 = ALE_SHUF2(r[0], r[1], 0, 2), t1 = ALE_SHUF2(r[0], r[1], 1, 3);
  r[0] = t0;
  r[1] = t1;
#endif
}
// 8 x 8 transpose from kLanes x kLanes blocks.
inline void Transpose8(v8d r[8]) {
  constexpr int N = kLanes, P = 8 / kLanes;
  v8d out[8];
  for (int bi = 0; bi < P; ++bi)
    for (int bj = 0; bj < P; ++bj) {
      vn blk[N];
      for (int t = 0; t < N; ++t) blk[t] = r[bi * N + t].p[bj];
      TransposeNative(blk);
      for (int t = 0; t < N; ++t) out[bj * N + t].p[bi] = blk[t];
    }
  for (int k = 0; k < 8; ++k) r[k] = out[k];
}

#endif  // AVX-512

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

// Per-thread scratch of the tangent (allocated on the first call on a thread): Ŷ[q][96], the
// 24 x 80 stage-1 block and the 96 x 96 hat-space tangent (≈ 0.49 MB).
struct Scratch {
  AlignedBuffer y, yblk, x;
  Scratch() : y(static_cast<size_t>(kNP) * 96), yblk(24 * 80), x(96 * 96) {}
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

// x̂ = packed (Γ̂ − Γ̂0) + β Γ̂̇, off-diagonals doubled (global pair order).
void PackedStrainGram(const double* eh, const double* edh, double beta, const double* gamma0, double* x) {
  const Tables& t = T();
  for (int g = 0; g < kNP; ++g) {
    const double* ea = eh + 3 * t.pa[g];
    const double* eb = eh + 3 * t.pb[g];
    double v = ea[0] * eb[0] + ea[1] * eb[1] + ea[2] * eb[2] - gamma0[g];
    if (edh) {
      const double* da = edh + 3 * t.pa[g];
      const double* db = edh + 3 * t.pb[g];
      v += beta * (da[0] * eb[0] + da[1] * eb[1] + da[2] * eb[2] + ea[0] * db[0] + ea[1] * db[1] + ea[2] * db[2]);
    }
    x[g] = t.pa[g] == t.pb[g] ? v : 2.0 * v;
  }
}

// Ĝ = 𝕂̂ x̂, block by block (column form: Ĝ^c = Σ_q x̂_q 𝕂̂^c[q][:], 𝕂̂^c symmetric).
template <int NV>
inline void BlockMatVec(const double* Kc, const double* xc, double* gc) {
  v8d acc[NV];
  for (int v = 0; v < NV; ++v) acc[v] = Splat(0);
  for (int q = 0; q < 8 * NV; ++q) {
    const double xq = xc[q];
    const double* r = Kc + 8 * NV * q;
    for (int v = 0; v < NV; ++v) acc[v] += xq * Load(r + 8 * v);
  }
  for (int v = 0; v < NV; ++v) StoreU(gc + 8 * v, acc[v]);
}
void MatVec(const double* K, const double* x, double* G) {
  BlockMatVec<10>(K, x, G);
  for (int c = 1; c < kBlocks; ++c)
    BlockMatVec<8>(K + BlockStorageOffset(c), x + kBlockOffset[c], G + kBlockOffset[c]);
}

// f = 2 ê Ĝ, back to nodal vectors: f_{4n+k} = Σ_χ Hd[n][χ] f̂_{4χ+k}.
void ForceFromG(const double* eh, const double* Gf, Vec96* f) {
  const Tables& t = T();
  v8d acc[3][4];
  for (int i = 0; i < 3; ++i)
    for (int v = 0; v < 4; ++v) acc[i][v] = Splat(0);
  for (int b = 0; b < 32; ++b) {
    v8d g[4];
    for (int v = 0; v < 4; ++v) g[v] = Load(Gf + 32 * b + 8 * v);
    for (int i = 0; i < 3; ++i) {
      const double s = 2.0 * eh[3 * b + i];
      for (int v = 0; v < 4; ++v) acc[i][v] += s * g[v];
    }
  }
  alignas(64) double fa[3][32];
  for (int i = 0; i < 3; ++i)
    for (int v = 0; v < 4; ++v) Store(fa[i] + 8 * v, acc[i][v]);
  double* fp = f->data();
  for (int n = 0; n < 8; ++n)
    for (int k = 0; k < 4; ++k)
      for (int i = 0; i < 3; ++i) {
        double s = 0.0;
        for (int chi = 0; chi < 8; ++chi) s += t.hd[n][chi] * fa[i][4 * chi + k];
        fp[12 * n + 3 * k + i] = s;
      }
}

// Stage 1 for block c and the 8 hat functions a0 .. a0+7 (rows 3a+i, 24 in all), columns
// q0 .. q0+8NV−1 of the block: yb[(3(a−a0)+i)][v] = Σ_m ê_{i,b_m} 𝕂̂^c[row(a,c,m)][q0+v].
template <int NV>
inline void Stage1Rows(const double* Kc, int nc, int c, int a0, int q0, const double* eh, double* yb, int ld) {
  const Tables& t = T();
  for (int a = a0; a < a0 + 8; ++a) {
    v8d acc[3][NV];
    for (int i = 0; i < 3; ++i)
      for (int v = 0; v < NV; ++v) acc[i][v] = Splat(0);
    for (int m = 0; m < 4; ++m) {
      const double* r = Kc + static_cast<size_t>(t.row[a][c][m]) * nc + q0;
      const double* eb = eh + 3 * t.partner[a][c][m];
      v8d k[NV];
      for (int v = 0; v < NV; ++v) k[v] = Load(r + 8 * v);
      for (int i = 0; i < 3; ++i) {
        const double s = eb[i];
        for (int v = 0; v < NV; ++v) acc[i][v] += s * k[v];
      }
    }
    for (int i = 0; i < 3; ++i)
      for (int v = 0; v < NV; ++v) Store(yb + (3 * (a - a0) + i) * ld + q0 + 8 * v, acc[i][v]);
  }
}

// Ŷ[g][96] for all 528 pairs: stage 1 per block and group of 8 hat functions, then 8 x 8
// transposes of the 24 x nc block into rows kBlockOffset[c] + q, columns 24·grp ...
void Stage1(const double* K, const double* eh, double* yb, double* Y) {
  for (int c = 0; c < kBlocks; ++c) {
    const int nc = kBlockSize[c];
    const double* Kc = K + BlockStorageOffset(c);
    for (int grp = 0; grp < 4; ++grp) {
      if (nc == 80) {
        Stage1Rows<5>(Kc, nc, c, 8 * grp, 0, eh, yb, nc);
        Stage1Rows<5>(Kc, nc, c, 8 * grp, 40, eh, yb, nc);
      } else {  // two halves: 12 accumulators + 4 loads stay in registers (8 would spill)
        Stage1Rows<4>(Kc, nc, c, 8 * grp, 0, eh, yb, nc);
        Stage1Rows<4>(Kc, nc, c, 8 * grp, 32, eh, yb, nc);
      }
      v8d b[8];
      for (int rb = 0; rb < 3; ++rb)
        for (int vb = 0; vb < nc / 8; ++vb) {
          for (int k = 0; k < 8; ++k) b[k] = Load(yb + (8 * rb + k) * nc + 8 * vb);
          Transpose8(b);
          for (int k = 0; k < 8; ++k) Store(Y + (kBlockOffset[c] + 8 * vb + k) * 96 + 24 * grp + 8 * rb, b[k]);
        }
    }
  }
}

// X[:, 3d+j] = Σ_e w(j,e) Ŷ[p(d,e)][:]   (X 96 x 96 column-major, w 3 x 32 column-major),
// rows 8·v0 .. 8·v0+8N−1 of the three columns 3d .. 3d+2.
template <int N>
inline void Stage2Chunk(const double* Y, const double* w, int d, int v0, double* X) {
  const Tables& t = T();
  v8d acc[3][N];
  for (int j = 0; j < 3; ++j)
    for (int v = 0; v < N; ++v) acc[j][v] = Splat(0);
  for (int e = 0; e < 32; ++e) {
    const double* y = Y + t.pidx[d][e] * 96 + 8 * v0;
    v8d yv[N];
    for (int v = 0; v < N; ++v) yv[v] = Load(y + 8 * v);
    for (int j = 0; j < 3; ++j) {
      const double wj = w[3 * e + j];
      for (int v = 0; v < N; ++v) acc[j][v] += wj * yv[v];
    }
  }
  for (int j = 0; j < 3; ++j)
    for (int v = 0; v < N; ++v) StoreU(X + (3 * d + j) * 96 + 8 * (v0 + v), acc[j][v]);
}
// All of X, or (`lower`) only the 8-row tiles on or below the diagonal, the strictly upper
// tiles then copied from the transposed lower ones (X symmetric up to round-off).
void Stage2(const double* Y, const double* w, double* X, bool lower) {
  for (int d = 0; d < 32; ++d) {
    int v = lower ? (3 * d) / 8 : 0;
    while (v < 12) {
      switch (std::min(6, 12 - v)) {
        case 6: Stage2Chunk<6>(Y, w, d, v, X); v += 6; break;
        case 5: Stage2Chunk<5>(Y, w, d, v, X); v += 5; break;
        case 4: Stage2Chunk<4>(Y, w, d, v, X); v += 4; break;
        case 3: Stage2Chunk<3>(Y, w, d, v, X); v += 3; break;
        case 2: Stage2Chunk<2>(Y, w, d, v, X); v += 2; break;
        default: Stage2Chunk<1>(Y, w, d, v, X); v += 1; break;
      }
    }
  }
  if (lower) {
    v8d b[8];
    for (int I = 0; I < 12; ++I)
      for (int J = I + 1; J < 12; ++J) {
        for (int k = 0; k < 8; ++k) b[k] = LoadU(X + (8 * I + k) * 96 + 8 * J);  // tile (J, I)
        Transpose8(b);
        for (int k = 0; k < 8; ++k) StoreU(X + (8 * J + k) * 96 + 8 * I, b[k]);  // tile (I, J)
      }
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
// overall factor s/8. With `symmetric` the strictly upper triangle of 8 x 8 tiles is then
// overwritten by the transpose of the lower one (exact symmetry).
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
void HatToNodal(double* X, double* out, double s, bool symmetric) {
  const Tables& t = T();
  // block columns (column 12χ + cc), 8 rows at a time, in place with the β -> n permutation
  for (int cc = 0; cc < 12; ++cc)
    for (int v = 0; v < 96; v += 8) {
      v8d x[8];
      for (int chi = 0; chi < 8; ++chi) x[chi] = Load(X + (12 * chi + cc) * 96 + v);
      Butterfly8(x);
      for (int beta = 0; beta < 8; ++beta) Store(X + (12 * t.node_of_beta[beta] + cc) * 96 + v, x[beta]);
    }
  // block rows (rows 12χ .. 12χ+11 of every column) into out
  const double f = 0.125 * s;
  for (int col = 0; col < 96; ++col) {
    const double* c = X + col * 96;
    double* o = out + col * 96;
    v8d x[8];
    v4d y[8];
    for (int chi = 0; chi < 8; ++chi) {
      x[chi] = LoadU(c + 12 * chi);
      y[chi] = Load4U(c + 12 * chi + 8);
    }
    Butterfly8(x);
    Butterfly8(y);
    for (int beta = 0; beta < 8; ++beta) {
      double* d = o + 12 * t.node_of_beta[beta];
      StoreU(d, f * x[beta]);
      Store4U(d + 8, f * y[beta]);
    }
  }
  if (symmetric) {
    v8d b[8];
    for (int I = 0; I < 12; ++I)
      for (int J = I + 1; J < 12; ++J) {
        // lower tile (J, I): rows 8J.., columns 8I..; its column k at out + (8I+k)*96 + 8J
        for (int k = 0; k < 8; ++k) b[k] = LoadU(out + (8 * I + k) * 96 + 8 * J);
        Transpose8(b);
        for (int k = 0; k < 8; ++k) StoreU(out + (8 * J + k) * 96 + 8 * I, b[k]);
      }
    for (int I = 0; I < 12; ++I)  // inside the diagonal tiles
      for (int c = 8 * I + 1; c < 8 * I + 8; ++c)
        for (int r = 8 * I; r < c; ++r) out[c * 96 + r] = out[r * 96 + c];
  }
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

InvariantElastic::InvariantElastic(double a, double b, double c, const Material& m, int points)
    : a_(a), b_(b), c_(c), points_(points) {
  const char* where = "ale::InvariantElastic";
  ThrowIfNotPositive(where, "a", a);
  ThrowIfNotPositive(where, "b", b);
  ThrowIfNotPositive(where, "c", c);
  m.Validate();
  ThrowIfNot(points >= kMinQuadrature && points <= kMaxQuadrature, where, "points", points,
             "must be between 1 and 10 Gauss points per direction (7 integrates exactly)");
  lambda_ = m.Lambda();
  mu_ = m.Mu();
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
  Eigen::MatrixXd Pm(kNP, layer), Sm(kNP, 6 * layer);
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
          Pm(g, col) = sw * (da[0] * db[0] + da[1] * db[1] + da[2] * db[2]);
          for (int s = 0; s < 6; ++s) {
            const int k = kl[s][0], l = kl[s][1];
            Sm(g, 6 * col + s) = sw * klw[s] * (da[k] * db[l] + da[l] * db[k]);
          }
        }
      }
    for (int cb = 0; cb < kBlocks; ++cb) {
      const int r0 = kBlockOffset[cb], nr = kBlockSize[cb];
      Kb[cb].selfadjointView<Eigen::Lower>().rankUpdate(Pm.middleRows(r0, nr), 0.25 * lambda_);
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

void InvariantElastic::CalcForce(const Mat3x32& e, const Mat3x32* e_dot, double beta, Vec96* f) const {
  alignas(64) double eh[96], edh[96], x[kNP], G[kNP];
  const bool damped = e_dot != nullptr && beta != 0.0;
  HatCentred(e, eh);
  if (damped) HatCentred(*e_dot, edh);
  PackedStrainGram(eh, damped ? edh : nullptr, beta, impl_->gamma0, x);
  MatVec(impl_->K.p, x, G);
  alignas(64) double Gf[32 * 32];
  FullG(G, Gf);
  ForceFromG(eh, Gf, f);
}

double InvariantElastic::CalcEnergy(const Mat3x32& e) const {
  alignas(64) double eh[96], x[kNP], G[kNP];
  HatCentred(e, eh);
  PackedStrainGram(eh, nullptr, 0.0, impl_->gamma0, x);
  MatVec(impl_->K.p, x, G);
  double U = 0.0;
  for (int g = 0; g < kNP; ++g) U += x[g] * G[g];
  return 0.5 * U;
}

void InvariantElastic::CalcForceAndTangent(const Mat3x32& e, const Mat3x32* e_dot, double beta, Vec96* f, Mat96* K,
                                           Mat96* R, const Mat3x32* de) const {
  alignas(64) double eh[96], edh[96], x[kNP], G[kNP];
  const bool damped = e_dot != nullptr && beta != 0.0;
  HatCentred(e, eh);
  if (damped) HatCentred(*e_dot, edh);
  PackedStrainGram(eh, damped ? edh : nullptr, beta, impl_->gamma0, x);
  MatVec(impl_->K.p, x, G);
  alignas(64) double Gf[32 * 32];
  FullG(G, Gf);
  if (f) ForceFromG(eh, Gf, f);
  if (!K) {
    if (R) R->setZero();
    return;
  }
  Scratch& s = GetScratch();
  alignas(64) double w[96];
  double* X = s.x.p;
  Stage1(impl_->K.p, eh, s.yblk.p, s.y.p);
  if (damped && R) {
    for (int k = 0; k < 96; ++k) w[k] = 4.0 * eh[k];
    Stage2(s.y.p, w, X, true);  // T̂(e, e); R = β T(e, e)
    HatToNodal(X, R->data(), beta, true);
  } else if (R) {
    R->setZero();
  }
  for (int k = 0; k < 96; ++k) w[k] = 4.0 * (damped ? eh[k] + beta * edh[k] : eh[k]);
  Stage2(s.y.p, w, X, !damped);  // T̂(e, u), u = e + βė (u = e undamped: symmetric)
  if (de) {
    // G* = G − 𝕂 : (d̂ᵀd̂): the hat transform is orthogonal (Hd) and centring is linear, so
    // the Gram matrix of the hat-transformed increment is the hat transform of deᵀde.
    alignas(64) double dh[96], xd[kNP], Gd[kNP];
    HatCentred(*de, dh);
    static const double kNoReference[kNP] = {};
    PackedStrainGram(dh, nullptr, 0.0, kNoReference, xd);
    MatVec(impl_->K.p, xd, Gd);
    for (int g = 0; g < kNP; ++g) G[g] -= Gd[g];
    FullG(G, Gf);
  }
  AddGeometric(Gf, X);
  HatToNodal(X, K->data(), 1.0, !damped);
}

}  // namespace ale
