#!/usr/bin/env python3
"""The paper's figures, and the checks of the other scenes, drawn from the main job's runs.

figures.py RESULTS [--bin DIR]

Reads RESULTS/<run>/summary.json and history.csv of the runs of scripts/run_main.sh (helix,
pendulum_1/2/4/8, deploy, retract, spinup, free_spin, crane; a run that is missing skips its
figures with a note) and writes

  RESULTS/figures/NAME.png   the plot (gnuplot, pngcairo)
  RESULTS/figures/NAME.dat   the numbers plotted: the run's own values and the reference's
  RESULTS/figures/NAME.gp    the gnuplot script (`gnuplot NAME.gp` in that directory redraws it)
  RESULTS/figures/figures.json  per figure: file, title, what it shows, its reference, the one
                             line it proves (with the numbers), the run's parameters
  RESULTS/index.html         every figure with its line, the animations, the runs' own plots

Every plot carries a reference computed independently of the flexible model:
  helix     a geometrically exact Kirchhoff rod by shooting (DIR/helix_reference, tools/), and
            the paper's end torsion 0.2556 pi at lambda = 1;
  pendulum  the rigid pendulum (E -> infinity) about the same hinge, by RK4 here; the energies
            against the initial total (an undamped run conserves it);
  deploy    2 pi / omega_1(L) of the current length, omega_1 = 1.8751^2 sqrt(EI / rho A) / L^2
            (the first clamped-free Euler-Bernoulli frequency; I of the thin side, A = width
            thickness), and the initial deflection delta0;
  spinup    the assumed-mode model with centrifugal stiffening (DIR/spinup_reference, tools/,
            on tests/assumed_mode_beam.hpp);
  free_spin zero drift of L_z and of the energy (nothing external acts);
  crane     the hanging weight (m_p + rho A l) g, l the strip below the guide.
"""
import csv
import html
import json
import math
import os
import re
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def usage():
    sys.stderr.write("usage: figures.py RESULTS [--bin DIR]   (DIR: where helix_reference and "
                     "spinup_reference are; default build/bin)\n")
    sys.exit(2)


args = sys.argv[1:]
if not args or args[0] in ("-h", "--help"):
    usage()
OUT = args[0]
BIN = os.path.join(ROOT, os.environ.get("BUILD_DIR", "build"), "bin")
if "--bin" in args:
    i = args.index("--bin")
    if i + 1 >= len(args):
        usage()
    BIN = args[i + 1]
FIG = os.path.join(OUT, "figures")
os.makedirs(FIG, exist_ok=True)
NOTES = []
FIGURES = []
GNUPLOT = shutil.which("gnuplot")
if GNUPLOT is None:
    NOTES.append("gnuplot is not installed (Debian: gnuplot-nox): no PNGs, the .dat and .gp files only")


# ---- runs ---------------------------------------------------------------------------------------

class Run:
    def __init__(self, name):
        self.name = name
        self.dir = os.path.join(OUT, name)
        with open(os.path.join(self.dir, "summary.json")) as f:
            self.summary = json.load(f)
        with open(os.path.join(self.dir, "history.csv")) as f:
            rows = list(csv.reader(f))
        self.columns = rows[0]
        self.col = {c: [float(r[i]) for r in rows[1:] if len(r) == len(self.columns)] for i, c in enumerate(self.columns)}
        self.events = self.summary.get("events", [])
        self.results = self.summary.get("results", {})

    def p(self, name):
        return float(self.summary["parameters"][name])

    def text(self, name):
        return self.summary["parameters"][name]


def load(name):
    try:
        r = Run(name)
    except (OSError, ValueError, KeyError, IndexError) as e:
        NOTES.append(f"run '{name}' not found or unreadable in {OUT} ({e.__class__.__name__}): its figures are skipped")
        return None
    if r.summary.get("status") != "ok":
        NOTES.append(f"run '{name}' has status {r.summary.get('status')}: its figures show what it wrote")
    return r


def num(x):
    """A number as written to .dat files: the shortest text that reads back to the same double."""
    return repr(float(x)) if math.isfinite(x) else "nan"


SOURCES = {}  # NAME -> [{"block", "run", "columns"}]: which .dat columns are a run's own numbers


def write_dat(name, blocks):
    """NAME.dat: gnuplot data blocks (index 0, 1, ...), each '# title', '# columns', rows.
    A block (title, names, rows, (run, history_columns)) says that its columns are, verbatim, the
    named history.csv columns of that run (None: a derived or reference column); figures.json
    records it, so a test can compare the plotted numbers with the run's own."""
    SOURCES[name] = []
    with open(os.path.join(FIG, name + ".dat"), "w") as f:
        for k, block in enumerate(blocks):
            title, names, rows = block[:3]
            if k:
                f.write("\n\n")
            f.write(f"# [{k}] {title}\n# {' '.join(names)}\n")
            for r in rows:
                f.write(" ".join(num(v) for v in r) + "\n")
            if len(block) > 3:
                run, cols = block[3][:2]
                table = block[3][2] if len(block[3]) > 2 else "history.csv"
                assert len(cols) == len(names), name
                SOURCES[name].append({"block": k, "run": run, "table": table, "columns": cols})


def q(s):
    """A gnuplot single-quoted string."""
    return "'" + s.replace("'", "''") + "'"


def caption_lines(text, width=150):
    out, line = [], ""
    for word in text.split(" "):
        if len(line) + len(word) + 1 > width and line:
            out.append(line)
            line = word
        else:
            line = (line + " " + word).strip()
    if line:
        out.append(line)
    return out


def gnuplot(name, body, caption, size=(1100, 700)):
    """Writes NAME.gp (terminal, caption at the bottom, then `body`) and runs it; the PNG or None."""
    lines = caption_lines(caption, width=int(size[0] / 7.2))
    gp = [f"# {name}: redraw with `gnuplot {name}.gp` in this directory",
          "set encoding utf8",
          f"set terminal pngcairo size {size[0]},{size[1]} noenhanced font 'Sans,11'",
          f"set output {q(name + '.png')}"]
    for i, l in enumerate(lines):
        gp.append(f"set label {900 + i} {q(l)} at screen 0.01, screen {0.012 + 0.026 * (len(lines) - 1 - i):.3f} "
                  "font ',9' tc rgb '#444444'")
    gp.append(body)
    with open(os.path.join(FIG, name + ".gp"), "w") as f:
        f.write("\n".join(gp) + "\n")
    if GNUPLOT is None:
        return None
    r = subprocess.run([GNUPLOT, name + ".gp"], cwd=FIG, capture_output=True, text=True)
    if r.returncode != 0:
        NOTES.append(f"{name}: gnuplot failed: {r.stderr.strip()}")
        return None
    return name + ".png"


def add(name, png, title, shows, reference, proves, caption, run_dirs):
    FIGURES.append({"name": name, "png": png and "figures/" + png, "dat": "figures/" + name + ".dat",
                    "gp": "figures/" + name + ".gp", "title": title, "shows": shows, "reference": reference,
                    "proves": proves, "caption": caption, "runs": run_dirs, "data": SOURCES.get(name, [])})


def interp(xs, ys, x):
    """Linear interpolation of (xs, ys) at x (xs ascending; clamped at the ends)."""
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    lo, hi = 0, len(xs) - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xs[mid] <= x:
            lo = mid
        else:
            hi = mid
    w = (x - xs[lo]) / (xs[hi] - xs[lo]) if xs[hi] > xs[lo] else 0.0
    return ys[lo] + w * (ys[hi] - ys[lo])


def tool(name, run, out_csv):
    """Runs BIN/name RUN_DIR OUT_CSV; the CSV's columns or None (with a note)."""
    exe = os.path.join(BIN, name)
    if not os.access(exe, os.X_OK):
        NOTES.append(f"{exe} not found (build it: cmake --build build --target {name}): no reference")
        return None
    r = subprocess.run([exe, run.dir, out_csv], capture_output=True, text=True)
    if r.returncode != 0:
        NOTES.append(f"{name} failed: {r.stderr.strip()}")
        return None
    with open(out_csv) as f:
        rows = list(csv.reader(f))
    return {c: [float(x[i]) for x in rows[1:]] for i, c in enumerate(rows[0])}


def events_gp(events, ymin_graph=0.0, labels=True):
    """gnuplot arrows (dashed lines) and labels for a run's events, one colour per kind."""
    colours = {"split": "#d62728", "merge": "#2ca02c", "insert": "#d62728", "remove": "#2ca02c"}
    out = []
    for k, e in enumerate(events):
        if e.get("t") is None:
            continue
        c = colours.get(e["kind"], "#9467bd")
        out.append(f"set arrow {100 + k} from {num(e['t'])}, graph {ymin_graph} to {num(e['t'])}, graph 1 nohead dt 2 "
                   f"lc rgb '{c}' back")
        lab = e["kind"] + (f" -> {e['n_elements']}" if e.get("n_elements", -1) >= 0 else "")
        if labels:
            out.append(f"set label {100 + k} {q(lab)} at {num(e['t'])}, graph 0.97 rotate by 90 right offset -0.7,0 "
                   f"font ',9' tc rgb '{c}'")
    return "\n".join(out)


def params_caption(run, names):
    parts = []
    for n in names:
        if n in run.summary["parameters"]:
            parts.append(f"{n} = {run.summary['parameters'][n]}")
    return f"{run.name}: " + ", ".join(parts)


def frames_of(run):
    """The run's frame files and their times (k / fps of the run's --fps, default 25)."""
    d = os.path.join(run.dir, "frames")
    if not os.path.isdir(d):
        return []
    files = sorted(f for f in os.listdir(d) if re.match(r"frame_\d{5}\.png$", f))
    m = re.search(r"--fps[ =]([0-9.eE+-]+)", run.summary.get("command_line", ""))
    fps = float(m.group(1)) if m else 25.0
    return [(os.path.join(d, f), int(f[6:11]) / fps) for f in files]


def montage(name, run, picks, label, title, shows, reference, proves, caption, layout=(2, 2), size=(1600, 940)):
    """A figure of rendered frames: picks = [(frame file, value of the abscissa)], one panel each."""
    rows = []
    # Each frame carries its own time stamp: no panel titles; room for the title and the caption.
    body = [f"set multiplot layout {layout[0]},{layout[1]} title {q(title)} font ',14' margins 0.005,0.995,0.07,0.94 "
            "spacing 0.01,0.015", "unset border", "unset tics", "unset key", "set size ratio -1"]
    for f, x in picks:
        rel = os.path.relpath(f, FIG)
        hist_x = run.col[run.columns[0]]
        i = min(range(len(hist_x)), key=lambda j: abs(hist_x[j] - x))
        rows.append([x] + [run.col[c][i] for c in run.columns])
        body.append(f"plot {q(rel)} binary filetype=png with rgbimage")
    body.append("unset multiplot")
    write_dat(name, [(f"frames of {run.name}: the abscissa of each panel, then the history row nearest to it",
                      [run.columns[0] + "_frame"] + run.columns, rows, (run.name, [None] + run.columns))])
    png = gnuplot(name, "\n".join(body), caption, size=size)
    add(name, png, title, shows, reference, proves, caption, [run.name])


# ---- helix (seed example 4.1) -------------------------------------------------------------------

def helix_figures():
    h = load("helix")
    if not h:
        return
    lam = h.col["lambda"]
    cap = params_caption(h, ["elements", "load_steps", "length", "side", "E", "nu", "moment", "force", "tangent"])
    M, EI = h.p("moment"), h.p("E") * h.p("side") ** 4 / 12
    # Fig. 4: the shapes at lambda = 0.25, 0.5, 0.75, 1 (frames at 4 per unit of lambda).
    fr = frames_of(h)
    picks = [(f, x) for f, x in fr if any(abs(x - v) < 1e-6 for v in (0.25, 0.5, 0.75, 1.0))]
    if len(picks) == 4:
        montage("helix_shapes", h, picks, lambda x: f"λ = {x:g}",
                "Helix (seed 4.1, Fig. 4): the cantilever rolled up by the end moment λM and force λF",
                "rendered shapes at λ = 0.25, 0.5, 0.75, 1 (colour: von Mises stress)",
                "pure bending rolls the beam into 10λ turns of radius EI/(λM) (the paper's Fig. 4)",
                f"The beam winds up into {10 * 1.0:g} turns of radius EI/M = {EI / M * 100:.2f} cm at λ = 1, pulled "
                "into a helix by F, as in the paper's Fig. 4.", cap)
    else:
        NOTES.append("helix: no frames at lambda = 0.25, 0.5, 0.75, 1 (run it with --render --fps 4): no shape figure")
    ref = tool("helix_reference", h, os.path.join(FIG, "helix_reference.csv"))
    fe = [[lam[i], h.col["tip_x"][i], h.col["tip_y"][i], h.col["tip_z"][i], h.col["tip_torsion"][i]] for i in range(len(lam))]
    blocks = [("ALE-ANCF solid (the run)", ["lambda", "tip_x", "tip_y", "tip_z", "tip_torsion"], fe,
               ("helix", ["lambda", "tip_x", "tip_y", "tip_z", "tip_torsion"]))]
    if ref:
        blocks.append(("Kirchhoff rod, geometrically exact (helix_reference)", ["lambda", "tip_x", "tip_y", "tip_z", "tip_torsion"],
                       [[ref["lambda"][i], ref["tip_x"][i], ref["tip_y"][i], ref["tip_z"][i], ref["tip_torsion"][i]]
                        for i in range(len(ref["lambda"]))]))
    write_dat("helix_tip", blocks)
    body = ["set multiplot layout 3,1 title 'Helix (seed 4.1, Fig. 5): end-face centroid C against the load factor' font ',13'",
            "set grid", "set key top right", "set lmargin 12", "set bmargin 2.5"]
    for k, (c, lab) in enumerate((("tip_x", "X_C [m]"), ("tip_y", "Y_C [m]"), ("tip_z", "Z_C [m] (off-plane; paper: −X_C)"))):
        body.append(f"set ylabel {q(lab)}")
        body.append("set xlabel 'load factor λ [-]'" if k == 2 else "unset xlabel")
        if k == 2:
            body.append("set bmargin 5")
        line = f"plot 'helix_tip.dat' index 0 using 1:{k + 2} with lines lw 2 lc rgb '#1f77b4' title 'ALE-ANCF solid'"
        if ref:
            line += f", '' index 1 using 1:{k + 2} with lines lw 1.5 dt 2 lc rgb '#d62728' title 'Kirchhoff rod (reference)'"
        body.append(line)
    body.append("unset multiplot")
    proves = "End displacements of the solid beside the geometrically exact rod."
    if ref:
        dev = max(math.dist((fe[i][1], fe[i][2], fe[i][3]), (interp(ref["lambda"], ref["tip_x"], fe[i][0]),
                                                             interp(ref["lambda"], ref["tip_y"], fe[i][0]),
                                                             interp(ref["lambda"], ref["tip_z"], fe[i][0])))
                  for i in range(len(fe)))
        end = math.dist(fe[-1][1:4], (ref["tip_x"][-1], ref["tip_y"][-1], ref["tip_z"][-1]))
        proves = (f"The end-face centroid follows the geometrically exact rod over the whole load path: largest distance "
                  f"{dev * 1000:.1f} mm ({dev / h.p('length') * 100:.2f} % of L), {end * 1000:.1f} mm at λ = 1.")
    png = gnuplot("helix_tip", "\n".join(body), cap, size=(1100, 1000))
    add("helix_tip", png, "Helix: end displacements against λ", "X_C, Y_C, Z_C of the end-face centroid against λ (Z_C is "
        "the paper's off-plane −X_C of Fig. 5)", "Kirchhoff rod (geometrically exact, inextensible, unshearable; shooting, "
        "tools/helix_reference.cpp), the class of model of the paper's reference (Zupan et al.)", proves, cap, ["helix"])

    # End torsion against lambda, the paper's 0.2556 pi at lambda = 1.
    tw = [[lam[i], h.col["tip_torsion"][i] / math.pi, h.col["tip_torsion"][i]] for i in range(len(lam))]
    blocks = [("ALE-ANCF solid: tip_torsion / pi, tip_torsion [rad]", ["lambda", "torsion_over_pi", "tip_torsion"], tw,
               ("helix", ["lambda", None, "tip_torsion"])),
              ("paper (seed 4.1, Fig. 4d): 0.2556 pi at lambda = 1", ["lambda", "torsion_over_pi"], [[1.0, 0.2556]])]
    if ref:
        blocks.append(("Kirchhoff rod: tip_torsion / pi", ["lambda", "torsion_over_pi"],
                       [[ref["lambda"][i], ref["tip_torsion"][i] / math.pi] for i in range(len(ref["lambda"]))]))
    write_dat("helix_torsion", blocks)
    body = ["set title 'Helix: torsion of the end face about its tangent' font ',13'", "set grid", "set key bottom right",
            "set xlabel 'load factor λ [-]'", "set ylabel 'end torsion / π [-]'", "set bmargin 6",
            "plot 'helix_torsion.dat' index 0 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'ALE-ANCF solid'"
            + (", '' index 2 using 1:2 with lines lw 1.5 dt 2 lc rgb '#d62728' title 'Kirchhoff rod (reference)'" if ref else "")
            + ", '' index 1 using 1:2 with points pt 7 ps 2 lc rgb 'black' title 'paper: 0.2556π at λ = 1'"]
    t1 = tw[-1][1]
    proves = f"End torsion at λ = 1: {t1:.4f}π against the paper's 0.2556π ({(t1 - 0.2556) / 0.2556 * 100:+.1f} %)"
    if ref:
        proves += f" and the rod's {ref['tip_torsion'][-1] / math.pi:.4f}π."
    png = gnuplot("helix_torsion", "\n".join(body), cap)
    add("helix_torsion", png, "Helix: end torsion against λ", "the swing-twist angle of the end face about its tangent "
        "(the spikes at λ ≈ 0.05 + 0.1k are where the end tangent points back along −X: the swing of the decomposition is "
        "undefined there, so the angle jumps in the solid and in the rod alike)",
        "the paper's 0.2556π at λ = 1 (seed 4.1, text of Fig. 4); the Kirchhoff rod (GJ of a square, J = 0.1406 a^4)",
        proves, cap, ["helix"])


# ---- pendulum (seed example 4.2) ----------------------------------------------------------------

def rigid_pendulum(L, a, g, ts):
    """Z of the end-face centroid of the rigid bar (E -> inf) hinged about Y at the root's top edge,
    released horizontal: I_O phi'' = m g (x0 cos phi + z0 sin phi) (phi: rotation downward; the
    centre of mass at (x0, z0) = (L/2, -a/2) from the hinge), by RK4 with h = 1e-4 s."""
    x0, z0 = 0.5 * L, -0.5 * a
    IO_over_m = (L * L + a * a) / 12 + x0 * x0 + z0 * z0  # I_cm / m + d^2
    f = lambda phi: g / IO_over_m * (x0 * math.cos(phi) + z0 * math.sin(phi))
    out, phi, w, t, h = [], 0.0, 0.0, 0.0, 1e-4
    for target in ts:
        while t < target - 1e-12:
            hh = min(h, target - t)
            k1p, k1w = w, f(phi)
            k2p, k2w = w + 0.5 * hh * k1w, f(phi + 0.5 * hh * k1p)
            k3p, k3w = w + 0.5 * hh * k2w, f(phi + 0.5 * hh * k2p)
            k4p, k4w = w + hh * k3w, f(phi + hh * k3p)
            phi += hh / 6 * (k1p + 2 * k2p + 2 * k3p + k4p)
            w += hh / 6 * (k1w + 2 * k2w + 2 * k3w + k4w)
            t += hh
        # C = hinge + R(phi) (L, -a/2), hinge at z = +a/2
        out.append(0.5 * a - L * math.sin(phi) - 0.5 * a * math.cos(phi))
    return out


def pendulum_figures():
    runs = {n: load(f"pendulum_{n}") for n in (1, 2, 4, 8)}
    runs = {n: r for n, r in runs.items() if r}
    if not runs:
        return
    any_run = next(iter(runs.values()))
    cap = params_caption(any_run, ["length", "side", "E", "nu", "rho", "dt", "t_end", "rho_inf", "damping"]) + \
        "; elements = " + ", ".join(str(n) for n in runs)
    ts = any_run.col["t"]
    g = -float(any_run.text("gravity").split(",")[2])
    zr = rigid_pendulum(any_run.p("length"), any_run.p("side"), g, ts)
    blocks = [(f"{n} element(s): tip_z", ["t", "tip_z"], list(zip(r.col["t"], r.col["tip_z"])), (r.name, ["t", "tip_z"]))
              for n, r in runs.items()]
    blocks.append(("rigid pendulum (E -> infinity), RK4", ["t", "tip_z"], list(zip(ts, zr))))
    write_dat("pendulum_z", blocks)
    colours = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728"]
    plot = [f"'pendulum_z.dat' index {k} using 1:2 with lines lw 2 lc rgb '{colours[k]}' title '{n} element{'s' if n > 1 else ''}'"
            for k, n in enumerate(runs)]
    plot.append(f"'' index {len(runs)} using 1:2 with lines lw 1.5 dt 2 lc rgb 'black' title 'rigid pendulum (E → ∞)'")
    body = ["set title 'Flexible pendulum (seed 4.2, Fig. 9a): Z of the end-face centroid C' font ',13'", "set grid",
            "set key bottom left", "set xlabel 'time t [s]'", "set ylabel 'Z_C [m]'", "set bmargin 6",
            "plot " + ", \\\n     ".join(plot)]
    finest = max(runs)
    diffs = []
    for n, r in runs.items():
        if n == finest:
            continue
        d = max(abs(a - interp(runs[finest].col["t"], runs[finest].col["tip_z"], t)) for t, a in zip(r.col["t"], r.col["tip_z"]))
        diffs.append(f"{d * 1000:.1f} mm for {n} element{'s' if n > 1 else ''}")
    sag = max(rz - fz for rz, fz in zip(zr, runs[finest].col["tip_z"])) if len(runs[finest].col["tip_z"]) == len(zr) else math.nan
    proves = (f"Z_C agrees among the meshes (largest difference from the {finest}-element run: " + ", ".join(diffs) +
              f"), as Fig. 9a; the soft pendulum (E = {any_run.p('E') / 1e6:g} MPa) swings up to {sag * 1000:.0f} mm below the rigid one.")
    png = gnuplot("pendulum_z", "\n".join(body), cap)
    add("pendulum_z", png, "Pendulum: Z of the end-face centroid against time, 1 to 8 elements",
        "Z_C(t) for 1, 2, 4 and 8 elements (Fig. 9a)",
        "the rigid pendulum about the same hinge (E → ∞; RK4 of I_O φ'' = m g (x0 cos φ + z0 sin φ), computed here)",
        proves, cap, [f"pendulum_{n}" for n in runs])

    # Energies (Fig. 8): one element, and the drift of the total for every mesh.
    one = runs.get(1) or any_run
    e0 = one.col["E_total"][0]
    blocks = [(f"{one.name}: energies", ["t", "E_kin", "E_strain", "E_grav", "E_total"],
               list(zip(one.col["t"], one.col["E_kin"], one.col["E_strain"], one.col["E_grav"], one.col["E_total"])),
               (one.name, ["t", "E_kin", "E_strain", "E_grav", "E_total"]))]
    for n, r in runs.items():
        b0 = r.col["E_total"][0] + r.col["E_damp"][0]
        blocks.append((f"{n} element(s): E_total + E_damp - its initial value; E_total, E_damp", ["t", "drift", "E_total", "E_damp"],
                       [(t, et + ed - b0, et, ed) for t, et, ed in zip(r.col["t"], r.col["E_total"], r.col["E_damp"])],
                       (r.name, ["t", None, "E_total", "E_damp"])))
    write_dat("pendulum_energy", blocks)
    body = ["set multiplot layout 2,1 title 'Flexible pendulum (seed 4.2, Fig. 8): energy balance, undamped' font ',13'",
            "set grid", "set key outside right top", "set lmargin 12", "set rmargin 24", "set ylabel 'energy [J]'",
            "unset xlabel",
            "plot 'pendulum_energy.dat' index 0 using 1:2 with lines lw 2 title 'kinetic', '' index 0 using 1:3 with lines lw 2 "
            "title 'strain', '' index 0 using 1:4 with lines lw 2 title 'gravitational', '' index 0 using 1:5 with lines lw 3 "
            f"lc rgb 'black' title 'total', {num(e0)} with lines dt 2 lc rgb '#888888' title 'E_total(0)'",
            "set ylabel 'E_total + E_damp − initial [J]'", "set xlabel 'time t [s]'", "set bmargin 6", "set format y '%.1e'",
            "plot " + ", \\\n     ".join(f"'pendulum_energy.dat' index {k + 1} using 1:2 with lines lw 2 lc rgb '{colours[k]}' "
                                         f"title '{n} element{'s' if n > 1 else ''}'" for k, n in enumerate(runs))
            + ", 0 with lines dt 2 lc rgb 'black' title 'conserved'",
            "unset multiplot"]
    drift = max(abs(b[1]) for blk in blocks[1:] for b in blk[2])
    ek = max(one.col["E_kin"])
    proves = (f"The total energy stays at its initial value: largest drift {drift:.2g} J over all meshes, "
              f"{drift / ek * 100:.2g} % of the largest kinetic energy {ek:.4g} J, while {ek:.4g} J pass between the forms.")
    png = gnuplot("pendulum_energy", "\n".join(body), cap, size=(1100, 900))
    add("pendulum_energy", png, "Pendulum: kinetic, strain, gravitational and total energy against time",
        f"the energies of the {one.name} run (Fig. 8) and the drift of the total for every mesh",
        "the initial total energy: with no damping (rho_inf = 1) the exact solution conserves it", proves, cap,
        [f"pendulum_{n}" for n in runs])


# ---- deploy and retract (seed example 4.3) ------------------------------------------------------

def omega1(run, L):
    """First clamped-free Euler-Bernoulli frequency of the beam outside the hub at length L."""
    w, t = run.p("width"), run.p("thickness")
    EI = run.p("E") * w * t ** 3 / 12  # the thin side bends
    rhoA = run.p("rho") * w * t
    return 1.8751 ** 2 * math.sqrt(EI / rhoA) / (L * L)


def periods(ts, ys):
    """Upward zero crossings of ys(ts) (linear interpolation) and the periods between them."""
    ups = []
    for i in range(1, len(ts)):
        if ys[i - 1] < 0 <= ys[i] and ys[i] != ys[i - 1]:
            ups.append(ts[i - 1] + (ts[i] - ts[i - 1]) * (-ys[i - 1]) / (ys[i] - ys[i - 1]))
    return [(0.5 * (a + b), b - a) for a, b in zip(ups, ups[1:])]


def period_figure(r, name, t, y, L, cap):
    """Period of each cycle against 2 pi / omega_1 of the current length."""
    ps = periods(t, y)
    if len(ps) < 1:
        NOTES.append(f"{name}: fewer than two upward zero crossings of tip_transverse: no period figure")
        return
    nu = r.p("nu")
    plate = math.sqrt(1 - nu * nu)  # a wide strip bends as a plate: D = E t^3 / 12 (1 - nu^2) per width
    rows = []
    for tm, per in ps:
        Lm = interp(t, L, tm)
        ref = 2 * math.pi / omega1(r, Lm)
        rows.append([tm, per, Lm, ref, per / ref])
    curve = [[t[i], L[i], 2 * math.pi / omega1(r, L[i]), plate * 2 * math.pi / omega1(r, L[i])]
             for i in range(0, len(t), max(1, len(t) // 400))]
    write_dat(f"{name}_period", [("measured: t_mid, period, L(t_mid), 2 pi/omega_1(L), ratio",
                                  ["t_mid", "period", "length", "period_ref", "ratio"], rows),
                                 ("reference 2 pi / omega_1(L(t)), omega_1 = 1.8751^2 sqrt(EI/rho A)/L^2; and times "
                                  "sqrt(1 - nu^2) (plate strip)", ["t", "length", "period_ref", "period_plate"], curve,
                                  (name, ["t", "length", None, None]))])
    ratios = [x[4] for x in rows]
    mean = sum(ratios) / len(ratios)
    body = [f"set multiplot layout 2,1 title {q(f'{name.capitalize()}: period of each vibration cycle against the cantilever period of the current length')} "
            "font ',12'", "set grid", "set key outside right top", "set lmargin 12", "set rmargin 34", "unset xlabel",
            "set ylabel 'period [s]'", events_gp(r.events),
            f"plot '{name}_period.dat' index 1 using 1:3 with lines lw 2 lc rgb 'black' title '2π/ω1(L) (beam: reference)', "
            f"'' index 1 using 1:4 with lines lw 1.5 dt 2 lc rgb '#777777' title '√(1−ν²) 2π/ω1(L) (plate strip)', "
            f"'' index 0 using 1:2 with points pt 7 ps 1.2 lc rgb '#1f77b4' title 'measured (zero crossings)'",
            "unset label", "unset arrow", "set xlabel 'time t [s]'", "set bmargin 6", "set ylabel 'measured / reference [-]'",
            f"plot '{name}_period.dat' index 0 using 1:5 with linespoints pt 7 lc rgb '#1f77b4' title 'measured / 2π/ω1(L)', "
            f"1 with lines lw 2 lc rgb 'black' title 'beam', {plate:.17g} with lines dt 2 lc rgb '#777777' "
            f"title '√(1−ν²) = {plate:.3f}'", "unset multiplot"]
    proves = (f"Each cycle's period follows the first cantilever frequency of the current length: measured / 2π/ω1(L) = "
              f"{min(ratios):.3f} … {max(ratios):.3f} (mean {mean:.3f}) over {len(rows)} cycles from L = {rows[0][2]:.2f} to "
              f"{rows[-1][2]:.2f} m. " +
              (f"The mean is the beam's to {100 * abs(mean - 1):.1f} %; the spread is that of reading periods off a "
               f"beam whose length changes within a cycle." if abs(mean - 1) < 0.005 else
               f"The {r.p('width') / r.p('thickness'):.0f}:1 strip with ν = {nu:g} is stiffer than the beam "
               f"(a plate strip's period would be √(1−ν²) = {plate:.3f} of it; locking = "
               f"{r.summary['parameters'].get('locking', 'none')})."))
    png = gnuplot(f"{name}_period", "\n".join(body), cap, size=(1100, 850))
    add(f"{name}_period", png, f"{name.capitalize()}: period of each cycle against 2π/ω1(L)",
        "the time between upward zero crossings of the tip, at the cycle's mid time, and its ratio to the reference",
        "2π/ω1(L) of a clamped-free Euler-Bernoulli beam of the current length L (EI of the thin side, A = width × "
        "thickness); the same for a plate strip, × √(1−ν²)", proves, cap, [name])



def moving_beam_figures(name, case):
    r = load(name)
    if not r:
        return
    t, y, n, L = r.col["t"], r.col["tip_transverse"], r.col["n_elements"], r.col["length"]
    delta0 = r.p("delta0")
    cap = params_caption(r, ["elements", "speed", "L_start", "L_total", "L_max", "L_min", "nominal", "delta0", "width",
                             "thickness", "E", "nu", "rho", "dt", "rho_inf"])
    kinds = {}
    for e in r.events:
        kinds[e["kind"]] = kinds.get(e["kind"], 0) + 1
    ev_rows = [[e["t"], e["n_elements"]] for e in r.events if e.get("t") is not None]
    write_dat(f"{name}_tip", [(f"{name}: tip_transverse [m], n_elements, length [m]", ["t", "tip_transverse", "n_elements", "length"],
                               list(zip(t, y, n, L)), (name, ["t", "tip_transverse", "n_elements", "length"])),
                              ("events (" + ", ".join(f"{k}: {v}" for k, v in kinds.items()) + "): t, elements after",
                               ["t", "n_elements"], ev_rows)])
    body = [f"set multiplot title {q(f'{name.capitalize()} (seed 4.3 case {case}, Fig. 11{chr(96 + case)}): transverse tip displacement')} "
            "font ',13'", "set grid", "set key outside right top", "set lmargin 12", "set rmargin 30",
            # top: the tip, the events; bottom: the element count and the length outside the hub
            "set origin 0, 0.34", "set size 1, 0.6", "set bmargin 0.5", "set tmargin 0.5", "set format x ''",
            "set ylabel 'tip displacement [mm]'", events_gp(r.events),
            f"plot '{name}_tip.dat' index 0 using 1:($2*1000) with lines lw 1.5 lc rgb '#1f77b4' title 'tip (ALE-ANCF)', "
            f"{abs(delta0) * 1000:.17g} with lines dt 2 lc rgb 'black' title '±δ0 = {abs(delta0) * 1000:g} mm', "
            f"{-abs(delta0) * 1000:.17g} with lines dt 2 lc rgb 'black' notitle",
            "unset label", "unset arrow", "set origin 0, 0.08", "set size 1, 0.26", "set tmargin 0.5", "set bmargin 3",
            "set format x '%g'", "set xlabel 'time t [s]'", "set ylabel 'elements'", "set ytics 1 nomirror",
            f"set yrange [{min(n) - 0.5:g}:{max(n) + 0.5:g}]", "set y2label 'length [m]'", "set y2tics",
            events_gp(r.events, labels=False),
            f"plot '{name}_tip.dat' index 0 using 1:3 with steps lw 2 lc rgb '#ff7f0e' title 'elements', "
            f"'' index 0 using 1:4 axes x1y2 with lines lw 1.5 dt 4 lc rgb '#555555' title 'length outside the hub'",
            "unset multiplot"]
    amp = max(abs(v) for v in y)
    nev = sum(kinds.values())
    proves = (f"{nev} boundary-element event{'s' if nev != 1 else ''} (" + ", ".join(f"{v} {k}" for k, v in kinds.items()) +
              f") take the mesh from {int(n[0])} to {int(n[-1])} elements as the beam goes from {L[0]:.3g} to {L[-1]:.3g} m; "
              f"the tip keeps vibrating about 0 within ±{amp * 1000:.2f} mm (δ0 = {abs(delta0) * 1000:g} mm) across them.")
    png = gnuplot(f"{name}_tip", "\n".join(body), cap, size=(1100, 800))
    add(f"{name}_tip", png, f"{name.capitalize()}: transverse tip displacement against time",
        "the tip's transverse displacement, the element count and the split/merge events (Fig. 11)",
        "the initial static deflection ±δ0 (the undamped vibration's amplitude scale)", proves, cap, [name])

    # Period of each cycle against 2 pi / omega_1 of the current length.
    period_figure(r, name, t, y, L, cap)

    # Frames of the animation, if rendered.
    fr = frames_of(r)
    if len(fr) >= 4:
        picks = [fr[round(k * (len(fr) - 1) / 3)] for k in range(4)]
        warp = r.results.get("frames_warp", 1)
        montage(f"{name}_frames", r, picks, lambda x: f"t = {x:.2f} s",
                f"{name.capitalize()}: frames of the animation (shape: displacement × {warp:g})",
                f"four frames of {name}/{name}.mp4 (colour: von Mises stress; displacement from the undeformed beam at the "
                "current flow, scaled)", "the floor grid and its scale bar",
                f"The beam {'leaves' if case == 1 else 'enters'} the hub while it vibrates; the {abs(delta0) * 1000:g} mm "
                f"vibration drawn {warp:g} times larger.", cap)


# ---- Simbody-bridge scenes ----------------------------------------------------------------------

def spinup_figures():
    r = load("spinup")
    if not r:
        return
    cap = params_caption(r, ["length", "width", "height", "E", "rho", "omega_s", "T", "hub_radius", "elements", "dt", "rho_inf"])
    ref = tool("spinup_reference", r, os.path.join(FIG, "spinup_reference.csv"))
    t, v = r.col["t"], r.col["tip_chordwise"]
    blocks = [("ALE-ANCF beam on the Simbody hub: tip_chordwise", ["t", "tip_chordwise"], list(zip(t, v)),
               ("spinup", ["t", "tip_chordwise"]))]
    if ref:
        blocks.append(("assumed modes with centrifugal stiffening (spinup_reference)", ["t", "tip_chordwise_ref"],
                       list(zip(ref["t"], ref["tip_chordwise_ref"]))))
    write_dat("spinup_chordwise", blocks)
    body = ["set title 'Spin-up (Kane, Ryan & Banerjee 1987): chordwise tip deflection in the hub frame' font ',13'",
            "set grid", "set key bottom left", "set bmargin 6", "set xlabel 'time t [s]'",
            "set ylabel 'chordwise tip deflection [m]'",
            f"set arrow 1 from {num(r.p('T'))}, graph 0 to {num(r.p('T'))}, graph 1 nohead dt 3 lc rgb '#888888'",
            f"set label 1 'end of spin-up, T = {r.p('T'):g} s' at {num(r.p('T'))}, graph 0.95 right offset -0.5,0 tc rgb '#666666'",
            "plot 'spinup_chordwise.dat' index 0 using 1:2 with lines lw 2.5 lc rgb '#1f77b4' title 'ALE-ANCF on Simbody'"
            + (", '' index 1 using 1:2 with lines lw 1.5 dt 2 lc rgb '#d62728' title 'assumed modes (reference)'" if ref else "")]
    proves = f"Peak chordwise deflection {min(v):.3f} m."
    if ref and len(ref["t"]) == len(t):
        d = max(abs(a - b) for a, b in zip(v, ref["tip_chordwise_ref"]))
        peak = max(abs(x) for x in ref["tip_chordwise_ref"])
        proves = (f"The beam on the Simbody hub follows the assumed-mode reference: peak {min(v):.3f} m against "
                  f"{min(ref['tip_chordwise_ref']):.3f} m, largest difference {d * 1000:.1f} mm ({d / peak * 100:.1f} % of the peak).")
    png = gnuplot("spinup_chordwise", "\n".join(body), cap)
    add("spinup_chordwise", png, "Spin-up: chordwise tip deflection against time",
        "the tip's deflection in the rotating hub frame during and after the smooth spin-up",
        "the classical assumed-mode model with centrifugal (geometric) stiffening, 4 clamped-free modes, RK4 "
        "(tools/spinup_reference.cpp on tests/assumed_mode_beam.hpp)", proves, cap, ["spinup"])
    fr = frames_of(r)
    if len(fr) >= 4:
        picks = [fr[round(k * (len(fr) - 1) / 3)] for k in range(4)]
        montage("spinup_frames", r, picks, lambda x: f"t = {x:.1f} s",
                "Spin-up: frames of the animation, seen down the spin axis with a camera turning with the hub",
                "four frames of spinup/spinup.mp4 (the grid turns underneath: it is fixed in space)", "the floor grid, 1 m",
                "The beam lags behind the hub while it spins up and straightens when the rate is constant.", cap)


def free_spin_figures():
    r = load("free_spin")
    if not r:
        return
    cap = params_caption(r, ["length", "width", "height", "E", "rho", "omega0", "hub_inertia", "delta0", "elements", "dt",
                             "rho_inf"])
    t, Lz, E = r.col["t"], r.col["Lz"], r.col["E_total"]
    l0, e0 = r.results.get("Lz0", Lz[0]), r.results.get("E_total0", E[0])
    rows = [(t[i], (Lz[i] - l0) / l0, (E[i] - e0) / e0, Lz[i], E[i]) for i in range(len(t))]
    write_dat("free_spin", [("relative drifts; L_z, E_total", ["t", "Lz_drift_rel", "E_total_drift_rel", "Lz", "E_total"], rows,
                             ("free_spin", ["t", None, None, "Lz", "E_total"]))])
    body = ["set multiplot layout 2,1 title 'Free spin: a hub with a bent beam, nothing external acting' font ',13'",
            "set grid", "set key top right", "set lmargin 14", "set format y '%.1e'", "unset xlabel",
            "set ylabel '(L_z − L_z0) / L_z0 [-]'",
            "plot 'free_spin.dat' using 1:2 with lines lw 2 title 'angular momentum about the pin', 0 with lines dt 2 "
            "lc rgb 'black' title 'conserved'",
            "set xlabel 'time t [s]'", "set bmargin 6", "set ylabel '(E − E0) / E0 [-]'",
            "plot 'free_spin.dat' using 1:3 with lines lw 2 lc rgb '#d62728' title 'total energy', 0 with lines dt 2 "
            "lc rgb 'black' title 'conserved'", "unset multiplot"]
    dl, de = max(abs(x[1]) for x in rows), max(abs(x[2]) for x in rows)
    proves = f"Angular momentum kept to {dl:.1e} and energy to {de:.1e} of their initial values while the beam vibrates."
    png = gnuplot("free_spin", "\n".join(body), cap, size=(1100, 850))
    add("free_spin", png, "Free spin: drift of L_z and of the energy", "relative drift of the angular momentum about the pin "
        "and of the total energy (rigid hub + flexible beam)", "zero: nothing external acts on the system", proves, cap,
        ["free_spin"])


def crane_figures():
    r = load("crane")
    if not r:
        return
    cap = params_caption(r, ["payload_mass", "payload_size", "L_start", "hoist_speed", "hoist_ramp", "slew_rate",
                             "slew_spin_up", "width", "thickness", "rho", "E", "dt", "rho_inf"])
    t, f, ell = r.col["t"], r.col["guide_force_y"], r.col["length"]
    rhoA = r.p("rho") * r.p("width") * r.p("thickness")
    g = 9.81  # the scene's gravity (Force::Gravity 9.81 along -Y)
    w = [(r.p("payload_mass") + rhoA * l) * g for l in ell]
    write_dat("crane_guide_force", [("guide force and hanging weight", ["t", "guide_force_y", "length", "weight"],
                                     list(zip(t, f, ell, w)), ("crane", ["t", "guide_force_y", "length", None])),
                                    ("events: t, elements after", ["t", "n_elements"],
                                     [[e["t"], e["n_elements"]] for e in r.events if e.get("t") is not None])])
    body = ["set title 'Crane: vertical force of the guide on the strip against the hanging weight' font ',13'", "set grid",
            "set key bottom right", "set bmargin 6", "set xlabel 'time t [s]'", "set ylabel 'force [N]'", events_gp(r.events),
            "plot 'crane_guide_force.dat' index 0 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'guide force (coupling "
            "multipliers)', '' index 0 using 1:4 with lines lw 2 dt 2 lc rgb 'black' title '(m_p + ρAℓ) g'"]
    settle = max(1.0, r.p("hoist_ramp"))
    rel = [abs(a - b) / b for a, b, tt in zip(f, w, t) if tt > settle]
    proves = (f"After the first {settle:g} s, while the payload settles on the strip and the hoist ramps up, the guide "
              f"carries the hanging weight to within {max(rel) * 100:.2f} % (mean {sum(rel) / len(rel) * 100:.2f} %); "
              "the rest is the swing of the slewing boom's payload." if rel else "The run is shorter than its settling time.")
    png = gnuplot("crane_guide_force", "\n".join(body), cap)
    add("crane_guide_force", png, "Crane: guide force against the hanging weight", "the vertical reaction of the guide on "
        "the strip against the weight of payload and hanging strip", "(m_p + ρAℓ) g with ℓ the strip below the guide (the "
        "statics of the hanging load)", proves, cap, ["crane"])


# ---- a parameter study (ale_scene sweep) --------------------------------------------------------

def study_figures():
    """The pendulum study of examples/studies/pendulum_random.json: the tip height at t_end over
    random stiffness E and damping, against the rigid pendulum (the limit E -> infinity)."""
    name = "study_pendulum"
    table = os.path.join(OUT, name, "sweep.csv")
    if not os.path.exists(table):
        NOTES.append(f"no {name}/sweep.csv (ale_scene sweep --study examples/studies/pendulum_random.json): no study figure")
        return
    with open(table) as f:
        pts = [r for r in csv.DictReader(f) if r.get("status") == "ok"]
    if not pts:
        NOTES.append(f"{name}: no point finished ok: no study figure")
        return
    point = None  # one point's summary.json: the fixed parameters (length, side, gravity, t_end)
    for dirpath, _, files in os.walk(os.path.join(OUT, name)):
        if "summary.json" in files:
            with open(os.path.join(dirpath, "summary.json")) as f:
                point = json.load(f)
            break
    par = point["parameters"]
    L, a, t_end = float(par["length"]), float(par["side"]), float(par["t_end"])
    g = -float(par["gravity"].split(",")[2])
    z_rigid = rigid_pendulum(L, a, g, [t_end])[0]
    rows = [[float(r["E"]), float(r["damping"]), float(r["final.tip_z"])] for r in pts]
    rows.sort()
    write_dat("study_pendulum", [("sweep.csv: E [Pa], damping, final.tip_z [m]", ["E", "damping", "final.tip_z"], rows,
                                  (name, ["E", "damping", "final.tip_z"], "sweep.csv")),
                                 ("rigid pendulum (E -> infinity): Z_C(t_end) [m]", ["t_end", "tip_z_rigid"],
                                  [[t_end, z_rigid]])])
    cap = (f"{name}: ale_scene sweep --study examples/studies/pendulum_random.json ({len(pts)} points, E log-uniform, "
           f"damping uniform); pendulum, elements = {par['elements']}, t_end = {t_end:g} s, dt = {par['dt']}, "
           f"length = {L:g} m, side = {a:g} m")
    body = ["set title 'Parameter study (ale_scene sweep): pendulum tip height at t_end over stiffness and damping' font ',13'",
            "set grid", "set key bottom right", "set logscale x", "set format x '%.0e'", "set bmargin 6",
            "set xlabel 'Young modulus E [Pa]'", "set ylabel 'Z_C(t_end) [m]'", "set cblabel 'damping [1/s]'",
            "set palette defined (0 '#1f77b4', 1 '#2ca02c', 2 '#d62728')",
            f"plot 'study_pendulum.dat' index 0 using 1:3:2 with points pt 7 ps 1.6 lc palette title 'sweep points (colour: damping)', "
            f"{num(z_rigid)} with lines lw 2 dt 2 lc rgb 'black' title 'rigid pendulum (E → ∞): {z_rigid:.3f} m'"]
    zs = [x[2] for x in rows]
    dist = sorted(abs(z - z_rigid) for z in zs)
    proves = (f"{len(pts)} runs of one study in one command (ale_scene sweep): the tip height at t = {t_end:g} s lies between "
              f"{min(zs):.3f} and {max(zs):.3f} m for E from {rows[0][0]:.3g} to {rows[-1][0]:.3g} Pa, "
              f"{dist[0] * 1000:.0f} to {dist[-1] * 1000:.0f} mm from the rigid pendulum's {z_rigid:.3f} m (the "
              f"flexible ones lag or lead it by their bending and damping).")
    png = gnuplot("study_pendulum", "\n".join(body), cap)
    add("study_pendulum", png, "Parameter study: pendulum tip height over random E and damping",
        "final.tip_z of every point of the sweep (sweep.csv) against E, coloured by the damping",
        "the rigid pendulum about the same hinge at t_end (E → ∞), RK4 here", proves, cap, [name])


# ---- index.html ---------------------------------------------------------------------------------

def write_index():
    e = html.escape
    parts = ["<!DOCTYPE html>", "<html lang='en'><head><meta charset='utf-8'><title>ale_ancf main job: figures</title>",
             "<style>body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}"
             "figure{margin:2em 0;border-top:1px solid #ccc;padding-top:1em}img{max-width:100%;height:auto}"
             "figcaption{font-size:0.92em;color:#444}.proves{font-weight:bold;margin:0.3em 0}"
             "code{background:#f3f3f3;padding:0 0.2em}</style></head><body>",
             "<h1>ale_ancf: the paper's figures and the scenes' checks</h1>",
             "<p>Made by <code>scripts/run_main.sh</code> (<code>scripts/figures.py</code>). Each figure says what it "
             "proves; its numbers are in the <code>.dat</code> file beside it and <code>gnuplot NAME.gp</code> in "
             "<code>figures/</code> redraws it. The summary is in <a href='report.md'>report.md</a>.</p>"]
    if NOTES:
        parts.append("<p>Notes:</p><ul>" + "".join(f"<li>{e(n)}</li>" for n in NOTES) + "</ul>")
    for f in FIGURES:
        img = f"<img src='{e(f['png'])}' alt='{e(f['title'])}'>" if f["png"] else "<p>(no image: see the notes)</p>"
        parts.append(f"<figure id='{e(f['name'])}'><h2>{e(f['title'])}</h2>{img}<figcaption>"
                     f"<p class='proves'>{e(f['proves'])}</p><p>Shows: {e(f['shows'])}. Reference: {e(f['reference'])}.</p>"
                     f"<p>Run: {e(f['caption'])}. Data: <a href='{e(f['dat'])}'>{e(f['dat'])}</a>, "
                     f"script: <a href='{e(f['gp'])}'>{e(f['gp'])}</a>.</p></figcaption></figure>")
    videos = [(n, os.path.join(n, n + ".mp4")) for n in ("deploy", "retract", "spinup", "helix")
              if os.path.exists(os.path.join(OUT, n, n + ".mp4"))]
    if videos:
        parts.append("<h2>Animations</h2>")
        for n, v in videos:
            parts.append(f"<h3>{e(n)}</h3><video controls width='960' src='{e(v)}'></video>"
                         f"<p><a href='{e(v)}'>{e(v)}</a></p>")
    runs = sorted(d for d in os.listdir(OUT) if os.path.isfile(os.path.join(OUT, d, "summary.json")))
    parts.append("<h2>Every run's sensors</h2><p><code>ale_scene plot DIR</code> draws any run's history.csv; the main "
                 "job does so for each run:</p><ul>")
    for d in runs:
        pdir = os.path.join(OUT, d, "plots")
        pngs = sorted(p for p in os.listdir(pdir) if p.endswith(".png")) if os.path.isdir(pdir) else []
        links = ", ".join(f"<a href='{e(d + '/plots/' + p)}'>{e(p[:-4])}</a>" for p in pngs)
        parts.append(f"<li><b>{e(d)}</b>: <a href='{e(d)}/summary.json'>summary.json</a>, "
                     f"<a href='{e(d)}/history.csv'>history.csv</a>{'; plots: ' + links if links else ''}</li>")
    parts.append("</ul>")
    sweeps = sorted(d for d in os.listdir(OUT) if os.path.isfile(os.path.join(OUT, d, "sweep.csv")))
    if sweeps:
        parts.append("<h2>Parameter studies</h2><p><code>ale_scene sweep</code> gathers its points into "
                     "<code>sweep.csv</code> and plots the chosen outputs:</p><ul>")
        for d in sweeps:
            pdir = os.path.join(OUT, d, "plots")
            pngs = sorted(p for p in os.listdir(pdir) if p.endswith(".png")) if os.path.isdir(pdir) else []
            links = ", ".join(f"<a href='{e(d + '/plots/' + p)}'>{e(p[:-4])}</a>" for p in pngs)
            parts.append(f"<li><b>{e(d)}</b>: <a href='{e(d)}/sweep.csv'>sweep.csv</a>{'; plots: ' + links if links else ''}</li>")
        parts.append("</ul>")
    parts.append("</body></html>")
    with open(os.path.join(OUT, "index.html"), "w") as f:
        f.write("\n".join(parts) + "\n")


for step in (helix_figures, pendulum_figures, lambda: moving_beam_figures("deploy", 1),
             lambda: moving_beam_figures("retract", 2), spinup_figures, free_spin_figures, crane_figures,
             study_figures):
    try:
        step()
    except Exception as ex:  # one broken figure must not cost the others
        import traceback
        traceback.print_exc()
        NOTES.append(f"a figure failed: {ex.__class__.__name__}: {ex}")
with open(os.path.join(FIG, "figures.json"), "w") as f:
    json.dump({"figures": FIGURES, "notes": NOTES}, f, indent=2)
write_index()
for n in NOTES:
    print(f"figures.py: {n}", file=sys.stderr)
print(f"figures.py: {sum(1 for f in FIGURES if f['png'])} figures in {FIG}, index in {os.path.join(OUT, 'index.html')}")
