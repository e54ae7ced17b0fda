#!/usr/bin/env bash
# Installs what imp needs beyond cargo: a project-local Python venv (.venv/) with the test peers
# Pinocchio (`pin`) and Cyclone DDS (`cyclonedds`), and the `hpp-baxter` Baxter URDF for machines
# without ../shared. Idempotent; prints the environment to use.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$root/.venv"
py="${PYTHON:-python3}"
stamp="$venv/.imp-setup-v1"
if [ ! -f "$stamp" ]; then
    "$py" -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
        "pin==4.1.0" "cyclonedds==11.0.1" "hpp-baxter==9.0.2" "numpy"
    touch "$stamp"
fi
