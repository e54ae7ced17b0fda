#!/usr/bin/env bash
# The whole test suite, from a fresh machine: installs the Python peers, then builds and runs every test.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/setup.sh
source scripts/env.sh
# A script-checking build without the simulator and the ROS 2 bridge must keep working.
cargo build --locked --no-default-features --bin imp
cargo test --locked --all-targets "$@"
