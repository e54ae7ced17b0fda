#!/usr/bin/env bash
# The local sweep engine's figures for docs/measurements.md: a run's overhead beyond its tick
# loop (compiling the script with the run's params, building the simulator, the row) and the
# whole sweep's per run (process start, model load, report), and the throughput of --jobs 2
# against --jobs 1. Usage: scripts/bench-sweep.sh [IMP] [RUNS] [SCRIPT [VARY]]; the default
# script's runs each draw k_press, so that every run compiles the script with its own value.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh >/dev/null
imp=${1:-target/release/imp}
runs=${2:-16}
script=${3:-tests/fixtures/sweep_press.imp}
vary=()
if [ $# -ge 4 ]; then
    vary=(--vary "$4")
elif [ $# -lt 3 ]; then
    vary=(--vary 'k_press ~ uniform(600 N/m, 1000 N/m)')
fi
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for jobs in 1 2; do
    t0=$(date +%s.%N)
    "$imp" sweep "$script" --runs "$runs" --seed 1 --jobs "$jobs" "${vary[@]}" --out "$out/j$jobs" --quiet 2>/dev/null
    t1=$(date +%s.%N)
    python3 - "$out/j$jobs/runs.csv" "$t0" "$t1" "$jobs" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
t = float(sys.argv[3]) - float(sys.argv[2])
n = len(rows)
wall = [float(r["wall_s"]) for r in rows]
loop = [float(r["loop_wall_s"]) for r in rows]
over = sorted(w - l for w, l in zip(wall, loop))
print(f"--jobs {sys.argv[4]}: {n} runs in {t:.2f} s ({n / t:.2f} runs/s); per run: "
      f"tick loop {1e3 * sum(loop) / n:.0f} ms, overhead in the engine median {1e3 * over[n // 2]:.1f} ms "
      f"(max {1e3 * over[-1]:.1f} ms), sweep wall per run minus tick loop "
      f"{1e3 * (t * int(sys.argv[4]) / n - sum(loop) / n):.0f} ms")
PY
done
