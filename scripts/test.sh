#!/usr/bin/env bash
# The whole test suite, from a fresh machine: installs the Python peers, then builds and runs every
# test target, the doctests, and, where the thesis's Baxter URDF is on the search path, the tests
# that need that exact file (ignored by a plain `cargo test`; `thesis` in the list below).
#
#   bash scripts/test.sh [CARGO TEST ARGS]   the whole suite (the README's test command)
#   bash scripts/test.sh --baxter-only       only the targets tests/baxter_dependent.txt lists as
#                                            `baxter`: CI's second pass, with IMP_NO_SHARED=1
#   bash scripts/test.sh --require-thesis    the whole suite; fail if the thesis's file is missing
#
# IMP_NO_SHARED=1 hides ../shared/robots (the thesis's Baxter) from the model lookup, as on a
# fresh machine: the tests then load hpp-baxter, and the thesis tests stay ignored.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
baxter_only=0
require_thesis=0
while [ $# -gt 0 ]; do
    case "$1" in
        --baxter-only) baxter_only=1 ;;
        --require-thesis) require_thesis=1 ;;
        *) break ;;
    esac
    shift
done
bash scripts/setup.sh
source scripts/env.sh
list=tests/baxter_dependent.txt
if [ "$baxter_only" = 1 ]; then
    # `baxter KIND NAME` -> `--KIND NAME`: the targets whose results depend on the Baxter loaded.
    mapfile -t targets < <(awk '$1 == "baxter" { print "--" $2; print $3 }' "$list")
    # `--workspace`, as in the full run: a root-only `cargo test` unifies the dependencies'
    # features differently now that the workspace has members, and would rebuild them.
    cargo test --locked --workspace "${targets[@]}" "$@"
    exit 0
fi
# A script-checking build without the simulator and the ROS 2 bridge must keep compiling.
# `cargo check` proves that without generating code: a full no-default-features build cost
# 6 min 22 s of a 20 min cold run here, since its dependencies (nalgebra, miette, serde_json)
# unify to other features than the test build's and are compiled twice.
cargo check --locked --no-default-features --bin imp
# The workspace: imp and libimp (the C ABI). `cargo test` never builds libimp's cdylib, which its
# C and C++ host tests link (libimp/tests/hosts.rs), so a build with the test profile makes it
# first; every artifact of that build is the test build's, which then has nothing to compile.
cargo build --locked --profile test --workspace --all-targets
cargo test --locked --workspace --all-targets "$@"
cargo test --locked --doc
# The Python package: `maturin develop` builds it into .venv with the debug profile in the same
# target dir (no second release build), then its tests run, the `imp` binary built above beside
# it (for the trace that `Program.run` must reproduce).
VIRTUAL_ENV="$root/.venv" "$root/.venv/bin/maturin" develop --locked --quiet
"$root/.venv/bin/python" -m pytest -q -p no:cacheprovider impscript/tests
# The tests that need the thesis's exact Baxter URDF: run where the probe finds that file.
probe=(cargo test --locked --workspace --quiet --test test_passes -- --ignored --exact thesis_urdf_is_found)
if "${probe[@]}" >/dev/null 2>&1; then
    mapfile -t thesis < <(awk '$1 == "thesis" { print $2, $3, $4 }' "$list")
    for line in "${thesis[@]}"; do
        read -r kind name test <<<"$line"
        cargo test --locked --workspace "--$kind" "$name" -- --ignored --exact "$test"
    done
elif [ "$require_thesis" = 1 ]; then
    echo "test.sh: the thesis's Baxter URDF is not on the search path (--require-thesis)" >&2
    "${probe[@]}"
    exit 1
else
    echo "test.sh: the thesis's Baxter URDF is not on the search path; the tests that need it" \
        "(\`thesis\` in $list) stay ignored"
fi
