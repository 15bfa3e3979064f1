#!/usr/bin/python3
"""What accuracy costs in time: runs the sweep of bench/accuracy_sweep.cpp over every knob a user
sets (time step, integrator, precision, 2D or 3D, contact law, Verlet skin and check interval),
then writes docs/accuracy-vs-time.md and its figures.

Errors: the impacts against exact answers (restitution, Hertz contact time and peak overlap,
rebound angle of a sliding oblique impact); the silo flow rate Q against the finest setting
(quasi-2D spheres, double, Hertz-Mindlin, velocity Verlet, dt = 0.05 t_R), with its noise floor
from independent replicas of every setting. Cost: CPU seconds per simulated second of discharge,
and the ratio to the baseline run (the study's settings: 2D discs, double, Hertz-Mindlin, velocity
Verlet, dt = 0.25 t_R, skin 0.4 mm).

Every silo run is kept as one JSON file under --out/runs, so an interrupted sweep resumes."""
import argparse
import concurrent.futures
import datetime
import json
import math
import os
import platform
import shutil
import subprocess
import sys

BASELINE = ("2d-double-hm-vv", 0.25, 0.4, 1)
REFERENCE = ("3d-double-hm-vv", 0.05, 0.4, 1)
REFERENCE_2D = ("2d-double-hm-vv", 0.02, 0.4, 1)

NAMES = {"2d": "2D discs", "3d": "quasi-2D spheres", "double": "double", "float": "float",
         "hm": "Hertz-Mindlin", "lsd": "linear spring-dashpot", "vv": "velocity Verlet", "se": "symplectic Euler"}


def describe(variant):
    dim, precision, law, integrator = variant.split("-")
    return f"{NAMES[dim]}, {precision}, {NAMES[law]}, {NAMES[integrator]}"


def silo_settings(preset):
    """(variant, dt fraction, skin mm, check every) of every silo run."""
    if preset == "smoke":
        return [BASELINE, REFERENCE_2D, ("2d-double-hm-vv", 0.25, 0.1, 20)]
    out = []
    for f in (0.02, 0.05, 0.1, 0.15, 0.25, 0.35, 0.5):
        out.append(("2d-double-hm-vv", f, 0.4, 1))
    for variant in ("2d-double-hm-se", "2d-float-hm-vv", "2d-double-lsd-vv"):
        for f in (0.1, 0.25, 0.5):
            out.append((variant, f, 0.4, 1))
    for skin in (0.05, 0.1, 0.2, 0.8):
        out.append(("2d-double-hm-vv", 0.25, skin, 1))
    for skin, every in ((0.1, 10), (0.1, 50), (0.4, 50)):
        out.append(("2d-double-hm-vv", 0.25, skin, every))
    for f in (0.05, 0.1, 0.25, 0.5):
        out.append(("3d-double-hm-vv", f, 0.4, 1))
    for variant in ("3d-double-hm-se", "3d-float-hm-vv", "3d-double-lsd-vv"):
        out.append((variant, 0.25, 0.4, 1))
    return out


def impact_settings(preset):
    fractions = (0.02, 0.25) if preset == "smoke" else (0.02, 0.05, 0.1, 0.15, 0.25, 0.35, 0.5)
    variants = ("2d-double-hm-vv", "2d-double-hm-se", "2d-float-hm-vv", "2d-double-lsd-vv", "3d-double-hm-vv")
    return [(v, f) for v in variants for f in fractions]


def key(setting, replica):
    variant, f, skin, every = setting
    return f"{variant}_dt{f:g}_skin{skin:g}_every{every}_r{replica}"


def run_json(cmd, env):
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr.strip()}")
    return json.loads(proc.stdout)


def mean(xs):
    return sum(xs) / len(xs)


def stdev(xs):
    if len(xs) < 2:
        return float("nan")
    m = mean(xs)
    return math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1))


class sweep:
    def __init__(self, silo_runs, impacts, replicas):
        self.replicas = replicas
        self.groups = {}
        for s, r in silo_runs:
            self.groups.setdefault(s, []).append(r)
        self.impacts = impacts
        # The smoke preset (CI) has no 3D run: its reference is then the finest 2D setting.
        self.reference = REFERENCE if REFERENCE in self.groups else REFERENCE_2D
        # The scatter of Q between replicas of one setting, pooled over all settings of a dimension:
        # the noise floor of a single run of that scene.
        self.noise = {}
        for dim in ("2d", "3d"):
            num = den = 0
            for s, runs in self.groups.items():
                if s[0].startswith(dim) and len(runs) > 1:
                    q = [r["flow_rate"] for r in runs]
                    num += (len(q) - 1) * stdev(q) ** 2
                    den += len(q) - 1
            self.noise[dim] = math.sqrt(num / den) if den else float("nan")

    def q(self, s):
        return mean([r["flow_rate"] for r in self.groups[s]])

    def q_sigma(self, s):
        """Standard error of the mean Q of setting s, from the pooled scatter."""
        return self.noise[s[0][:2]] / math.sqrt(len(self.groups[s]))

    def cost(self, s):
        """CPU seconds per simulated second of discharge."""
        runs = self.groups[s]
        return mean([r["cpu_seconds"] / r["discharge"] for r in runs])

    def wall(self, s):
        runs = self.groups[s]
        return mean([r["wall_seconds"] / r["discharge"] for r in runs])

    def error(self, s, ref):
        """(relative error of Q against ref, its 1-sigma uncertainty)."""
        q, qr = self.q(s), self.q(ref)
        return (q - qr) / qr, math.hypot(self.q_sigma(s), self.q_sigma(ref)) / qr


def fmt_pct(x, digits=1):
    return f"{100 * x:+.{digits}f} %"


def label(s):
    variant, f, skin, every = s
    text = f"{describe(variant)}, dt = {f:g} t_R"
    if skin != 0.4:
        text += f", skin {skin:g} mm"
    if every != 1:
        text += f", check every {every} steps"
    return text


def plots(sw, figures):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(figures, exist_ok=True)
    out = []
    # Pareto: |error in Q| against cost, every setting, marked by what it varies.
    fig, ax = plt.subplots(figsize=(11, 5.5))
    styles = {"2d-double-hm-vv": ("o", "C0"), "2d-double-hm-se": ("s", "C1"), "2d-float-hm-vv": ("^", "C2"),
              "2d-double-lsd-vv": ("D", "C3"), "3d-double-hm-vv": ("o", "C4"), "3d-double-hm-se": ("s", "C5"),
              "3d-float-hm-vv": ("^", "C6"), "3d-double-lsd-vv": ("D", "C7")}
    seen = set()
    floor = 0.05  # %: errors below this are drawn on it (the noise floor is ~10 times higher)
    points = []
    for s in sw.groups:
        if s == sw.reference:
            continue
        e, sig = sw.error(s, sw.reference)
        marker, color = styles[s[0]]
        face = color if (s[2] == 0.4 and s[3] == 1) else "none"
        lab = describe(s[0]) if s[0] not in seen else None
        seen.add(s[0])
        y = max(100 * abs(e), floor)
        ax.errorbar(sw.cost(s), y, yerr=[[max(0.0, min(100 * sig, y - floor * 0.99))], [100 * sig]], fmt=marker, color=color,
                    mfc=face, label=lab, capsize=2)
        points.append((sw.cost(s), y))
        if s[3] != 1 and abs(e) > 0.2:
            ax.annotate(f"check every {s[3]}, skin {s[2]:g} mm:\nmissed contacts", (sw.cost(s), y), fontsize=7,
                        xytext=(8, -4), textcoords="offset points")
    # The Pareto front: the settings that no other setting beats in both cost and error.
    front, best = [], float("inf")
    for c, y in sorted(points):
        if y < best:
            front.append((c, y))
            best = y
    ax.step([c for c, _ in front], [y for _, y in front], where="post", color="black", lw=0.8, alpha=0.5,
            label="Pareto front")
    dim = sw.reference[0][:2]
    ax.axhline(100 * sw.noise[dim] / sw.q(sw.reference), color="grey", ls=":", lw=1, label=f"scatter of one {dim.upper()} run")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("cost: CPU seconds per simulated second of discharge")
    ax.set_ylabel("|Q - Q_ref| / Q_ref  [%]")
    ax.set_title(f"Silo flow rate: error against cost\nref: {label(sw.reference)}; hollow: other skin or check interval",
                 fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    name = "pareto-flow-rate.png"
    fig.savefig(os.path.join(figures, name), dpi=110)
    plt.close(fig)
    out.append(name)

    # Q against dt for the dt series.
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for variant in styles:
        pts = sorted((s[1], sw.q(s), sw.q_sigma(s)) for s in sw.groups if s[0] == variant and s[2] == 0.4 and s[3] == 1)
        if len(pts) < 2:
            continue
        marker, color = styles[variant]
        ax.errorbar([p[0] for p in pts], [1e3 * p[1] for p in pts], yerr=[1e3 * p[2] for p in pts], fmt=marker + "-",
                    color=color, label=describe(variant), capsize=2)
    ax.set_xlabel("dt / t_R")
    ax.set_ylabel("Q [g/s]  (mean of replicas, 1 sigma)")
    ax.set_title("Flow rate against time step")
    ax.legend(fontsize=7)
    fig.tight_layout()
    name = "flow-rate-vs-dt.png"
    fig.savefig(os.path.join(figures, name), dpi=110)
    plt.close(fig)
    out.append(name)

    # Impact errors against dt.
    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    quantities = [("restitution", "restitution e (0.97)"), ("contact_time", "contact time (Hertz)"),
                  ("peak_overlap", "peak overlap (Hertz)"), ("rebound_angle", "rebound angle (sliding impact)")]
    for ax, (q, title) in zip(axes.flat, quantities):
        for variant in sorted({v for v, _ in sw.impacts}):
            pts = sorted((f, abs(r[q] / r[q + "_exact"] - 1)) for (v, f), r in sw.impacts.items() if v == variant)
            marker, color = styles[variant]
            ax.plot([p[0] for p in pts], [max(100 * p[1], 1e-6) for p in pts], marker + "-", color=color,
                    label=describe(variant))
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("dt / t_R")
        ax.set_ylabel("|error| [%]")
        ax.set_title(title)
    axes.flat[0].legend(fontsize=6)
    fig.tight_layout()
    name = "impact-errors-vs-dt.png"
    fig.savefig(os.path.join(figures, name), dpi=110)
    plt.close(fig)
    out.append(name)
    return out


def machine():
    cpu = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{os.cpu_count()} cores of {cpu}, {platform.system()} {platform.release()}"


def report(sw, preset, figures_rel, figure_names, notes, started, load):
    ref, base = sw.reference, BASELINE
    lines = []
    w = lines.append
    w("# Accuracy against time")
    w("")
    w("What each choice a user makes buys in accuracy and costs in time, measured. This page is written by")
    w("`bench/accuracy_vs_time.py` (`scripts/run-accuracy-study.sh`); the measurements are those of `bench/accuracy_sweep.cpp`.")
    w("Do not edit the tables by hand: run the study again.")
    w("")
    w(f"**Run.** {started}; preset `{preset}`, {sw.replicas} replica(s) per silo setting, {machine()}; "
      f"load average when the report was written {load}. Costs are CPU seconds of the process (two runs at a time, one per core), "
      "so other work on the machine inflates them less than wall time; the wall times are given beside them.")
    w("")
    w("## The measurements")
    w("")
    w("- **Impacts** (exact answers): two 1.1 mm glass beads of the silo (E = 5 MPa, ν = 0.22, ρ = 2500 kg/m³) closing")
    w("  head-on at 0.5 m/s: the restitution of a damped impact against the e = 0.97 the damping is built for, the")
    w("  contact time and peak overlap of the elastic impact against Hertz theory (t_c = 2.868 (m*²/(R* E*² v))^(1/5),")
    w("  δ_max = (15 m* v²/(16 E* √R*))^(2/5); Johnson 1985, §11.4), both ends of the contact interpolated linearly")
    w("  between steps; and an elastic bead hitting the floor at v_n = 0.1 m/s, v_t = 0.5 m/s with μ = 0.4, which")
    w("  slides throughout (v_t/v_n = 5 > 3.5 μ (1 + e) = 2.8; Chung & Ooi 2011, test 6's regime), so its centre")
    w("  leaves at the angle atan((v_t − 2 μ v_n)/v_n) from the normal.")
    w("- **Silo flow rate Q**: the silo of the benchmarks (`bench/bench_common.hpp`): width 100 mm, outlet 12.5 mm,")
    w("  beads d = 1.1 ± 0.1 mm, fill 60 mm settled once (baseline settings) and shared by every run, depth 1.5 mm")
    w("  between frictionless glass plates for the quasi-2D spheres. Each run opens the outlet and discharges 0.6 s;")
    w("  Q is the least-squares slope of the mass above the floor over 0.1–0.6 s. Replicas shift every bead of the bed")
    w("  by up to 10 nm: the discharge is chaotic, so each replica is an independent realisation, and the scatter")
    w("  between them is the noise floor of Q. Errors are against the finest setting,")
    w(f"  **{label(ref)}**: Q_ref = {1e3 * sw.q(ref):.3f} ± {1e3 * sw.q_sigma(ref):.3f} g/s. "
      f"One run's scatter: {100 * sw.noise['2d'] / sw.q(REFERENCE_2D):.1f} % (2D), "
      f"{100 * sw.noise['3d'] / sw.q(ref):.1f} % (3D); ± values are 1σ of the mean over the replicas "
      "(from the scatter pooled over all settings of the dimension).")
    w("- **Cost**: CPU seconds per simulated second of discharge, and the ratio to the baseline, "
      f"**{label(base)}** (the study's settings): {sw.cost(base):.1f} CPU s per simulated s.")
    w("")

    w("## Silo flow rate: every setting")
    w("")
    w("| setting | Q [g/s] | error vs quasi-2D reference | error vs 2D reference | CPU s per sim. s | wall s per sim. s | × baseline (CPU) | list builds per sim. s | missed contacts |")
    w("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for s in sorted(sw.groups, key=lambda s: (s[0][:2], s[0], s[2] != 0.4 or s[3] != 1, s[2], s[3], s[1])):
        e, sig = sw.error(s, ref)
        e2, sig2 = sw.error(s, REFERENCE_2D)
        runs = sw.groups[s]
        builds = mean([r["builds"] / r["discharge"] for r in runs])
        missed = sum(r["missed_contacts"] for r in runs)
        dangerous = sum(r["dangerous_builds"] for r in runs)
        missed_text = f"{missed} ({dangerous} dangerous builds)" if s[3] != 1 else f"{missed}"
        mark = " (reference)" if s == ref else (" (2D reference)" if s == REFERENCE_2D else (" (baseline)" if s == base else ""))
        e2_text = f"{fmt_pct(e2)} ± {100 * sig2:.1f} %" if s[0].startswith("2d") and s != REFERENCE_2D else "–"
        e_text = f"{fmt_pct(e)} ± {100 * sig:.1f} %" if s != ref else "–"
        w(f"| {label(s)}{mark} | {1e3 * sw.q(s):.3f} ± {1e3 * sw.q_sigma(s):.3f} | {e_text} | {e2_text} | "
          f"{sw.cost(s):.1f} | {sw.wall(s):.1f} | {sw.cost(s) / sw.cost(base):.2f} | {builds:.0f} | {missed_text} |")
    w("")

    w("## For an error under X % in Q")
    w("")
    w("The cheapest measured setting whose error is under X % with 2σ confidence (|error| + 2σ < X), against the")
    w("quasi-2D reference (the paper's geometry) and, for the numerical error alone, against the 2D reference:")
    w("")
    w("| X | against the quasi-2D reference: use | costs | against the 2D reference: use | costs |")
    w("|---:|---|---:|---|---:|")
    for x in (0.20, 0.10, 0.05, 0.03, 0.02, 0.01):
        cells = []
        for r in (ref, REFERENCE_2D):
            pool = [s for s in sw.groups if s != r and (r == ref or s[0].startswith("2d"))]
            ok = []
            for s in pool:
                e, sig = sw.error(s, r)
                if abs(e) + 2 * sig < x:
                    ok.append(s)
            if ok:
                best = min(ok, key=sw.cost)
                e, sig = sw.error(best, r)
                cells += [f"{label(best)} ({fmt_pct(e)} ± {100 * sig:.1f} %)",
                          f"{sw.cost(best):.1f} CPU s/s (× {sw.cost(best) / sw.cost(base):.2f})"]
            else:
                cells += ["nothing measured qualifies (the noise floor or the model error is larger)", "–"]
        w(f"| {100 * x:g} % | " + " | ".join(cells) + " |")
    w("")

    w("## Impacts: errors against exact answers")
    w("")
    w("Relative errors (signed). The silo cost of the same time step (2D, baseline variant) is in the table above.")
    w("")
    w("| variant | dt / t_R | restitution | contact time | peak overlap | rebound angle |")
    w("|---|---:|---:|---:|---:|---:|")
    for (v, f), r in sorted(sw.impacts.items()):
        cells = [fmt_pct(r[q] / r[q + "_exact"] - 1, 3) for q in ("restitution", "contact_time", "peak_overlap", "rebound_angle")]
        w(f"| {describe(v)} | {f:g} | " + " | ".join(cells) + " |")
    w("")

    w("## Figures")
    w("")
    for name in figure_names:
        w(f"![{name}]({figures_rel}/{name})")
        w("")
    if notes:
        w(notes.rstrip())
        w("")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--binary", required=True, help="path to the accuracy_sweep program")
    ap.add_argument("--out", required=True, help="directory for the runs and the settled beds")
    ap.add_argument("--doc", default=None, help="where to write the report (default: OUT/accuracy-vs-time.md)")
    ap.add_argument("--figures", default=None, help="where to write the figures (default: OUT/figures)")
    ap.add_argument("--notes", default=None, help="a markdown file appended to the report")
    ap.add_argument("--preset", choices=("full", "smoke"), default="full")
    ap.add_argument("--replicas", type=int, default=None)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--fresh", action="store_true", help="discard the runs kept from earlier invocations (not the beds)")
    args = ap.parse_args()

    replicas = args.replicas or (4 if args.preset == "full" else 2)
    discharge, steady_from = (0.6, 0.1) if args.preset == "full" else (0.05, 0.02)
    runs_dir = os.path.join(args.out, "runs")
    beds = os.path.join(args.out, "beds")
    if args.fresh and os.path.isdir(runs_dir):
        shutil.rmtree(runs_dir)
    os.makedirs(runs_dir, exist_ok=True)
    os.makedirs(beds, exist_ok=True)
    # Every run on one thread: the study compares CPU costs, and --jobs runs share the cores.
    env = dict(os.environ, TALUS_BENCH_BEDS=beds, OMP_NUM_THREADS="1", OMP_WAIT_POLICY="PASSIVE")
    started = datetime.datetime.utcnow().strftime("%Y-%m-%d %H:%M")
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())

    # The beds first, one per dimension, so that parallel runs do not settle them twice.
    for dim in ("2d", "3d"):
        if any(s[0].startswith(dim) for s in silo_settings(args.preset)):
            run_json([args.binary, "silo", f"{dim}-double-hm-vv", "0.25", "0.4", "1", "0", "0.001", "0"], env)

    impacts = {}
    for v, f in impact_settings(args.preset):
        impacts[(v, f)] = run_json([args.binary, "impact", v, f"{f:g}"], env)

    todo, silo_runs = [], []
    for s in silo_settings(args.preset):
        for r in range(replicas):
            path = os.path.join(runs_dir, key(s, r) + ".json")
            if os.path.exists(path):
                with open(path) as f:
                    silo_runs.append((s, json.load(f)))
            else:
                todo.append((s, r, path))
    # The longest runs first (the smallest steps), so the workers finish together.
    todo.sort(key=lambda t: (t[0][1] * (0.4 if t[0][0].startswith("3d") else 1.0)))

    def one(item):
        s, r, path = item
        variant, f, skin, every = s
        result = run_json([args.binary, "silo", variant, f"{f:g}", f"{skin:g}", str(every), str(r), f"{discharge:g}",
                           f"{steady_from:g}"], env)
        tmp = path + ".part"
        with open(tmp, "w") as out:
            json.dump(result, out)
        os.replace(tmp, path)
        return s, result

    failures = 0
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        futures = [pool.submit(one, t) for t in todo]
        for k, fut in enumerate(concurrent.futures.as_completed(futures)):
            try:
                s, result = fut.result()
            except RuntimeError as e:
                failures += 1
                print(f"[{k + 1}/{len(todo)}] FAILED: {e}", file=sys.stderr, flush=True)
                continue
            silo_runs.append((s, result))
            print(f"[{k + 1}/{len(todo)}] {label(s)} replica {result['replica']}: Q = {1e3 * result['flow_rate']:.3f} g/s, "
                  f"{result['cpu_seconds']:.0f} CPU s", flush=True)
    if failures:
        print(f"accuracy_vs_time: {failures} run(s) failed; the report is not written", file=sys.stderr)
        return 1

    # When the runs were made: a resumed study reuses earlier runs, so this invocation's clock is not it.
    times = [os.path.getmtime(os.path.join(runs_dir, key(s, r["replica"]) + ".json")) for s, r in silo_runs]
    utc = lambda t: datetime.datetime.utcfromtimestamp(t).strftime("%Y-%m-%d %H:%M")
    started = f"silo runs finished between {utc(min(times))} and {utc(max(times))} UTC, report written {started} UTC"
    sw = sweep(silo_runs, impacts, replicas)
    doc = args.doc or os.path.join(args.out, "accuracy-vs-time.md")
    figures = args.figures or os.path.join(args.out, "figures")
    names = plots(sw, figures)
    notes = open(args.notes).read() if args.notes else ""
    text = report(sw, args.preset, os.path.relpath(figures, os.path.dirname(os.path.abspath(doc))), names, notes, started, load)
    tmp = doc + ".part"
    with open(tmp, "w") as f:
        f.write(text + "\n")
    os.replace(tmp, doc)
    print(f"accuracy_vs_time: report {doc}, figures in {figures}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
