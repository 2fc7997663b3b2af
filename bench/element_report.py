#!/usr/bin/env python3
"""Element-kernel report with one column group per instruction set.

  element_report.py OUT.md LABEL=KERNELS.json,PEAK.json[,PEAK2.json] [LABEL=...]...

Each LABEL is one build (e.g. "AVX2 (native)", "AVX2 (x86-64-v3)", "AVX-512 (native)"): its
bench_element JSON and one or two bench_peak JSON files (run before and after the kernels; the
larger peak is used, both are printed). For every benchmark the table gives, per build, the median
CPU time per call and the achieved fraction of THAT build's measured FMA peak (AVX-512 peak for an
AVX-512 build, AVX2 peak otherwise). The hand-written analysis below the marker line of an existing
OUT.md is kept.
"""
import datetime
import json
import os
import subprocess
import sys

MARKER = "<!-- analysis: hand-written below this line, kept by bench/run_element_bench.sh -->"

KERNEL = {
    "BM_ElasticForce": "CalcElasticForce",
    "BM_ElasticForceTangent": "CalcElasticForceAndTangent",
    "BM_MakeFixedLength": "MakeFixedLength (one-off per length)",
    "BM_CalcInertiaTables": "CalcInertiaTables (per length change)",
    "BM_CalcMassMatrix": "CalcMassMatrix (98 x 98)",
    "BM_CalcInertialForce": "CalcInertialForce",
    "BM_AleElasticForce": "CalcAleElasticForce (98 coords)",
    "BM_TangentPart": "Eigen replica of the old quad-4 tangent",
}
SECTION = {
    "BM_ElasticForce": "Elastic force (fixed length, 96 coordinates)",
    "BM_ElasticForceTangent": "Elastic force + tangent (fixed length)",
    "BM_MakeFixedLength": "Tables (one-off per length)",
    "BM_CalcInertiaTables": "Tables (one-off per length)",
    "BM_CalcMassMatrix": "ALE element (98 coordinates, quadrature 4)",
    "BM_CalcInertialForce": "ALE element (98 coordinates, quadrature 4)",
    "BM_AleElasticForce": "ALE element (98 coordinates, quadrature 4)",
    "BM_TangentPart": "Eigen replica of the pre-rewrite quad-4 tangent, stage by stage (the real kernel must not be slower than stage 6)",
}


def sh(cmd):
    try:
        return subprocess.run(cmd, shell=True, capture_output=True, text=True, timeout=20).stdout.strip()
    except Exception:
        return ""


def aggregates(path):
    data = json.load(open(path))
    runs = {}
    for b in data["benchmarks"]:
        runs.setdefault(b.get("run_name", b["name"]), {})[b.get("aggregate_name", "single")] = b
    return data["context"], runs


def to_us(entry, key="cpu_time"):
    return entry[key] * {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}[entry.get("time_unit", "ns")]


def peaks(path):
    _, runs = aggregates(path)
    p512 = p256 = 0.0
    for name, aggs in runs.items():
        m = aggs.get("median") or aggs.get("single")
        if not m or m.get("error_occurred") or "FLOP/s" not in m:
            continue
        if "Avx512" in name:
            p512 = max(p512, m["FLOP/s"])
        elif "Avx2" in name:
            p256 = max(p256, m["FLOP/s"])
    return p512, p256


def fmt_t(us):
    if us >= 1000:
        return f"{us / 1000:.2f} ms"
    return f"{us:.3g}" if us < 10 else f"{us:.1f}"


def main():
    out_md = sys.argv[1]
    builds = []
    for arg in sys.argv[2:]:
        label, files = arg.split("=", 1)
        files = files.split(",")
        ctx, runs = aggregates(files[0])
        pk = [peaks(f) for f in files[1:]]
        p512 = max(p[0] for p in pk)
        p256 = max(p[1] for p in pk)
        isa_peak = p512 or p256
        builds.append(dict(label=label, ctx=ctx, runs=runs, peaks=pk, peak=isa_peak,
                           isa="AVX-512" if p512 else "AVX2", files=files))

    names = []
    for b in builds:
        for n in b["runs"]:
            if n not in names:
                names.append(n)

    lines = []
    section = None
    for name in names:
        base = name.split("/")[0]
        sec = SECTION.get(base, "Other")
        if sec != section:
            section = sec
            lines += ["", f"### {sec}", ""]
            head = "| kernel | case | flop/call |" + "".join(f" {b['label']}: µs | % of peak |" for b in builds)
            lines.append(head)
            lines.append("|---|---|---:|" + "---:|---:|" * len(builds))
        label = flop = ""
        cells = ""
        for b in builds:
            aggs = b["runs"].get(name)
            med = (aggs or {}).get("median") or (aggs or {}).get("single")
            if not med or med.get("error_occurred"):
                cells += " | |"
                continue
            label = label or med.get("label", "") or name.split("/", 1)[-1]
            f = med.get("flop", 0.0)
            if f and not flop:
                flop = f"{f / 1e6:.3g} M" if f >= 1e6 else f"{f / 1e3:.3g} k"
            rate = med.get("FLOP/s", 0.0)
            pct = f"{100 * rate / b['peak']:.0f} %" if b["peak"] and rate else ""
            cells += f" {fmt_t(to_us(med))} | {pct} |"
        lines.append(f"| {KERNEL.get(base, base)} | {label} | {flop} |" + cells)

    cpu = {}
    for line in sh("LC_ALL=C lscpu").splitlines():
        if ":" in line:
            k, v = line.split(":", 1)
            cpu[k.strip()] = v.strip()
    head = ["# Element kernel benchmarks", "",
            "Generated by `bench/run_element_bench.sh` (`bench/element_report.py`): Google Benchmark, one "
            "thread, median CPU time of the repetitions per call; % of peak = analytic flop count / CPU time "
            "against the FMA peak that `bench_peak` measured for the build's instruction set in the same run "
            "(flop counts: comments in `bench/bench_element.cpp`; a multiply-add counts 2).", ""]
    for b in builds:
        c = b["ctx"]
        pk = ", ".join(f"{(p[0] or p[1]) / 1e9:.1f}" for p in b["peaks"])
        load = ", ".join(f"{x:.2f}" for x in c.get("load_avg", []))
        src = os.path.basename(b["files"][0])
        head.append(f"* **{b['label']}** ({b['isa']}): {c.get('date', '?')}, {c.get('host_name', '?')}, "
                    f"{c.get('num_cpus', '?')} CPUs at {c.get('mhz_per_cpu', '?')} MHz (as reported); "
                    f"FMA peak {pk} GFLOP/s in the runs before/after the kernels, % against "
                    f"{b['peak'] / 1e9:.1f}; load average at start {load or '?'}; data `{src}`.")
    head.append(f"* **Machine of this generation:** {cpu.get('Model name', '?')}, "
                f"{cpu.get('CPU(s)', '?')} vCPUs, {cpu.get('L2 cache', '?')} L2; compiler "
                f"{sh('c++ --version | head -n 1')}; source `{sh('git rev-parse --short HEAD')}`, "
                f"{datetime.date.today().isoformat()}.")
    head.append("* **Element:** a = 0.2, b = 0.1, c = 0.5; E = 2e11, ν = 0.3, ρ = 7800; deformed random state "
                "(5 % perturbation); damping β = 0.01 s with random ė where marked.")
    generated = "\n".join(head + lines) + "\n"

    analysis = "\n"
    if os.path.exists(out_md):
        old = open(out_md, encoding="utf-8").read()
        if MARKER in old:
            analysis = old[old.index(MARKER) + len(MARKER):]
    with open(out_md, "w", encoding="utf-8") as fh:
        fh.write(generated + "\n" + MARKER + analysis)
    print(f"wrote {out_md}")


if __name__ == "__main__":
    main()
