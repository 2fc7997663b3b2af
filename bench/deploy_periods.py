#!/usr/bin/env python3
"""Vibration periods of a deploy/retract run against the cantilever of the current length.

deploy_periods.py RUN_DIR [RUN_DIR ...] [--json]

Reads RUN_DIR/summary.json (E, rho, width, thickness) and RUN_DIR/history.csv (t, tip_z, length)
and prints, per cycle of the tip's vibration (between successive upward zero crossings of tip_z,
linearly interpolated), the period T against 2 pi / omega_1(L), the first cantilever frequency of
the length at the middle of the cycle (Euler-Bernoulli, bending across the thickness):
    omega_1 = 1.8751^2 sqrt(E I / (rho A)) / L^2,   I = width thickness^3 / 12,  A = width thickness
(beta_1 L = 1.87510 is the first root of cos x cosh x = -1). Then the smallest, largest and mean
relative error over the run. --json prints one JSON object per run instead (used by
work_precision_report.py)."""
import csv
import json
import math
import os
import sys

BETA1 = 1.8751040687


def periods(run_dir):
    s = json.load(open(os.path.join(run_dir, "summary.json")))
    p = s["parameters"] if "parameters" in s else s.get("params", {})
    E, rho = float(p["E"]), float(p["rho"])
    w, h = float(p["width"]), float(p["thickness"])
    A, I = w * h, w * h ** 3 / 12.0
    c = math.sqrt(E * I / (rho * A))
    t, z, L = [], [], []
    with open(os.path.join(run_dir, "history.csv")) as f:
        for row in csv.DictReader(f):
            t.append(float(row["t"]))
            z.append(float(row["tip_z"]))
            L.append(float(row["length"]))
    ups = []  # upward zero crossings
    for k in range(1, len(t)):
        if z[k - 1] < 0.0 <= z[k]:
            ups.append(t[k - 1] + (t[k] - t[k - 1]) * (-z[k - 1]) / (z[k] - z[k - 1]))

    def length_at(tt):
        lo, hi = 0, len(t) - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if t[mid] <= tt:
                lo = mid
            else:
                hi = mid
        u = 0.0 if t[hi] == t[lo] else (tt - t[lo]) / (t[hi] - t[lo])
        return L[lo] + u * (L[hi] - L[lo])

    cycles = []
    for a, b in zip(ups, ups[1:]):
        Lm = length_at(0.5 * (a + b))
        T_ref = 2.0 * math.pi * Lm * Lm / (BETA1 ** 2 * c)
        cycles.append({"t0": a, "t1": b, "L": Lm, "T": b - a, "T_ref": T_ref, "err": (b - a) / T_ref - 1.0})
    errs = [x["err"] for x in cycles]
    res = {"run": run_dir, "scene": s.get("scene"), "cycles": len(cycles),
           "cpu_time_s": s.get("cpu_time_s"), "wall_time_s": s.get("wall_time_s"),
           "min_err": min(errs) if errs else float("nan"), "max_err": max(errs) if errs else float("nan"),
           "mean_err": sum(errs) / len(errs) if errs else float("nan"),
           "max_abs_err": max(abs(e) for e in errs) if errs else float("nan"),
           "mean_abs_err": sum(abs(e) for e in errs) / len(errs) if errs else float("nan"),
           "per_cycle": cycles}
    return res


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    as_json = "--json" in sys.argv
    for d in args:
        r = periods(d)
        if as_json:
            print(json.dumps({k: v for k, v in r.items()}))
            continue
        print(f"{d}: {r['cycles']} cycles, period error vs 2 pi/omega_1(L): min {100 * r['min_err']:+.2f} %, "
              f"max {100 * r['max_err']:+.2f} %, mean {100 * r['mean_err']:+.2f} % (CPU {r['cpu_time_s']:.1f} s)")
        for x in r["per_cycle"]:
            print(f"  t {x['t0']:7.3f} .. {x['t1']:7.3f}  L {x['L']:.4f} m  T {x['T']:.5f} s  "
                  f"2pi/w1 {x['T_ref']:.5f} s  {100 * x['err']:+.2f} %")


if __name__ == "__main__":
    main()
