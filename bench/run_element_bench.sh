#!/usr/bin/env bash
# Build and run the per-element kernel benchmarks and the FMA-peak microbenchmark, then write
#   docs/benchmarks/element_kernels.json   (Google Benchmark JSON, 5 repetitions, aggregates only)
#   docs/benchmarks/fma_peak.json
#   docs/benchmarks/element_kernels.md     (Markdown table; the hand-written analysis below the
#                                           marker line of an existing file is kept)
# Usage: bench/run_element_bench.sh [extra bench_element arguments, e.g. --benchmark_filter=Tangent]
# Environment: BUILD_DIR (default: build, an already configured CMake build tree), REPS (default 5).
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
BUILD_DIR=${BUILD_DIR:-build}
REPS=${REPS:-5}
OUT=docs/benchmarks
mkdir -p "$OUT"

cmake --build "$BUILD_DIR" --target bench_element
cmake --build "$BUILD_DIR" --target bench_peak

"$BUILD_DIR/bin/bench_peak" --benchmark_repetitions="$REPS" --benchmark_report_aggregates_only=true \
  --benchmark_out="$OUT/fma_peak.json" --benchmark_out_format=json
"$BUILD_DIR/bin/bench_element" --benchmark_repetitions="$REPS" --benchmark_report_aggregates_only=true \
  --benchmark_out="$OUT/element_kernels.json" --benchmark_out_format=json "$@"

python3 - "$OUT/element_kernels.json" "$OUT/fma_peak.json" "$OUT/element_kernels.md" "$BUILD_DIR" <<'PY'
import json, os, re, subprocess, sys, datetime

kernels_json, peak_json, md_path, build_dir = sys.argv[1:5]
MARKER = "<!-- analysis: hand-written below this line, kept by bench/run_element_bench.sh -->"


def sh(cmd):
    try:
        return subprocess.run(cmd, shell=True, capture_output=True, text=True, timeout=20).stdout.strip()
    except Exception:
        return ""


def lscpu():
    info = {}
    for line in sh("LC_ALL=C lscpu").splitlines():
        if ":" in line:
            k, v = line.split(":", 1)
            info[k.strip()] = v.strip()
    return info


def cache_var(name):
    try:
        for line in open(os.path.join(build_dir, "CMakeCache.txt"), encoding="utf-8", errors="replace"):
            if line.startswith(name + ":"):
                return line.split("=", 1)[1].strip()
    except OSError:
        pass
    return ""


def aggregates(path):
    """{run_name: {aggregate_name: entry}} in file order."""
    data = json.load(open(path))
    runs = {}
    for b in data["benchmarks"]:
        name = b.get("run_name", b["name"])
        agg = b.get("aggregate_name", "single")
        runs.setdefault(name, {})[agg] = b
    return data["context"], runs


def to_us(entry, key):
    scale = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}[entry.get("time_unit", "ns")]
    return entry[key] * scale


ctx, runs = aggregates(kernels_json)
_, peak_runs = aggregates(peak_json)

# ---- peak -------------------------------------------------------------------------------
peak = {}
for name, aggs in peak_runs.items():
    m = aggs.get("median") or aggs.get("single")
    if m and not m.get("error_occurred"):
        peak[name] = m
p512 = max((m["FLOP/s"] for n, m in peak.items() if "Avx512" in n and "FLOP/s" in m), default=0.0)
p256 = max((m["FLOP/s"] for n, m in peak.items() if "Avx2" in n and "FLOP/s" in m), default=0.0)
ghz = next((m.get("GHz_if_lat4", 0.0) for n, m in peak.items() if "Latency" in n), 0.0)
peak_flops = p512 or p256

# ---- header -----------------------------------------------------------------------------
cpu = lscpu()
model = cpu.get("Model name", "unknown CPU")
ncpu = cpu.get("CPU(s)", str(ctx.get("num_cpus", "?")))
cores = cpu.get("Core(s) per socket", "?")
sockets = cpu.get("Socket(s)", "1")
tpc = cpu.get("Thread(s) per core", "?")
caches = ", ".join(f"{k} {cpu[k]}" for k in ("L1d cache", "L2 cache", "L3 cache") if k in cpu)
if not caches and ctx.get("caches"):
    def size(b):
        return f"{b // 1048576} MiB" if b >= 1048576 else f"{b // 1024} KiB"
    caches = ", ".join(f"L{c['level']}{'d' if c['type'] == 'Data' else ('i' if c['type'] == 'Instruction' else '')} "
                       f"{size(c['size'])}" + (f" (shared by {c['num_sharing']})" if c.get('num_sharing', 1) > 1 else "")
                       for c in ctx["caches"])
caches = caches or "caches unknown"
cxx = cache_var("CMAKE_CXX_COMPILER") or "c++"
compiler = sh(f"'{cxx}' --version | head -n 1") or cxx
build_type = cache_var("CMAKE_BUILD_TYPE")
commit = sh("git rev-parse --short HEAD") or "unknown"
dirty = " (+ uncommitted changes)" if sh("git status --porcelain --untracked-files=no") else ""
date = ctx.get("date") or datetime.datetime.now().isoformat(timespec="seconds")
load = ctx.get("load_avg", [])

# ---- table ------------------------------------------------------------------------------
KERNEL = {
    "BM_ElasticForce": "CalcElasticForce",
    "BM_ElasticForceTangent": "CalcElasticForceAndTangent",
    "BM_MakeFixedLength": "MakeFixedLength (one-off per length)",
    "BM_CalcInertiaTables": "CalcInertiaTables (ALE, per length change)",
    "BM_CalcMassMatrix": "CalcMassMatrix (98 x 98)",
    "BM_CalcInertialForce": "CalcInertialForce",
    "BM_AleElasticForce": "CalcAleElasticForce (98 coords)",
    "BM_TangentPart": "tangent stage (replica of the quadrature kernel)",
}
SECTION = {
    "BM_ElasticForce": "Elastic force (fixed length, 96 coordinates)",
    "BM_ElasticForceTangent": "Elastic force + tangent (fixed length)",
    "BM_MakeFixedLength": "Tables and mass (one-off / per length)",
    "BM_CalcInertiaTables": "Tables and mass (one-off / per length)",
    "BM_CalcMassMatrix": "ALE element (98 coordinates, quadrature 4)",
    "BM_CalcInertialForce": "ALE element (98 coordinates, quadrature 4)",
    "BM_AleElasticForce": "ALE element (98 coordinates, quadrature 4)",
    "BM_TangentPart": "Split of the quadrature tangent at 4 x 4 x 4 points (stages timed alone)",
}


def fmt_t(us):
    if us >= 1000:
        return f"{us/1000:.2f} ms"
    return f"{us:.3g}" if us < 10 else f"{us:.1f}"


def fmt_flop(f):
    if f >= 1e6:
        return f"{f/1e6:.3g} M"
    if f >= 1e3:
        return f"{f/1e3:.3g} k"
    return f"{f:.0f}"


lines = []
section = None
ratios = []
for name, aggs in runs.items():
    med = aggs.get("median") or aggs.get("single")
    if med is None or med.get("error_occurred"):
        continue
    base = name.split("/")[0]
    sec = SECTION.get(base, "Other")
    if sec != section:
        section = sec
        lines.append("")
        lines.append(f"### {sec}")
        lines.append("")
        lines.append("| kernel | quadrature / path | median CPU µs/call | median wall µs/call | CV (CPU) | flop/call | GFLOP/s | % of peak |")
        lines.append("|---|---|---:|---:|---:|---:|---:|---:|")
    cpu_us = to_us(med, "cpu_time")
    wall_us = to_us(med, "real_time")
    ratios.append(wall_us / cpu_us if cpu_us > 0 else 1.0)
    cv = aggs.get("cv")
    if cv is not None:
        cv_s = f"{100*cv['cpu_time']:.1f} %" if cv.get("cpu_time") is not None else ""
    elif "stddev" in aggs and "mean" in aggs and aggs["mean"]["cpu_time"] > 0:
        cv_s = f"{100*aggs['stddev']['cpu_time']/aggs['mean']['cpu_time']:.1f} %"
    else:
        cv_s = ""
    flop = med.get("flop", 0.0)
    rate = med.get("FLOP/s", 0.0)
    label = med.get("label", "") or name.split("/", 1)[-1]
    pct = f"{100*rate/peak_flops:.0f} %" if peak_flops and rate else ""
    lines.append(
        f"| {KERNEL.get(base, base)} | {label} | {fmt_t(cpu_us)} | {fmt_t(wall_us)} | {cv_s} | "
        f"{fmt_flop(flop) if flop else ''} | {rate/1e9:.1f} | {pct} |")

ratios.sort()
med_ratio = ratios[len(ratios) // 2] if ratios else 1.0

out = []
out.append("# Element kernel benchmarks")
out.append("")
out.append(f"Generated by `bench/run_element_bench.sh` from `{os.path.basename(kernels_json)}` "
           f"(Google Benchmark, {len(runs)} benchmarks, median of the repetitions).")
out.append("")
out.append(f"* **Machine:** {model}; {ncpu} logical CPUs ({sockets} socket(s) x {cores} cores, "
           f"{tpc} thread(s) per core); {caches}.")
out.append(f"* **Compiler:** {compiler}; CMake build type {build_type or '?'}; ale_plugin "
           f"-O3 -march=native, bench_element / bench_peak -march=native.")
out.append(f"* **Date:** {date}; source `{commit}`{dirty}; load average at start "
           f"{', '.join(f'{x:.2f}' for x in load) if load else '?'}.")
if peak_flops:
    out.append(f"* **Single-core FP64 peak (measured, bench_peak):** {p512/1e9:.1f} GFLOP/s with AVX-512 FMA "
               f"(zmm, 16 flop per instruction), {p256/1e9:.1f} GFLOP/s with AVX2 FMA; dependent-FMA latency "
               f"gives ≈ {ghz:.2f} GHz if the latency is 4 cycles, i.e. ≈ {p512/1e9/ghz if ghz else 0:.0f} "
               f"flop/cycle (2 x 512-bit FMA pipes = 32). % of peak below is against {peak_flops/1e9:.1f} GFLOP/s.")
out.append("* **Element:** a = 0.2, b = 0.1, c = 0.5; E = 2e11, ν = 0.3, ρ = 7800; deformed random state "
           "(5 % perturbation), damping β = 0.01 s with random ė where marked.")
out.append("* **Timing:** one thread; CPU time per call is the primary figure (FLOP/s = analytic flop count / "
           "CPU time); wall time is shown for comparison. The machine is shared: the median wall/CPU ratio of "
           f"this run is {med_ratio:.2f} (1.00 = no preemption), CV is the coefficient of variation of the CPU "
           "time over the repetitions. Flop counts are analytic, derived from the code (see the comments in "
           "bench/bench_element.cpp); a multiply-add counts 2.")
out.extend(lines)
out.append("")
generated = "\n".join(out) + "\n"

analysis = ""
if os.path.exists(md_path):
    old = open(md_path, encoding="utf-8").read()
    if MARKER in old:
        analysis = old[old.index(MARKER) + len(MARKER):]
with open(md_path, "w", encoding="utf-8") as fh:
    fh.write(generated + "\n" + MARKER + (analysis if analysis else "\n"))
print(f"wrote {md_path}")
PY
