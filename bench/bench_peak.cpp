// Single-core floating-point peak of this machine: FMA throughput with independent accumulators.
//
// Each benchmark runs kInner rounds of NACC independent fused multiply-adds acc = acc·a + b
// (a < 1, so the accumulators converge and never overflow or go subnormal). One AVX-512 vfmadd
// on 8 doubles is 16 flops, one AVX2 vfmadd on 4 doubles 8 flops, a scalar one 2 flops.
// With at least latency × pipes independent chains (4 cycles × 2 FMA pipes = 8 on Zen 4/5 and
// recent Intel cores) the loop is throughput bound and FLOP/s is the core's double-precision FMA
// peak at the clock it sustains. BM_FmaLatency runs a single dependent chain: its time per FMA
// is the FMA latency (4 cycles on these cores), which gives an estimate of the clock rate.
//
// Compiled with -march=native (per-source option in bench/CMakeLists.txt); a variant whose
// instruction set is missing is skipped with a message.
#include <benchmark/benchmark.h>
#include <immintrin.h>

#include <string>

namespace {

constexpr int kInner = 1024;

template <int NACC>
void BM_FmaPeakAvx512(benchmark::State& state) {
#ifdef __AVX512F__
  __m512d acc[NACC];
  for (int k = 0; k < NACC; ++k) acc[k] = _mm512_set1_pd(1.0 + 0.01 * k);
  const __m512d a = _mm512_set1_pd(0.999999), b = _mm512_set1_pd(1.0e-6);
  for (auto _ : state) {
    for (int r = 0; r < kInner; ++r) {
      for (int k = 0; k < NACC; ++k) acc[k] = _mm512_fmadd_pd(acc[k], a, b);
    }
    for (int k = 0; k < NACC; ++k) benchmark::DoNotOptimize(acc[k]);
  }
  state.counters["FLOP/s"] = benchmark::Counter(16.0 * NACC * kInner * static_cast<double>(state.iterations()),
                                                benchmark::Counter::kIsRate);
  state.SetLabel("AVX-512 vfmadd231pd zmm, " + std::to_string(NACC) + " accumulators");
#else
  state.SkipWithError("built without AVX-512F");
#endif
}

template <int NACC>
void BM_FmaPeakAvx2(benchmark::State& state) {
#if defined(__AVX2__) && defined(__FMA__)
  __m256d acc[NACC];
  for (int k = 0; k < NACC; ++k) acc[k] = _mm256_set1_pd(1.0 + 0.01 * k);
  const __m256d a = _mm256_set1_pd(0.999999), b = _mm256_set1_pd(1.0e-6);
  for (auto _ : state) {
    for (int r = 0; r < kInner; ++r) {
      for (int k = 0; k < NACC; ++k) acc[k] = _mm256_fmadd_pd(acc[k], a, b);
    }
    for (int k = 0; k < NACC; ++k) benchmark::DoNotOptimize(acc[k]);
  }
  state.counters["FLOP/s"] = benchmark::Counter(8.0 * NACC * kInner * static_cast<double>(state.iterations()),
                                                benchmark::Counter::kIsRate);
  state.SetLabel("AVX2 vfmadd231pd ymm, " + std::to_string(NACC) + " accumulators");
#else
  state.SkipWithError("built without AVX2/FMA");
#endif
}

void BM_FmaLatency(benchmark::State& state) {
#ifdef __AVX512F__
  __m512d acc = _mm512_set1_pd(1.0);
  const __m512d a = _mm512_set1_pd(0.999999), b = _mm512_set1_pd(1.0e-6);
  for (auto _ : state) {
    for (int r = 0; r < kInner; ++r) acc = _mm512_fmadd_pd(acc, a, b);
    benchmark::DoNotOptimize(acc);
  }
  // one dependent FMA per latency: rate x 4 cycles = clock estimate
  state.counters["FMA/s"] = benchmark::Counter(kInner * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["GHz_if_lat4"] = benchmark::Counter(4.0 * kInner * static_cast<double>(state.iterations()) * 1e-9,
                                                     benchmark::Counter::kIsRate);
  state.SetLabel("one dependent zmm FMA chain");
#else
  state.SkipWithError("built without AVX-512F");
#endif
}

}  // namespace

BENCHMARK_TEMPLATE(BM_FmaPeakAvx512, 8);
BENCHMARK_TEMPLATE(BM_FmaPeakAvx512, 12);
BENCHMARK_TEMPLATE(BM_FmaPeakAvx512, 16);
BENCHMARK_TEMPLATE(BM_FmaPeakAvx512, 24);
BENCHMARK_TEMPLATE(BM_FmaPeakAvx2, 12);
BENCHMARK(BM_FmaLatency);

BENCHMARK_MAIN();
