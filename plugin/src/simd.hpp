// Private SIMD layer of the element kernels (element_elastic.cpp, invariant_elastic.cpp).
//
// Vec<W> is a vector of W doubles. If W ≤ kLanes it is one GCC/Clang vector-extension value (one
// register: zmm, ymm or xmm); wider, it is a struct of W / kLanes native vectors. GCC lowers a
// vector-extension type wider than the ISA's registers element by element through general
// registers and the stack (vmovq/vpinsrq, measured 4–10x slower on AVX2 for 64-byte vectors);
// the struct form keeps every part in a register. Kernels are templates over (L lanes, R
// registers): the build uses <kLanes, kRegisters>, and the shapes of an AVX-512 build
// (<kAvx512Lanes, kAvx512Registers>) instantiate on narrower ISAs through the struct form, so their
// tile logic can be tested there. Register tiles are sized so that accumulators + loads + broadcasts ≤ R.
// may_alias: the types are used to access double arrays.
#pragma once

#if defined(__GNUC__) && !defined(__clang__)
// Passing the vector types by value "changes the ABI" between ISAs; they never cross a library
// boundary (kernel-internal, anonymous namespaces).
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

namespace ale {
namespace simd {

#if defined(__AVX512F__)
inline constexpr int kLanes = 8, kRegisters = 32;
#elif defined(__AVX__)
inline constexpr int kLanes = 4, kRegisters = 16;
#else
inline constexpr int kLanes = 2, kRegisters = 16;
#endif

// Lanes and registers of an AVX-512 build: its tiles, instantiated on any ISA (tests).
inline constexpr int kAvx512Lanes = 8, kAvx512Registers = 32;

template <int W>
struct Packed;

namespace detail {
template <int W, bool kWide = (W > kLanes)>
struct VecOf {
  typedef double type __attribute__((vector_size(8 * W), __may_alias__));
  typedef double unaligned __attribute__((vector_size(8 * W), __may_alias__, aligned(8)));
};
template <int W>
struct VecOf<W, true> {
  typedef Packed<W> type;
};
}  // namespace detail

template <int W>
using Vec = typename detail::VecOf<W>::type;
using Native = Vec<kLanes>;

template <int W>
struct Packed {  // W doubles as W / kLanes native vectors
  static_assert(W % kLanes == 0, "Packed<W>: W must be a multiple of the native lane count");
  static constexpr int P = W / kLanes;
  Native p[P];
  Packed& operator+=(const Packed& o) {
    for (int i = 0; i < P; ++i) p[i] += o.p[i];
    return *this;
  }
  Packed& operator-=(const Packed& o) {
    for (int i = 0; i < P; ++i) p[i] -= o.p[i];
    return *this;
  }
};
template <int W>
inline Packed<W> operator+(Packed<W> a, const Packed<W>& b) { return a += b; }
template <int W>
inline Packed<W> operator-(Packed<W> a, const Packed<W>& b) { return a -= b; }
template <int W>
inline Packed<W> operator*(Packed<W> a, const Packed<W>& b) {
  for (int i = 0; i < Packed<W>::P; ++i) a.p[i] *= b.p[i];
  return a;
}
template <int W>
inline Packed<W> operator*(double s, Packed<W> a) {
  for (int i = 0; i < Packed<W>::P; ++i) a.p[i] *= s;
  return a;
}
template <int W>
inline Packed<W> operator*(const Packed<W>& a, double s) { return s * a; }

// Loads and stores: Load/Store need 8·min(W, kLanes)-byte alignment, LoadU/StoreU none.
template <int W>
inline Vec<W> Load(const double* p) {
  if constexpr (W <= kLanes) {
    return *reinterpret_cast<const Vec<W>*>(p);
  } else {
    Vec<W> v;
    for (int i = 0; i < Vec<W>::P; ++i) v.p[i] = Load<kLanes>(p + kLanes * i);
    return v;
  }
}
template <int W>
inline Vec<W> LoadU(const double* p) {
  if constexpr (W <= kLanes) {
    return *reinterpret_cast<const typename detail::VecOf<W>::unaligned*>(p);
  } else {
    Vec<W> v;
    for (int i = 0; i < Vec<W>::P; ++i) v.p[i] = LoadU<kLanes>(p + kLanes * i);
    return v;
  }
}
template <int W>
inline void Store(double* p, const Vec<W>& v) {
  if constexpr (W <= kLanes) {
    *reinterpret_cast<Vec<W>*>(p) = v;
  } else {
    for (int i = 0; i < Vec<W>::P; ++i) Store<kLanes>(p + kLanes * i, v.p[i]);
  }
}
template <int W>
inline void StoreU(double* p, const Vec<W>& v) {
  if constexpr (W <= kLanes) {
    *reinterpret_cast<typename detail::VecOf<W>::unaligned*>(p) = v;
  } else {
    for (int i = 0; i < Vec<W>::P; ++i) StoreU<kLanes>(p + kLanes * i, v.p[i]);
  }
}
template <int W>
inline Vec<W> Splat(double s) {
  // (an initializer list: GCC turns it into one broadcast, lane-by-lane assignment into two shuffles)
  if constexpr (W == 1) {
    return Vec<W>{s};
  } else if constexpr (W == 2) {
    return Vec<W>{s, s};
  } else if constexpr (W == 4) {
    return Vec<W>{s, s, s, s};
  } else if constexpr (W == 8) {
    return Vec<W>{s, s, s, s, s, s, s, s};
  } else {
    Vec<W> v;
    for (int i = 0; i < Vec<W>::P; ++i) v.p[i] = Splat<kLanes>(s);
    return v;
  }
}

// Register transposes: r[k] (row k of a W x W block) -> r[k] (column k).
#if defined(__has_builtin)
#if __has_builtin(__builtin_shufflevector)
#define ALE_SIMD_SHUF(a, b, ...) __builtin_shufflevector(a, b, __VA_ARGS__)
#endif
#endif
#ifndef ALE_SIMD_SHUF  // GCC < 12
#define ALE_SIMD_SHUF(a, b, ...) __builtin_shuffle(a, b, (Index{__VA_ARGS__}))
#define ALE_SIMD_INDEX(n) typedef long long Index __attribute__((vector_size(n)))
#else
#define ALE_SIMD_INDEX(n) static_assert(true)
#endif

template <int W>
inline void Transpose(Vec<W> r[W]) {
  if constexpr (W > kLanes) {  // from kLanes x kLanes blocks
    constexpr int N = kLanes, P = W / kLanes;
    Vec<W> out[W];
    for (int bi = 0; bi < P; ++bi)
      for (int bj = 0; bj < P; ++bj) {
        Native blk[N];
        for (int t = 0; t < N; ++t) blk[t] = r[bi * N + t].p[bj];
        Transpose<N>(blk);
        for (int t = 0; t < N; ++t) out[bj * N + t].p[bi] = blk[t];
      }
    for (int k = 0; k < W; ++k) r[k] = out[k];
  } else if constexpr (W == 2) {
    ALE_SIMD_INDEX(16);
    const Vec<W> t0 = ALE_SIMD_SHUF(r[0], r[1], 0, 2), t1 = ALE_SIMD_SHUF(r[0], r[1], 1, 3);
    r[0] = t0;
    r[1] = t1;
  } else if constexpr (W == 4) {
    ALE_SIMD_INDEX(32);
    const Vec<W> t0 = ALE_SIMD_SHUF(r[0], r[1], 0, 4, 2, 6), t1 = ALE_SIMD_SHUF(r[0], r[1], 1, 5, 3, 7);
    const Vec<W> t2 = ALE_SIMD_SHUF(r[2], r[3], 0, 4, 2, 6), t3 = ALE_SIMD_SHUF(r[2], r[3], 1, 5, 3, 7);
    r[0] = ALE_SIMD_SHUF(t0, t2, 0, 1, 4, 5);
    r[1] = ALE_SIMD_SHUF(t1, t3, 0, 1, 4, 5);
    r[2] = ALE_SIMD_SHUF(t0, t2, 2, 3, 6, 7);
    r[3] = ALE_SIMD_SHUF(t1, t3, 2, 3, 6, 7);
  } else {
    static_assert(W == 8, "Transpose: 2, 4 or 8 lanes");
    ALE_SIMD_INDEX(64);
    Vec<W> t[8], u[8];
    for (int k = 0; k < 8; k += 2) {
      t[k] = ALE_SIMD_SHUF(r[k], r[k + 1], 0, 8, 2, 10, 4, 12, 6, 14);
      t[k + 1] = ALE_SIMD_SHUF(r[k], r[k + 1], 1, 9, 3, 11, 5, 13, 7, 15);
    }
    for (int k = 0; k < 8; k += 4)
      for (int m = 0; m < 2; ++m) {
        u[k + m] = ALE_SIMD_SHUF(t[k + m], t[k + m + 2], 0, 1, 8, 9, 4, 5, 12, 13);
        u[k + m + 2] = ALE_SIMD_SHUF(t[k + m], t[k + m + 2], 2, 3, 10, 11, 6, 7, 14, 15);
      }
    for (int m = 0; m < 4; ++m) {
      r[m] = ALE_SIMD_SHUF(u[m], u[m + 4], 0, 1, 2, 3, 8, 9, 10, 11);
      r[m + 4] = ALE_SIMD_SHUF(u[m], u[m + 4], 4, 5, 6, 7, 12, 13, 14, 15);
    }
  }
}
// out[3k + i] = v[i][k], k < W (three vectors interleaved, e.g. component order -> xyz order).
template <int W>
inline void Interleave3(const Vec<W> v[3], double* out) {
  if constexpr (W == 4 && W <= kLanes) {  // three stores of (x0 y0 z0 x1) (y1 z1 x2 y2) (z2 x3 y3 z3)
    ALE_SIMD_INDEX(32);
    const Vec<W> &x = v[0], &y = v[1], &z = v[2];
    const Vec<W> t0 = ALE_SIMD_SHUF(x, y, 0, 4, 1, 5), t1 = ALE_SIMD_SHUF(y, z, 1, 5, 2, 6),
                 t2 = ALE_SIMD_SHUF(x, y, 3, 7, 3, 7);
    StoreU<W>(out, ALE_SIMD_SHUF(t0, z, 0, 1, 4, 2));
    StoreU<W>(out + 4, ALE_SIMD_SHUF(t1, x, 0, 1, 6, 2));
    StoreU<W>(out + 8, ALE_SIMD_SHUF(z, t2, 2, 4, 5, 3));
  } else {
    alignas(64) double t[3][W];
    for (int i = 0; i < 3; ++i) StoreU<W>(t[i], v[i]);
    for (int k = 0; k < W; ++k)
      for (int i = 0; i < 3; ++i) out[3 * k + i] = t[i][k];
  }
}

#undef ALE_SIMD_SHUF
#undef ALE_SIMD_INDEX

// Out = Cᵀ for W x W tile (I, J) of the n x n column-major C (rows WI.., columns WJ..) into tile (J, I).
template <int W>
inline void TransposeTile(const double* C, double* out, int n, int I, int J) {
  Vec<W> b[W];
  for (int k = 0; k < W; ++k) b[k] = LoadU<W>(C + (W * J + k) * n + W * I);
  Transpose<W>(b);
  for (int k = 0; k < W; ++k) StoreU<W>(out + (W * I + k) * n + W * J, b[k]);
}
// out = Cᵀ (n x n column-major, n a multiple of W; out ≠ C).
template <int W>
inline void TransposeMatrix(const double* C, double* out, int n) {
  for (int I = 0; I < n / W; ++I)
    for (int J = 0; J < n / W; ++J) TransposeTile<W>(C, out, n, I, J);
}
// The strictly upper W x W tiles of C from the transposed lower ones (n a multiple of W); with
// `diagonal` also the strict upper triangle of each diagonal tile (C then exactly symmetric).
template <int W>
inline void MirrorLowerTiles(double* C, int n, bool diagonal) {
  for (int I = 0; I < n / W; ++I) {
    for (int J = I + 1; J < n / W; ++J) TransposeTile<W>(C, C, n, J, I);
    if (diagonal)
      for (int c = W * I + 1; c < W * I + W; ++c)
        for (int r = W * I; r < c; ++r) C[c * n + r] = C[r * n + c];
  }
}
// The lower triangle of C from its upper triangle (C then exactly symmetric).
template <int W>
inline void MirrorUpperTiles(double* C, int n) {
  for (int I = 0; I < n / W; ++I) {
    for (int J = I + 1; J < n / W; ++J) TransposeTile<W>(C, C, n, I, J);
    for (int c = W * I; c < W * I + W; ++c)
      for (int r = c + 1; r < W * I + W; ++r) C[c * n + r] = C[r * n + c];
  }
}

// Σ_k r[k] (pairwise, a fixed order); with a Transpose before it, lane k of the result is the
// horizontal sum of the original r[k].
template <int W>
inline Vec<W> SumRows(Vec<W> r[W]) {
  if constexpr (W >= 8) {
    r[0] += r[4], r[1] += r[5], r[2] += r[6], r[3] += r[7];
  }
  if constexpr (W >= 4) r[0] += r[2], r[1] += r[3];
  if constexpr (W >= 2) r[0] += r[1];
  static_assert(W == 1 || W == 2 || W == 4 || W == 8, "SumRows: 1, 2, 4 or 8 rows");
  return r[0];
}

}  // namespace simd
}  // namespace ale
