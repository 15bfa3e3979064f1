#!/usr/bin/env python3
"""Side-by-side whole-step timing of two bench_step binaries (or one binary at several thread
counts), interleaved so that the machine's drift hits both alike.

Each round runs every (binary, threads) variant once, in turn, with the same benchmark filter, and
reads Google Benchmark's JSON: the wall time per iteration divided by the particles gives the wall
seconds per particle-step, which is what threads improve (Google Benchmark's CPU time counts only
the benchmark's own thread). OpenMP's wait policy is the environment's (libgomp spins a while, then sleeps). Prints, per benchmark, the median over the rounds of every variant and
each variant's ratio to the first.

usage: compare_step.py --variant NAME=BINARY[@THREADS] ... [--filter REGEX] [--rounds N]
example: compare_step.py --variant main=/tmp/base/bench_step@1 --variant new=build/release/bench/bench_step@1 \\
                         --variant new2=build/release/bench/bench_step@2 --filter 'silo_.*<3, double>'
"""
import argparse
import json
import os
import statistics
import subprocess
import sys


def run(binary, threads, flt):
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    out = subprocess.run([binary, f"--benchmark_filter={flt}", "--benchmark_format=json"], env=env,
                         capture_output=True, text=True, check=True).stdout
    result = {}
    for b in json.loads(out)["benchmarks"]:
        seconds = b["real_time"] * {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b["time_unit"]]
        result[b["name"]] = seconds / b["particles"]
    return result


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--variant", action="append", required=True)
    ap.add_argument("--filter", default="silo_")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    variants = []
    for v in args.variant:
        name, _, rest = v.partition("=")
        binary, _, threads = rest.partition("@")
        variants.append((name, binary, int(threads or 1)))
    times = {}
    for r in range(args.rounds):
        for name, binary, threads in variants:
            for bench, t in run(binary, threads, args.filter).items():
                times.setdefault(bench, {}).setdefault(name, []).append(t)
            print(f"round {r + 1}/{args.rounds}: {name} done", file=sys.stderr, flush=True)
    names = [v[0] for v in variants]
    print("| benchmark | " + " | ".join(f"{n}, ns per particle-step" for n in names) + " | " +
          " | ".join(f"{n} / {names[0]}" for n in names[1:]) + " |")
    print("|---|" + "---:|" * (2 * len(names) - 1))
    for bench, by in times.items():
        med = [statistics.median(by[n]) for n in names]
        spread = [f"{1e9 * m:.0f} ({1e9 * min(by[n]):.0f}-{1e9 * max(by[n]):.0f})" for n, m in zip(names, med)]
        ratios = [f"{med[0] / m:.2f}x faster" if m < med[0] else f"{m / med[0]:.2f}x slower" for m in med[1:]]
        print(f"| {bench} | " + " | ".join(spread) + " | " + " | ".join(ratios) + " |")


if __name__ == "__main__":
    main()
