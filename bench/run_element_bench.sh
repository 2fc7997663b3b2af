#!/usr/bin/env bash
# Build and run the per-element kernel benchmarks and the FMA-peak microbenchmark for one or more
# build trees (one per instruction set), then write docs/benchmarks/element_kernels.md with the
# builds side by side (bench/element_report.py; the hand-written analysis below the marker line of
# an existing file is kept).
#
# For every build tree: bench_peak, bench_element, bench_peak again (the peak of the same run is
# the reference of that build's "% of peak"), written to
#   docs/benchmarks/element_kernels_<slug>.json, fma_peak_<slug>_{before,after}.json
#
# Usage: bench/run_element_bench.sh [extra bench_element arguments, e.g. --benchmark_filter=Tangent]
# Environment:
#   BUILDS   space-separated DIR:SLUG:LABEL triples (LABEL may contain '_' for spaces), default
#            "build:avx2_native:AVX2_native build-x86-64-v3:avx2_x86-64-v3:AVX2_x86-64-v3"
#            (trees that do not exist are skipped; configure one with
#             cmake -S . -B build-x86-64-v3 -DALE_ARCH=x86-64-v3). On an AVX-512 machine use e.g.
#            "build:avx512_native:AVX-512_native build-x86-64-v3:avx2_x86-64-v3:AVX2_(x86-64-v3_on_AVX-512)".
#   KEEP     extra LABEL=KERNELS.json,PEAK.json columns from earlier runs to show beside them
#            (default: the AVX-512 figures of the old kernels, if the files exist)
#   REPS     repetitions (default 5)
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
OUT=docs/benchmarks
REPS=${REPS:-5}
BUILDS=${BUILDS:-"build:avx2_native:AVX2_native build-x86-64-v3:avx2_x86-64-v3:AVX2_x86-64-v3"}
old="$OUT/element_kernels_avx512_77c3c31.json,$OUT/fma_peak_avx512_77c3c31.json"
if [[ -z ${KEEP+x} ]]; then
  KEEP=""
  [[ -f $OUT/element_kernels_avx512_77c3c31.json ]] && KEEP="AVX-512 (old kernels, 77c3c31)=$old"
fi
mkdir -p "$OUT"

args=()
for b in $BUILDS; do
  IFS=: read -r dir slug label <<<"$b"
  label=${label//_/ }
  if [[ ! -f $dir/CMakeCache.txt ]]; then
    echo "skipping $dir (not a configured build tree)" >&2
    continue
  fi
  cmake --build "$dir" --target bench_element bench_peak
  peak() {
    "$dir/bin/bench_peak" --benchmark_repetitions="$REPS" --benchmark_report_aggregates_only=true \
      --benchmark_out="$OUT/fma_peak_${slug}_$1.json" --benchmark_out_format=json
  }
  peak before
  "$dir/bin/bench_element" --benchmark_repetitions="$REPS" --benchmark_report_aggregates_only=true \
    --benchmark_out="$OUT/element_kernels_${slug}.json" --benchmark_out_format=json "$@"
  peak after
  args+=("$label=$OUT/element_kernels_${slug}.json,$OUT/fma_peak_${slug}_before.json,$OUT/fma_peak_${slug}_after.json")
done
[[ ${#args[@]} -gt 0 ]] || { echo "no build tree to benchmark" >&2; exit 1; }
[[ -n $KEEP ]] && args+=("$KEEP")
python3 bench/element_report.py "$OUT/element_kernels.md" "${args[@]}"
