#!/usr/bin/env bash
# Main job: installs what is missing, builds, and runs the flagship scenes of the paper:
#   helix    (seed example 4.1, 100 elements, 200 load steps) -> results/helix/
#            (rendered at lambda = 0, 0.25, ..., 1: the shapes of the paper's Fig. 4)
#   pendulum (seed example 4.2, 1, 2, 4, 8 elements)           -> results/pendulum_<n>/
#   deploy, retract (seed example 4.3, boundary elements)       -> results/deploy/, results/retract/
#   deploy and retract are rendered headless: results/<run>/frames/frame_%05d.png (25 per simulated
#   second, 1280x720, von Mises, displacement x 40 / x 20), results/<run>/<run>.mp4 (if ffmpeg is
#   installed); deploy also as the ParaView series deploy.pvd + vtk/
#   spinup, free_spin, hub_deploy, crane (Simbody bridge: rigid hubs, guides and payloads) -> results/<scene>/,
#   spinup rendered to results/spinup/frames (10 per simulated second, down the spin axis)
#   a parameter study (examples/studies/pendulum_random.json, 16 points)  -> results/study_pendulum/
# then draws the figures (scripts/figures.py: results/figures/*.png with their data and a
# reference each, results/index.html), every run's sensor plots (ale_scene plot: results/<run>/plots/)
# and writes results/report.md comparing them with the paper.
#   RESULTS_DIR=<dir>   where the results go (default results)
#   BUILD_DIR=<dir>     build directory (default build)
#   ALE_MAIN_NO_BUILD=1 use the binaries in BUILD_DIR as they are (no setup, no build)
#   ALE_MAIN_QUICK=1    seconds-long versions of every run (checks the pipeline, not the physics;
#                       the tests use it)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
if [[ "${ALE_MAIN_NO_BUILD:-0}" != 1 ]]; then
  bash "$ROOT/scripts/build.sh"
fi
BUILD="${BUILD_DIR:-build}"
BIN="$BUILD/bin/ale_scene"
OUT="${RESULTS_DIR:-results}"
mkdir -p "$OUT"
# Quick mode: short versions of each run (same scenes, same outputs).
quick() { if [[ "${ALE_MAIN_QUICK:-0}" == 1 ]]; then echo "$@"; fi; }
start=$(date +%s)
echo "== helix (seed 4.1): 100 elements, 200 load steps (about half a minute)"
"$BIN" run helix $(quick --set elements=20 --set load_steps=40 --set output_every=1) \
  --render --fps 4 --size 1280x720 --out "$OUT/helix"
for n in 1 2 4 8; do
  echo "== pendulum (seed 4.2): $n element(s)"
  "$BIN" run pendulum --set elements=$n --set output_every=10 $(quick --set t_end=0.2) --out "$OUT/pendulum_$n"
done
echo "== deploy (seed 4.3 case 1): 1.8 m -> 3.657 m at 0.1 m/s"
"$BIN" run deploy $(quick --set speed=0.5 --set t_end=1 --set dt=5e-3) \
  --render --vtk --fps 25 --size 1280x720 --field von_mises --warp 40 --out "$OUT/deploy"
echo "== retract (seed 4.3 case 2): 3 m -> 0.9 m at 0.1 m/s"
"$BIN" run retract $(quick --set speed=0.5 --set t_end=2.5 --set dt=5e-3) \
  --render --fps 25 --size 1280x720 --field von_mises --warp 20 --out "$OUT/retract"
echo "== spinup (Kane, Ryan & Banerjee 1987): cantilever on a hub spun up to 6 rad/s (Simbody bridge)"
"$BIN" run spinup $(quick --set t_end=1) --render --fps 10 --size 1280x720 --out "$OUT/spinup"
echo "== free_spin: a free hub with a bent beam, nothing external acting (Simbody bridge)"
"$BIN" run free_spin $(quick --set t_end=0.2) --out "$OUT/free_spin"
echo "== hub_deploy: beam deploying through a guide on a free spinning Simbody hub"
"$BIN" run hub_deploy $(quick --set t_end=0.2) --out "$OUT/hub_deploy"
echo "== crane: payload on a strip hoisted through a guide on a slewing boom"
"$BIN" run crane $(quick --set t_end=1.5) --out "$OUT/crane"
echo "== parameter study: pendulum tip height and energy drift over random stiffness and damping"
rm -rf "$OUT/study_pendulum"
"$BIN" sweep --study examples/studies/pendulum_random.json $(quick --set t_end=0.1 --samples 4) \
  --jobs 2 --out "$OUT/study_pendulum" >/dev/null
runs_done=$(date +%s)
echo "== figures and sensor plots"
python3 "$ROOT/scripts/figures.py" "$OUT" --bin "$BUILD/bin"
for d in "$OUT"/*/; do
  d="${d%/}"
  if [[ -f "$d/history.csv" && -f "$d/summary.json" ]]; then
    "$BIN" plot "$d" >/dev/null || echo "ale_scene plot $d failed (is gnuplot installed?)"
  fi
done
python3 "$ROOT/scripts/report.py" "$OUT" > "$OUT/report.md"
end=$(date +%s)
cat "$OUT/report.md"
echo "runs $((runs_done - start)) s, figures and plots $((end - runs_done)) s"
echo "results in $OUT/ (summary.json and history.csv per run, figures/, index.html, report.md)"
