# Sourced by the scripts: where imp finds robot models and the Python test peers.
# ROS_PACKAGE_PATH gets ../shared/robots when it exists (the thesis's Baxter), and AMENT_PREFIX_PATH
# gets the hpp-baxter package installed into .venv by scripts/setup.sh (Baxter on fresh machines).
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ -d "$root/../shared/robots" ]; then
    shared="$(cd "$root/../shared/robots" && pwd)"
    export ROS_PACKAGE_PATH="$shared${ROS_PACKAGE_PATH:+:$ROS_PACKAGE_PATH}"
fi
cmeel="$(ls -d "$root"/.venv/lib/python3*/site-packages/cmeel.prefix 2>/dev/null | head -n 1 || true)"
if [ -n "$cmeel" ]; then
    export AMENT_PREFIX_PATH="$cmeel${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
fi
export IMP_PYTHON="${IMP_PYTHON:-$root/.venv/bin/python}"
