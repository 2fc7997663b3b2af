#!/usr/bin/env bash
# Main job: installs what is missing, builds, and runs the flagship scenes of the paper:
#   helix    (seed example 4.1, 100 elements, 1000 load steps) -> results/helix/
#   pendulum (seed example 4.2, 1, 2, 4, 8 elements)           -> results/pendulum_<n>/
#   deploy, retract (seed example 4.3, boundary elements)       -> results/deploy/, results/retract/
#   deploy is rendered headless: results/deploy/frames/frame_%05d.png (25 per simulated second,
#   1280x720, von Mises), results/deploy/deploy.mp4 (if ffmpeg is installed), deploy.pvd + vtk/
#   spinup, hub_deploy, crane (Simbody bridge: rigid hubs, guides and payloads) -> results/<scene>/,
#   spinup rendered to results/spinup/frames (10 per simulated second)
# then writes results/report.md comparing them with the paper.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash "$ROOT/scripts/build.sh"
BIN="${BUILD_DIR:-build}/bin/ale_scene"
OUT="${RESULTS_DIR:-results}"
mkdir -p "$OUT"
echo "== helix (seed 4.1): 100 elements, 1000 load steps (about a minute)"
"$BIN" run helix --out "$OUT/helix"
for n in 1 2 4 8; do
  echo "== pendulum (seed 4.2): $n element(s)"
  "$BIN" run pendulum --set elements=$n --set output_every=10 --out "$OUT/pendulum_$n"
done
echo "== deploy (seed 4.3 case 1): 1.8 m -> 3.657 m at 0.1 m/s"
"$BIN" run deploy --render --vtk --fps 25 --size 1280x720 --field von_mises --out "$OUT/deploy"
echo "== retract (seed 4.3 case 2): 3 m -> 0.9 m at 0.1 m/s"
"$BIN" run retract --out "$OUT/retract"
echo "== spinup (Kane, Ryan & Banerjee 1987): cantilever on a hub spun up to 6 rad/s (Simbody bridge)"
"$BIN" run spinup --render --fps 10 --size 1280x720 --out "$OUT/spinup"
echo "== hub_deploy: beam deploying through a guide on a free spinning Simbody hub"
"$BIN" run hub_deploy --out "$OUT/hub_deploy"
echo "== crane: payload on a strip hoisted through a guide on a slewing boom"
"$BIN" run crane --out "$OUT/crane"
python3 "$ROOT/scripts/report.py" "$OUT" > "$OUT/report.md"
cat "$OUT/report.md"
echo "results in $OUT/ (summary.json and history.csv per run, report.md)"
