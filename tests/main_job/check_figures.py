#!/usr/bin/env python3
"""Checks the figures the main job wrote into RESULTS (scripts/figures.py, scripts/report.py,
`ale_scene plot`):

  check_figures.py RESULTS

- every expected figure is there as a PNG, shown in index.html and report.md with its line;
- every figure's data file (figures/NAME.dat) holds the run's own numbers: each block that
  figures.json names as a run's data equals, value for value (exactly: both are the shortest
  decimal text of the same double), the rows of that run's history.csv (or sweep.csv) with the
  same abscissa; a block of a whole time series has every row of the run;
- each run directory has its sensor plots (RUN/plots/*.png).
Exit status 0 if all hold, 1 otherwise (the failures printed).
"""
import csv
import html
import json
import os
import sys

EXPECTED = ["helix_shapes", "helix_tip", "helix_torsion", "pendulum_z", "pendulum_energy", "deploy_tip",
            "deploy_period", "deploy_frames", "retract_tip", "retract_period", "retract_frames", "spinup_chordwise",
            "spinup_frames", "free_spin", "crane_guide_force", "study_pendulum"]
# Blocks of these figures hold a whole history (every row of the run), not a selection.
WHOLE = {"helix_tip", "helix_torsion", "pendulum_z", "pendulum_energy", "deploy_tip", "retract_tip",
         "spinup_chordwise", "free_spin", "crane_guide_force", "study_pendulum"}

out = sys.argv[1]
failures = []


def fail(msg):
    failures.append(msg)


def read_blocks(path):
    """The data blocks of a .dat file: lists of rows of floats (blocks separated by blank lines)."""
    blocks, cur = [], None
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line.startswith("# ["):
                cur = []
                blocks.append(cur)
            elif line and not line.startswith("#"):
                cur.append([float(x) for x in line.split()])
    return blocks


def read_table(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def is_png(path):
    with open(path, "rb") as f:
        return f.read(8) == b"\x89PNG\r\n\x1a\n"


with open(os.path.join(out, "figures", "figures.json")) as f:
    meta = json.load(f)
with open(os.path.join(out, "index.html")) as f:
    index = f.read()
with open(os.path.join(out, "report.md")) as f:
    report = f.read()
for n in meta.get("notes", []):
    if "failed" in n:
        fail(f"figures.py: {n}")
figs = {fg["name"]: fg for fg in meta["figures"]}
for name in EXPECTED:
    if name not in figs:
        fail(f"figure {name} missing (notes: {meta.get('notes')})")
for name, fg in figs.items():
    png = fg.get("png")
    if not png or not os.path.exists(os.path.join(out, png)) or not is_png(os.path.join(out, png)):
        fail(f"{name}: no PNG ({png})")
        continue
    if f"src='{png}'" not in index:
        fail(f"{name}: index.html does not show {png}")
    if html.escape(fg["proves"]) not in index:
        fail(f"{name}: index.html lacks its line '{fg['proves']}'")
    if f"]({png})" not in report or fg["proves"] not in report:
        fail(f"{name}: report.md lacks the image or its line")
    if not fg.get("reference"):
        fail(f"{name}: no reference named")
    if not fg.get("data"):
        fail(f"{name}: figures.json names no block of the run's own numbers")
    blocks = read_blocks(os.path.join(out, fg["dat"]))
    for src in fg.get("data", []):
        block = blocks[src["block"]]
        header, rows = read_table(os.path.join(out, src["run"], src["table"]))
        cols = src["columns"]
        where = f"{name}.dat block {src['block']} ({src['run']}/{src['table']})"
        if not block:
            fail(f"{where}: empty")
            continue
        try:
            idx = [header.index(c) if c is not None else None for c in cols]
        except ValueError as e:
            fail(f"{where}: {e}")
            continue
        key = next(i for i, c in enumerate(idx) if c is not None)  # the abscissa: the first run column
        by_key = {}
        for r in rows:
            by_key.setdefault(float(r[idx[key]]), r)
        if name in WHOLE and len(block) != len(rows):
            fail(f"{where}: {len(block)} rows, the run has {len(rows)}")
        bad = 0
        for b in block:
            r = by_key.get(b[key])
            if r is None:
                bad += 1
                continue
            for j, c in enumerate(idx):
                if c is not None and float(r[c]) != b[j]:
                    bad += 1
                    break
        if bad:
            fail(f"{where}: {bad} of {len(block)} rows differ from the run's numbers")
for d in sorted(os.listdir(out)):
    if os.path.isfile(os.path.join(out, d, "history.csv")):
        plots = os.path.join(out, d, "plots")
        if not os.path.isdir(plots) or not any(p.endswith(".png") for p in os.listdir(plots)):
            fail(f"{d}: no sensor plots in {d}/plots (ale_scene plot)")
for m in failures:
    print(f"check_figures: {m}")
print(f"check_figures: {len(figs)} figures, {len(failures)} failures")
sys.exit(1 if failures else 0)
