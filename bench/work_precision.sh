#!/usr/bin/env bash
# Work–precision and scaling study of the scenes (issue 7), driving ale_scene.
#   bash bench/work_precision.sh [BUILD_DIR] [OUT_DIR]      (defaults: build, docs/benchmarks)
#   QUICK=1 ...  smaller grids (a few minutes); HELIX_FULL=1 adds the standard-tangent helix at
#                100 load steps (~3 min).
#   ONLY="pendulum scaling" ...  run only these studies (cantilever pendulum helix deploy
#                deploy_locking spinup scaling) and append their rows to an existing OUT_DIR/work_precision.csv.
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
ONLY="${ONLY:-}"
if [[ -z "$ONLY" || ! -s "$CSV" ]]; then
  echo "study,scene,label,settings,status,wall_time_s,cpu_time_s,steps,newton_iterations,out" > "$CSV"
fi
want() { [[ -z "$ONLY" || " $ONLY " == *" $1 "* ]]; }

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
# The machine the times are from: processor, the build's instruction set, measured FMA peak.
{
  model="$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//' || true)"
  isa="AVX2 + FMA"; grep -qw avx512f /proc/cpuinfo && isa="AVX-512"
  arch="$(grep -m1 '^ALE_ARCH:' "$BUILD/CMakeCache.txt" 2>/dev/null | cut -d= -f2 || true)"
  peak="not measured (build/bin/bench_peak missing)"
  if [[ -x "$BUILD/bin/bench_peak" ]]; then
    peak="$("$BUILD/bin/bench_peak" 2>/dev/null | grep -o 'FLOP/s=[0-9.]*G/s [A-Z0-9-]*' | sed 's/FLOP\/s=//' | tr '\n' ';' | sed 's/;$//; s/;/, /g' || true)"
  fi
  echo "$model, $(nproc) vCPUs; processor has $isa; build ALE_ARCH=${arch:-?}; one-core FMA peak (bench_peak, start of the run): ${peak:-?}; $(date -u +%F)."
} > "$OUT/work_precision_machine.txt"
echo "work_precision.sh: $(date -u +%FT%TZ), source $(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null || echo ?), load $(cut -d' ' -f1-3 /proc/loadavg)" >&2

# 1. cantilever statics, tip deflection vs Timoshenko beam theory (analytic; small load).
if want cantilever; then
for ne in 2 4 8 16 32; do
  for path in invariant quadrature; do
    run cantilever cantilever "${path}_e${ne}" --set elements=$ne --set elastic_path=$path --set load_steps=1
  done
done
fi

# 2. pendulum (seed 4.2): tip at t = 1 s against a converged run (16 elements, dt = 1.25e-4).
if want pendulum; then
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
#    Newton: full (reuse_tangent = 1) vs modified Newton keeping the factorisation for k solves,
#    across steps; 8 elements and 1 element (the two sizes of Chrono's published figures).
for r in 1 2 3 5 8 10 20; do run pendulum_newton pendulum "e8_reuse${r}" --set elements=8 --set reuse_tangent=$r; done
for r in 1 5 20; do run pendulum_newton pendulum "e1_reuse${r}" --set elements=1 --set reuse_tangent=$r; done
#    looser Newton tolerances: a kept matrix's first increment ends most steps (one solve per step)
run pendulum_newton pendulum "e8_reuse20_tol1e-6" --set elements=8 --set residual_tol=1e-6 --set increment_tol=3e-5
#    numerical dissipation rho_inf (1: none).
for rho in 1 0.9 0.8 0.6 0.3; do run pendulum_rho pendulum "rho${rho}" --set elements=8 --set rho_inf=$rho; done
#    history rows (sensors: tip, energies) every step, every 10th, every 100th.
for oe in 1 10 100; do run pendulum_output pendulum "output_every${oe}" --set elements=8 --set output_every=$oe; done
fi

# 3. helix (seed 4.1): end torsion against the paper (0.2556 pi) and against the standard-tangent
#    run at the paper's 1000 load steps (statics: the load path does not change the end state).
#    Standard vs mixed-stress tangent; the standard one at fewer steps only with HELIX_FULL=1
#    (100 steps: ~3 min, most of it in cut increments).
if want helix; then
run helix helix standard_steps1000 --set load_steps=1000 --set tangent=standard
if [[ "${HELIX_FULL:-0}" == 1 ]]; then run helix helix standard_steps100 --set load_steps=100 --set tangent=standard; fi
for st in 1000 200 100 50 25; do run helix helix "mixed_steps${st}" --set load_steps=$st --set tangent=mixed; done
run helix helix mixed_adaptive10 --set load_steps=10 --set adaptive=true --set tangent=mixed
for th in 1 2; do run helix_threads helix "threads${th}" --set load_steps=100 --set threads=$th; done
#    discretisation at the fast settings (mixed tangent, 100 load steps): elements, and the
#    elastic path (quadrature 3-5 points against the exact invariant path).
for ne in 25 50; do run helix_grid helix "e${ne}_invariant" --set elements=$ne --set load_steps=100; done
for q in 3 4 5; do run helix_grid helix "e100_quad${q}" --set elastic_path=quadrature --set quadrature=$q --set load_steps=100; done
fi

# 4. deploy (seed 4.3), first 2 s: tip deflection at t = 2 s against dt = 5e-4.
if want deploy; then
run deploy deploy ref --set t_end=2 --set dt=5e-4
for dt in 8e-3 4e-3 2e-3 1e-3; do run deploy deploy "dt${dt}" --set t_end=2 --set dt=$dt; done
for r in 1 5; do run deploy_newton deploy "reuse${r}" --set t_end=2 --set dt=4e-3 --set reuse_tangent=$r; done
#    mesh: nominal element length (elements = L_start / nominal, L_max = 1.5 nominal, L_min =
#    nominal / 2) and L_max alone, t = 0 ... 6 s (one or more splits), against a 12-element run
#    (nominal 0.15 m) at dt = 1e-3; the grid runs at dt = 2e-3 (its 12-element row: the dt part).
run deploy_mesh deploy ref --set t_end=6 --set dt=1e-3 --set elements=12 --set nominal=0.15 --set L_max=0.225 --set L_min=0.075
for cfg in "2 0.9 1.35 0.45" "3 0.6 0.9 0.3" "4 0.45 0.675 0.225" "6 0.3 0.45 0.15" "12 0.15 0.225 0.075"; do
  read -r ne nom lmax lmin <<< "$cfg"
  run deploy_mesh deploy "nominal${nom}_Lmax${lmax}" --set t_end=6 --set dt=2e-3 --set elements=$ne --set nominal=$nom --set L_max=$lmax --set L_min=$lmin
done
run deploy_mesh deploy "nominal0.6_Lmax1.2" --set t_end=6 --set dt=2e-3 --set L_max=1.2
#    frames: none asked (no rendering work at all) against 25 frames/s at 640x360.
run deploy_render deploy none --set t_end=2
run deploy_render deploy render25fps --set t_end=2 --render --fps 25 --size 640x360
fi

# 4a. deploy at nu = 0.3 (the seed's strip), the whole run: locking remedy x mesh. Error: the
#     vibration period of every cycle against 2 pi / omega_1(L) of the current length (analytic,
#     bench/deploy_periods.py); CPU time of the run.
if want deploy_locking; then
#     DEPLOY_LOCKING_MESHES="2 6" ... runs only these meshes (elements at t = 0).
for cfg in "2 0.9 1.35 0.45" "3 0.6 0.9 0.3" "4 0.45 0.675 0.225" "6 0.3 0.45 0.15" "12 0.15 0.225 0.075"; do
  read -r ne nom lmax lmin <<< "$cfg"
  [[ "$QUICK" == 1 && $ne -gt 6 ]] && continue
  [[ -n "${DEPLOY_LOCKING_MESHES:-}" && " $DEPLOY_LOCKING_MESHES " != *" $ne "* ]] && continue
  for lk in none decoupled; do
    run deploy_locking deploy "${lk}_e${ne}" --set elements=$ne --set nominal=$nom --set L_max=$lmax --set L_min=$lmin --set locking=$lk
  done
done
fi

# 4b. spinup (Simbody bridge; Kane, Ryan & Banerjee 1987): tip chordwise deflection, its minimum
#     over the run and at t = 20 s, against a 20-element run at dt = 2.5e-3.
if want spinup; then
run spinup spinup ref --set elements=20 --set dt=2.5e-3
for ne in 5 10 20; do
  [[ "$QUICK" == 1 && $ne -gt 10 ]] && continue
  for dt in 0.02 0.01 0.005; do run spinup spinup "e${ne}_dt${dt}" --set elements=$ne --set dt=$dt; done
done
for r in 1 5; do run spinup_newton spinup "reuse${r}" --set reuse_tangent=$r; done
fi

# 5. scaling: dynamic cantilever (tip load suddenly applied), time per step vs elements. Each
#    setting runs 20 and 40 steps; the report divides the difference of the times by the 20 extra
#    steps, so set-up and output do not count.
for ne in 10 30 100 300 1000; do
  want scaling || break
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
