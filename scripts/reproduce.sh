#!/usr/bin/env bash
# Regenerates docs/reproduction.md and its plots: the Ch. 6 nullspace figures (examples), then
# `imp reproduce` (simulated system identification, Tables 4.3-4.5, and the singularity task).
# Run from anywhere: bash scripts/reproduce.sh
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
source scripts/env.sh
out=docs/reproduction
mkdir -p "$out/nullspace"
# The simulator alone: the ROS 2 bridge is not needed here, and leaving it out keeps a cold
# build short.
cargo build --release --no-default-features --features sim --bin imp --example nullspace_4link --example nullspace_3link
target/release/examples/nullspace_4link "$out/nullspace"
target/release/examples/nullspace_3link "$out/nullspace"
target/release/imp reproduce --docs docs
