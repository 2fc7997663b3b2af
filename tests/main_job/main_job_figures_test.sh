#!/usr/bin/env bash
# The main job writes its figures: runs scripts/run_main.sh in its quick mode (seconds-long
# versions of every run, the binaries of BUILD_DIR, no build) into a scratch directory, then
# check_figures.py: every figure's PNG, shown in index.html and report.md with its line, and each
# figure's data file equal to the run's own history.csv / sweep.csv numbers. Then the check is
# shown to fail on a data file whose one number was changed, and on a figure taken away.
#   main_job_figures_test.sh BUILD_DIR
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
BUILD="$(cd "$1" && pwd)"
OUT="$(mktemp -d "${TMPDIR:-/tmp}/ale_main_job.XXXXXX")"
trap 'rm -rf "$OUT"' EXIT
if ! command -v gnuplot >/dev/null 2>&1; then
  echo "gnuplot is not installed (Debian: gnuplot-nox): skipped"
  exit 77
fi
ALE_MAIN_NO_BUILD=1 ALE_MAIN_QUICK=1 BUILD_DIR="$BUILD" RESULTS_DIR="$OUT" bash "$ROOT/scripts/run_main.sh" >"$OUT/main.log" 2>&1 ||
  { tail -40 "$OUT/main.log"; echo "run_main.sh failed"; exit 1; }
python3 "$HERE/check_figures.py" "$OUT"

# The check can fail: one number of the pendulum's plotted data changed in its last digit ...
cp "$OUT/figures/pendulum_z.dat" "$OUT/pendulum_z.dat.orig"
python3 - "$OUT/figures/pendulum_z.dat" <<'PY'
import sys
p = sys.argv[1]
lines = open(p).read().split("\n")
i = next(k for k, l in enumerate(lines) if l and not l.startswith("#") and k > 5)
t, z = lines[i].split()
lines[i] = f"{t} {float(z) * (1 + 1e-15)!r}"
open(p, "w").write("\n".join(lines))
PY
if python3 "$HERE/check_figures.py" "$OUT" >/dev/null; then
  echo "check_figures.py did not see a changed number in pendulum_z.dat"
  exit 1
fi
cp "$OUT/pendulum_z.dat.orig" "$OUT/figures/pendulum_z.dat"
# ... and a figure missing from index.html.
sed -i 's/deploy_period.png/deploy_periodX.png/' "$OUT/index.html"
if python3 "$HERE/check_figures.py" "$OUT" >/dev/null; then
  echo "check_figures.py did not see a figure missing from index.html"
  exit 1
fi
echo "main job figures: ok"
