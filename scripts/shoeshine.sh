#!/usr/bin/env bash
# Runs the flagship task, tasks/shoeshine.imp, in the Rapier simulator and writes its report to report/shoeshine/.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/setup.sh
source scripts/env.sh
cargo run --locked --release --bin imp -- run tasks/shoeshine.imp --backend sim --report report/shoeshine "$@"
