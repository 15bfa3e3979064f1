#!/usr/bin/env bash
# The accuracy-vs-time study: every knob a user sets (time step, integrator, precision, 2D or 3D,
# contact law, Verlet skin and check interval) against the error it makes and the time it costs.
# Writes docs/accuracy-vs-time.md and docs/figures/accuracy/*.png. About 45 minutes on 2 cores
# (34 silo settings x 4 replicas); the runs are kept in out/accuracy/runs and an interrupted study
# resumes. Usage: scripts/run-accuracy-study.sh [extra arguments of bench/accuracy_vs_time.py]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake --preset bench >/dev/null
cmake --build --preset bench --target accuracy_sweep
/usr/bin/python3 bench/accuracy_vs_time.py --binary build/bench/bench/accuracy_sweep --out out/accuracy \
  --doc docs/accuracy-vs-time.md --figures docs/figures/accuracy --notes bench/accuracy_notes.md "$@"
