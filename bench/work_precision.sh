#!/usr/bin/env bash
# Work–precision and scaling study of the scenes (issue 7), driving ale_scene.
#   bash bench/work_precision.sh [BUILD_DIR] [OUT_DIR]      (defaults: build, docs/benchmarks)
#   QUICK=1 ...  smaller grids (a few minutes); HELIX_FULL=1 adds the paper's 1000-step helix.
# Writes OUT_DIR/work_precision.csv (one row per run), OUT_DIR/work_precision.md (tables) and
# OUT_DIR/wp_*.png (log–log, gnuplot pngcairo). Errors are against a reference named in every
# table: an analytic one where it exists, else a converged run at much finer settings. Times are
# the runs' wall_time_s (one run each, the machine is shared: compare ratios within a table).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${1:-$ROOT/build}"
OUT="${2:-$ROOT/docs/benchmarks}"
BIN="$BUILD/bin/ale_scene"
RUNS="${RUNS_DIR:-$(mktemp -d /tmp/ale_wp.XXXXXX)}"
[[ -x "$BIN" ]] || { echo "work_precision.sh: $BIN not found (build ale_scene first)" >&2; exit 1; }
mkdir -p "$OUT" "$RUNS"
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-passive}"  # idle OpenMP threads sleep (shared machine)
CSV="$OUT/work_precision.csv"
echo "study,scene,label,settings,status,wall_time_s,cpu_time_s,steps,newton_iterations,out" > "$CSV"

run() {  # run STUDY SCENE LABEL --set k=v ...
  local study="$1" scene="$2" label="$3"; shift 3
  local dir="$RUNS/${study}_${label}"
  "$BIN" run "$scene" "$@" --out "$dir" > /dev/null 2>&1 || true
  python3 - "$dir/summary.json" "$study" "$scene" "$label" "$*" "$dir" >> "$CSV" <<'EOF'
import json, sys
f, study, scene, label, settings, d = sys.argv[1:]
try:
    s = json.load(open(f))
    print(f'{study},{scene},{label},"{settings}",{s["status"]},{s["wall_time_s"]:.4f},{s.get("cpu_time_s", float("nan")):.4f},{s["steps"]},{s["newton_iterations"]},{d}')
except Exception as e:
    print(f'{study},{scene},{label},"{settings}",missing,nan,nan,0,0,{d}')
EOF
  echo "  $study $label: $(tail -1 "$CSV" | cut -d, -f5-9 | tr -d '"')" >&2
}

QUICK="${QUICK:-0}"
echo "work_precision.sh: $(date -u +%FT%TZ), source $(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null || echo ?), load $(cut -d' ' -f1-3 /proc/loadavg)" >&2

# 1. cantilever statics, tip deflection vs Timoshenko beam theory (analytic; small load).
for ne in 2 4 8 16 32; do
  for path in invariant quadrature; do
    run cantilever cantilever "${path}_e${ne}" --set elements=$ne --set elastic_path=$path --set load_steps=1
  done
done

# 2. pendulum (seed 4.2): tip at t = 1 s against a converged run (16 elements, dt = 1.25e-4).
run pendulum pendulum ref --set elements=16 --set dt=1.25e-4
for ne in 1 2 4 8; do
  for dt in 4e-3 2e-3 1e-3 5e-4; do
    run pendulum pendulum "e${ne}_dt${dt}" --set elements=$ne --set dt=$dt
  done
done
for q in 2 3 4 5; do run pendulum_quad pendulum "quad${q}" --set elements=8 --set elastic_path=quadrature --set quadrature=$q; done
run pendulum_quad pendulum invariant --set elements=8
for ls in blocklu sparselu klu umfpack auto; do run pendulum_solver pendulum "$ls" --set elements=8 --set linear_solver=$ls; done
for th in 1 2; do run pendulum_threads pendulum "threads${th}" --set elements=8 --set threads=$th; done

# 3. helix (seed 4.1): end torsion against the paper (0.2556 pi) and against the standard-tangent
#    run at the paper's 1000 load steps (statics: the load path does not change the end state).
#    Standard vs mixed-stress tangent; the standard one at fewer steps only with HELIX_FULL=1
#    (100 steps: ~3 min, most of it in cut increments).
run helix helix standard_steps1000 --set load_steps=1000 --set tangent=standard
if [[ "${HELIX_FULL:-0}" == 1 ]]; then run helix helix standard_steps100 --set load_steps=100 --set tangent=standard; fi
for st in 1000 200 100 50 25; do run helix helix "mixed_steps${st}" --set load_steps=$st --set tangent=mixed; done
run helix helix mixed_adaptive10 --set load_steps=10 --set adaptive=true --set tangent=mixed
for th in 1 2; do run helix_threads helix "threads${th}" --set load_steps=100 --set threads=$th; done

# 4. deploy (seed 4.3), first 2 s: tip deflection at t = 2 s against dt = 5e-4.
run deploy deploy ref --set t_end=2 --set dt=5e-4
for dt in 8e-3 4e-3 2e-3 1e-3; do run deploy deploy "dt${dt}" --set t_end=2 --set dt=$dt; done

# 5. scaling: dynamic cantilever (tip load suddenly applied), time per step vs elements. Each
#    setting runs 20 and 40 steps; the report divides the difference of the times by the 20 extra
#    steps, so set-up and output do not count.
for ne in 10 30 100 300 1000; do
  [[ "$QUICK" == 1 && $ne -gt 300 ]] && continue
  for ns in 20 40; do
    common=(--set mode=dynamic --set elements=$ne --set dt=1e-4 --set t_end=$(python3 -c "print($ns*1e-4)")
            --set output_every=1000)
    for ls in blocklu sparselu klu; do
      run scaling cantilever "${ls}_e${ne}_n${ns}" "${common[@]}" --set linear_solver=$ls
    done
    run scaling cantilever "blocklu-threads2_e${ne}_n${ns}" "${common[@]}" --set threads=2
  done
done

python3 "$ROOT/bench/work_precision_report.py" "$CSV" "$OUT"
echo "work_precision.sh: wrote $CSV, $OUT/work_precision.md and $OUT/wp_*.png" >&2
