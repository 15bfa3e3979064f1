#!/usr/bin/python3
"""Runs the silo-with-obstacle study: Table 3's 19 configurations plus h_o = 40 mm for D_obs = 40 mm,
in 2D, plus the no-obstacle reference in 3D, then draws the figures and writes the report.

Each run writes one HDF5 file atomically, so a finished configuration is skipped when the study is
run again: an interrupted study resumes where it stopped. Two runs go at once (both cores)."""
import argparse
import concurrent.futures
import os
import subprocess
import sys
import time

PRESETS = {
    # A scaled-down silo: full width (the obstacles need it), a lower fill kept constant by
    # recycling, and a shorter discharge. The whole study takes about 20 minutes on 2 cores.
    "quick": dict(fill_height="120mm", duration="0.8s", settle_max="0.5s", steady_from="0.2s",
                  profile_times="0.5s,0.75s", snapshot_times="0s,0.5s", recycle=True, dims=(2,), dims_reference=(2, 3)),
    # The paper's silo: L = 100 mm, fill 0.72 H = 576 mm, discharge 5 s, profiles at 0.5 s and 5 s.
    "paper": dict(fill_height="576mm", duration="5.0s", settle_max="3.0s", steady_from="0.5s",
                  profile_times="0.5s,4.9s", snapshot_times="0s,0.5s,4.9s", recycle=False, dims=(2, 3),
                  dims_reference=(2, 3)),
}


def configurations():
    """(name, outlet mm, obstacle diameter mm or None, gap mm or None)."""
    out = []
    for dobs in (5, 10, 20, 40):
        gaps = (5, 10, 15, 40, 60) if dobs == 40 else (5, 10, 15, 60)
        for ho in gaps:
            out.append((f"D12.5_obs{dobs}_ho{ho}", 12.5, dobs, ho))
    for d in (10, 12.5, 15):
        out.append((f"D{d:g}_none", d, None, None))
    return out


def command(binary, preset, name, outlet, dobs, gap, dim, path):
    p = PRESETS[preset]
    cmd = [binary, "--dim", str(dim), "--outlet", f"{outlet:g}mm", "--fill-height", p["fill_height"],
           "--duration", p["duration"], "--settle-max", p["settle_max"], "--steady-from", p["steady_from"],
           "--profile-times", p["profile_times"], "--snapshot-times", p["snapshot_times"], "--output", path,
           "--quiet"]
    if dobs is not None:
        cmd += ["--obstacle-diameter", f"{dobs:g}mm", "--obstacle-gap", f"{gap:g}mm"]
    if p["recycle"]:
        cmd.append("--recycle")
    return cmd


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--preset", choices=PRESETS, default="quick")
    ap.add_argument("--binary", required=True, help="path to the silo_obstacle program")
    ap.add_argument("--out", required=True, help="directory for the runs, figures and report")
    ap.add_argument("--jobs", type=int, default=2, help="runs at once")
    ap.add_argument("--threads", type=int, default=None,
                    help="threads per run (default: the cores divided among the runs at once, at least 1)")
    ap.add_argument("--only", default=None, help="run only configurations whose name contains this")
    args = ap.parse_args()

    if args.jobs < 1:
        ap.error(f"--jobs {args.jobs} is out of range: expected >= 1")
    threads = args.threads or max(1, (os.cpu_count() or 1) // args.jobs)
    if threads < 1:
        ap.error(f"--threads {threads} is out of range: expected >= 1")
    # jobs x threads never exceeds the cores unless asked to. (A passive wait policy would cost each
    # parallel region tens of microseconds to wake its threads: only worth it when oversubscribed.)
    child_env = dict(os.environ)
    runs_dir = os.path.join(args.out, "runs")
    os.makedirs(runs_dir, exist_ok=True)
    p = PRESETS[args.preset]
    todo = []
    for name, outlet, dobs, gap in configurations():
        if args.only and args.only not in name:
            continue
        dims = p["dims_reference"] if (dobs is None and outlet == 12.5) else p["dims"]
        for dim in dims:
            path = os.path.join(runs_dir, f"{name}_{dim}d.h5")
            if os.path.exists(path):
                print(f"skip {name} {dim}D (done)")
                continue
            todo.append((name, dim, command(args.binary, args.preset, name, outlet, dobs, gap, dim, path) +
                         ["--threads", str(threads)]))

    failures = []

    def run(item):
        name, dim, cmd = item
        t0 = time.time()
        proc = subprocess.run(cmd, capture_output=True, text=True, env=child_env)
        return name, dim, proc, time.time() - t0

    # Longest runs first, so the two workers finish together.
    todo.sort(key=lambda t: -t[1])
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        for k, (name, dim, proc, secs) in enumerate(pool.map(run, todo)):
            status = "ok" if proc.returncode == 0 else f"FAILED ({proc.returncode})"
            print(f"[{k + 1}/{len(todo)}] {name} {dim}D {status} in {secs:.0f} s: {proc.stdout.strip()}", flush=True)
            if proc.returncode != 0:
                failures.append(name)
                sys.stderr.write(proc.stderr)

    here = os.path.dirname(os.path.abspath(__file__))
    plots = subprocess.run(["/usr/bin/python3", os.path.join(here, "plots.py"), "--runs", runs_dir,
                            "--out", args.out, "--preset", args.preset])
    if failures or plots.returncode != 0:
        print(f"study: {len(failures)} run(s) failed: {failures}" if failures else "study: plotting failed")
        return 1
    print(f"study: figures and report in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
