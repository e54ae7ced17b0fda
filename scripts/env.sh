# Sourced by the scripts: where imp finds robot models and the Python test peers.
# ROS_PACKAGE_PATH gets ../shared/robots when it exists (the thesis's Baxter, as the ROS package
# baxter_description), unless IMP_NO_SHARED=1 asks for a fresh machine's view; AMENT_PREFIX_PATH
# gets the venv's cmeel prefix from scripts/setup.sh, with hpp-baxter and example-robot-data
# (Baxter on fresh machines, the Franka Panda, the UR5 and others).
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ -d "$root/../shared/robots" ] && [ "${IMP_NO_SHARED:-0}" = "0" ]; then
    shared="$(cd "$root/../shared/robots" && pwd)"
    export ROS_PACKAGE_PATH="$shared${ROS_PACKAGE_PATH:+:$ROS_PACKAGE_PATH}"
fi
cmeel="$(ls -d "$root"/.venv/lib/python3*/site-packages/cmeel.prefix 2>/dev/null | head -n 1 || true)"
if [ -n "$cmeel" ]; then
    export AMENT_PREFIX_PATH="$cmeel${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
fi
export IMP_PYTHON="${IMP_PYTHON:-$root/.venv/bin/python}"
