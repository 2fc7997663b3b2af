#!/usr/bin/env python3
"""Summarises the main job's runs (results/<run>/summary.json) as Markdown."""
import json
import os
import sys

out = sys.argv[1] if len(sys.argv) > 1 else "results"


def load(name):
    path = os.path.join(out, name, "summary.json")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return json.load(f)


print("# Main job report\n")
h = load("helix")
if h:
    r, fin = h.get("results", {}), h.get("final", {})
    print("## Helix (seed example 4.1)\n")
    print(f"- status: {h['status']}, wall time {h['wall_time_s']:.1f} s, {h['steps']} load steps, "
          f"{h['newton_iterations']} Newton iterations")
    if "final_torsion_over_pi" in r:
        print(f"- end-face torsion at lambda = 1: {r['final_torsion_over_pi']:.4f} pi "
              f"(paper: {r['paper_torsion_over_pi']} pi)")
    print(f"- tip centroid at lambda = 1: ({fin.get('tip_x', float('nan')):.4f}, "
          f"{fin.get('tip_y', float('nan')):.4f}, {fin.get('tip_z', float('nan')):.4f}) m\n")
print("## Flexible pendulum (seed example 4.2), undamped, rho_inf = 1\n")
print("| elements | status | wall time [s] | steps | Newton iterations | max energy drift [J] | max E_kin [J] | tip_z(t_end) [m] |")
print("|---|---|---|---|---|---|---|---|")
for n in (1, 2, 4, 8):
    p = load(f"pendulum_{n}")
    if not p:
        continue
    r, fin = p.get("results", {}), p.get("final", {})
    print(f"| {n} | {p['status']} | {p['wall_time_s']:.2f} | {p['steps']} | {p['newton_iterations']} | "
          f"{r.get('energy_drift_max', float('nan')):.3g} | {r.get('kinetic_energy_max', float('nan')):.3g} | "
          f"{fin.get('tip_z', float('nan')):.5f} |")

print("\n## Axially moving beam (seed example 4.3)\n")
print("| run | status | wall time [s] | steps | final length [m] | elements | events (t: kind -> elements) | tip_transverse(t_end) [m] |")
print("|---|---|---|---|---|---|---|---|")
for name in ("deploy", "retract"):
    d = load(name)
    if not d:
        continue
    fin = d.get("final", {})
    ev = ", ".join(f"{e['t']:.2f}: {e['kind']} -> {e['n_elements']}" for e in d.get("events", []))
    print(f"| {name} | {d['status']} | {d['wall_time_s']:.1f} | {d['steps']} | {fin.get('length', float('nan')):.3f} | "
          f"{int(fin.get('n_elements', 0))} | {ev} | {fin.get('tip_transverse', float('nan')):.5f} |")

print("\n## Simbody bridge (rigid hubs, guides and payloads)\n")
print("| run | status | wall time [s] | steps | Newton iterations | key results |")
print("|---|---|---|---|---|---|")
for name, keys in (("spinup", ("tip_chordwise_min", "tip_chordwise_max", "max_coupling_error_m")),
                   ("hub_deploy", ("max_Lz_drift_rel", "max_remesh_energy_jump_J", "max_mass_error_kg")),
                   ("crane", ("max_remesh_energy_jump_J", "max_coupling_error_m"))):
    d = load(name)
    if not d:
        continue
    r = d.get("results", {})
    kv = ", ".join(f"{k} = {r[k]:.4g}" for k in keys if k in r)
    print(f"| {name} | {d['status']} | {d['wall_time_s']:.1f} | {d['steps']} | {d['newton_iterations']} | {kv} |")

# The figures of scripts/figures.py (figures/figures.json): each with the line that says what it proves.
fig_json = os.path.join(out, "figures", "figures.json")
if os.path.exists(fig_json):
    with open(fig_json) as f:
        figs = json.load(f)
    print("\n## Figures\n")
    print("Every figure with its data (`figures/NAME.dat`) and gnuplot script (`figures/NAME.gp`); the same in "
          "[index.html](index.html), with the animations and each run's sensor plots (`<run>/plots/`).\n")
    for fg in figs.get("figures", []):
        print(f"### {fg['title']}\n")
        if fg.get("png"):
            print(f"![{fg['title']}]({fg['png']})\n")
        print(f"{fg['proves']}\n")
        print(f"*Reference:* {fg['reference']}. *Run:* {fg['caption']}.\n")
    for n in figs.get("notes", []):
        print(f"- note: {n}")
