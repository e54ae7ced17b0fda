#!/usr/bin/env bash
# The network-fault figures of docs/measurements.md: the step task against the MuJoCo Panda peer
# (tests/peers/mujoco_robot.py) inside a network namespace, once without a fault and once per
# fault: 1% and 5% loss (5% also with the robot's Cyclone NackDelay at 2 ms) and a 300 ms
# partition (nftables), a 2 Mbit/s rate limit (tc tbf), and
# the peer's own 2 ms +- 1 ms delay, 10% reordering, 10% duplicates and a restarted writer.
# Prints a Markdown table: commands the peer missed, state age p99, loop overruns, watchdog
# trips, the stop (its diagnostic code) and the tool's largest distance from the fault-free
# run's path. Needs root (unshare -n), nftables (scripts/system-deps.sh) and the venv.
# Usage: bash scripts/measure-faults.sh
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/env.sh
command -v nft >/dev/null 2>&1 || [ -x /usr/sbin/nft ] || { echo "measure-faults: install nftables (bash scripts/system-deps.sh)" >&2; exit 1; }
cargo test --test ros2_faults -- --ignored --exact issue_26_fault_figures --nocapture 2>&1 \
    | tee "${TMPDIR:-/tmp}/measure-faults.log" | grep '^|'
