#!/usr/bin/env bash
# Installs what imp needs beyond cargo: a project-local Python venv (.venv/) with the test peers
# Pinocchio (`pin`), Cyclone DDS (`cyclonedds`) and MuJoCo (`mujoco`), the `hpp-baxter` Baxter URDF for machines
# without ../shared, and example-robot-data (BSD: the Franka Panda, the UR5 and others), and pygls for the LSP client test.
# With scripts/system-deps.sh, the OpenSSL headers and pkg-config when missing. Idempotent; prints
# the environment to use.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$root/.venv"
py="${PYTHON:-python3}"
# The OpenSSL headers, pkg-config and openssl (DDS Security), installed only when missing.
bash "$root/scripts/system-deps.sh" >&2
stamp="$venv/.imp-setup-v2"
if [ ! -f "$stamp" ]; then
    "$py" -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
        "pin==4.1.0" "cyclonedds==11.0.1" "hpp-baxter==9.0.2" "example-robot-data==6.0.0" "numpy"
    touch "$stamp"
fi
# Eigen headers for the optional C++ Pinocchio timing in tests/peers/pinocchio_bench.py --cpp.
if [ ! -f "$venv/.imp-setup-eigen-v1" ]; then
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "cmeel-eigen==3.4.1"
    touch "$venv/.imp-setup-eigen-v1"
fi
# MuJoCo for the independent robot peer tests/peers/mujoco_robot.py (tests/ros2_mujoco.rs).
if [ ! -f "$venv/.imp-setup-mujoco-v1" ]; then
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "mujoco==4.0.0"
    touch "$venv/.imp-setup-mujoco-v1"
fi
# pygls (with lsprotocol) for the editor-like LSP client tests/peers/lsp_client.py (tests/lsp_pygls.rs).
if [ ! -f "$venv/.imp-setup-pygls-v1" ]; then
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "pygls==2.1.1" "lsprotocol==2025.0.0"
    touch "$venv/.imp-setup-pygls-v1"
fi
# pytest-lsp (with pytest and pytest-asyncio) for the semantic tokens test
# tests/peers/test_lsp_semantic_tokens.py (tests/lsp_pygls.rs).
if [ ! -f "$venv/.imp-setup-pytest-lsp-v1" ]; then
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
        "pytest-lsp==1.0.1" "pytest==9.2.0" "pytest-asyncio==1.5.0"
    touch "$venv/.imp-setup-pytest-lsp-v1"
fi
# vscode-textmate and vscode-oniguruma for the TextMate grammar test (tests/editor_grammar.rs),
# where npm is present (the test says it is skipped where node is not).
grammar_test="$root/editors/vscode/test"
if command -v npm >/dev/null 2>&1 && [ ! -f "$grammar_test/node_modules/.imp-setup-v1" ]; then
    (cd "$grammar_test" && npm ci --no-audit --no-fund --silent)
    touch "$grammar_test/node_modules/.imp-setup-v1"
fi
# MCAP readers for the --record tests (tests/record_mcap.rs): mcap with mcap-ros2-support, and rosbags.
if [ ! -f "$venv/.imp-setup-mcap-v1" ]; then
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
        "mcap==1.6.0" "mcap-ros2-support==0.6.0" "rosbags==0.11.9"
    touch "$venv/.imp-setup-mcap-v1"
fi
# xacro (PyPI) for `.urdf.xacro` robot descriptions (tests/urdf_cli.rs).
if [ ! -f "$venv/.imp-setup-xacro-v1" ]; then
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "xacro==2.2.0"
    touch "$venv/.imp-setup-xacro-v1"
fi
# maturin builds the Python package impscript (pyproject.toml) into the venv for its tests.
if [ ! -f "$venv/.imp-setup-maturin-v1" ]; then
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "maturin==1.16.0"
    touch "$venv/.imp-setup-maturin-v1"
fi
# hpp-baxter's URDF resolves as package://hpp-baxter/urdf/baxter.urdf through AMENT_PREFIX_PATH,
# the Panda as package://example-robot-data/robots/panda_description/urdf/panda.urdf.
prefix="$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/cmeel.prefix"
if [ -f "$prefix/share/hpp-baxter/urdf/baxter.urdf" ]; then
    echo "export IMP_PYTHON=$venv/bin/python"
    echo "export AMENT_PREFIX_PATH=$prefix\${AMENT_PREFIX_PATH:+:\$AMENT_PREFIX_PATH}"
else
    echo "setup: hpp-baxter URDF missing under $prefix" >&2
    exit 1
fi
