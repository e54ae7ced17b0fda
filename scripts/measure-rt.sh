#!/usr/bin/env bash
# The ROS 2 control loop's timing with and without --rt-priority, with and without two CPU hogs:
# the step script of tests/fixtures/ros2_step.imp through `imp sim-serve` (Baxter's left arm, on
# loopback), three runs each. Prints, per run, how late the loop woke after its deadlines (p50,
# p99, max), its overruns and the state age p99, from summary.json's `bridge`.
# Usage: bash scripts/measure-rt.sh [PATH/TO/imp]  (default: target/debug/imp; build it first)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/env.sh
imp="${1:-target/debug/imp}"
out="$(mktemp -d)"
domain=97
hogs=()
start_hogs() { for _ in 1 2; do (while :; do :; done) & hogs+=($!); done; }
stop_hogs() { for p in "${hogs[@]}"; do kill "$p" 2>/dev/null || true; done; hogs=(); }
trap stop_hogs EXIT
one() { # $1 label, rest: extra imp run flags
    local label="$1"; shift
    "$imp" sim-serve --loopback-only --domain "$domain" --duration 60 --commands effort \
        --robot baxter --effort-joints left_s0,left_s1,left_e0,left_e1,left_w0,left_w1,left_w2 \
        --stats "$out/serve.json" >"$out/serve.log" 2>&1 &
    local serve=$!
    for _ in $(seq 100); do grep -q "Ctrl-C stops" "$out/serve.log" 2>/dev/null && break; sleep 0.1; done
    "$imp" run tests/fixtures/ros2_step.imp --backend ros2 --quiet --loopback-only \
        --domain "$domain" --commands effort --report "$out/r" --watchdog-ms 150 --max-state-age-ms 150 "$@" >/dev/null 2>&1 || true
    kill -INT "$serve"; wait "$serve" 2>/dev/null || true
    python3 - "$out/r/summary.json" "$label" <<'PY'
import json, sys
b = json.load(open(sys.argv[1]))["bridge"]
print(f"{sys.argv[2]:24s} woke late p50 {b['wake_late_p50_ms']:.3f} ms, p99 {b['wake_late_p99_ms']:.3f} ms, "
      f"max {b['wake_late_max_ms']:.3f} ms; overruns {b['loop_overruns']}; state age p99 {b['state_age_p99_ms']:.3f} ms")
PY
}
for load in idle hogs; do
    [ "$load" = hogs ] && start_hogs
    for i in 1 2 3; do
        one "$load, normal #$i"
        one "$load, rt 80 cpu 1 #$i" --rt-priority 80 --cpu 1
    done
    stop_hogs
done
rm -rf "$out"
