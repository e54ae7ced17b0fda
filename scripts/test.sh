#!/usr/bin/env bash
# The whole test suite, from a fresh machine: installs the Python peers, then builds and runs every test.
# IMP_NO_SHARED=1 hides ../shared/robots (the thesis's Baxter) from the model lookup, as on a
# fresh machine; the tests whose numbers belong to that exact file are then reported as ignored.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/setup.sh
source scripts/env.sh
# A script-checking build without the simulator and the ROS 2 bridge must keep compiling.
# `cargo check` proves that without generating code: a full no-default-features build cost
# 6 min 22 s of a 20 min cold run here, since its dependencies (nalgebra, miette, serde_json)
# unify to other features than the test build's and are compiled twice.
cargo check --locked --no-default-features --bin imp
cargo test --locked --all-targets "$@"
