#!/usr/bin/env bash
# The joint-friction figures of docs/measurements.md and the README: a Z1 from example-robot-data
# lifts its tool 5 cm on a 500 N/m spring (scripts/bench/z1_lift.imp) in imp's simulator, and
# over ROS 2 against the MuJoCo peer (tests/peers/mujoco_robot.py) on the URDF as shipped (whose
# <dynamics friction> MuJoCo applies as joint friction loss) and on a copy with that friction set
# to 0. Then the same lift ended on arrival (scripts/bench/z1_arrive.imp) on the simulator and on
# MuJoCo with friction. Prints how far the tip rose by the end of each lift and each run's outcome.
# Loopback only (DDS domains 61-63); needs the venv (bash scripts/setup.sh).
# Usage: bash scripts/measure-friction.sh
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/env.sh
cargo build --quiet --bin imp
imp=target/debug/imp
py=.venv/bin/python
work=$(mktemp -d "${TMPDIR:-/tmp}/imp-friction.XXXXXX")
urdf=$("$py" - <<'EOF'
import os
for p in os.environ["AMENT_PREFIX_PATH"].split(":"):
    f = os.path.join(p, "share/example-robot-data/robots/z1_description/urdf/z1.urdf")
    if os.path.exists(f):
        print(f)
        break
EOF
)
[ -n "$urdf" ] || { echo "measure-friction: no z1.urdf on AMENT_PREFIX_PATH (bash scripts/setup.sh)" >&2; exit 1; }
sed 's/friction="[0-9.]*"/friction="0"/g' "$urdf" > "$work/z1_no_friction.urdf"

# rise REPORT: the tip's rise over the run (last row's probe.z less the first's), in cm.
rise() {
    "$py" -c 'import csv,sys
r = list(csv.DictReader(open(sys.argv[1])))
print("%.2f cm" % (100 * (float(r[-1]["probe.z"]) - float(r[0]["probe.z"]))))' "$1/trace.csv"
}
outcome() {
    "$py" -c 'import json,sys
o = json.load(open(sys.argv[1]))["outcome"]
print(o["status"] + (", \"%s\"" % o["message"] if o.get("message") else ""))' "$1/summary.json"
}
# mujoco DOMAIN URDF SCRIPT REPORT: the script over ROS 2 against the MuJoCo peer.
mujoco() {
    "$py" tests/peers/mujoco_robot.py --urdf "$2" --domain "$1" \
        --joints joint1,joint2,joint3,joint4,joint5,joint6 \
        --initial-q joint2=1.2 joint3=-1.0 joint4=-0.2 --tip-body link06 --duration 20 \
        --stats "$4.robot.json" > "$4.robot.log" 2>&1 &
    local peer=$!
    sleep 3
    "$imp" run "$3" --backend ros2 --domain "$1" --loopback-only --quiet --report "$4" \
        > "$4.log" 2>&1 || true
    kill "$peer" 2>/dev/null || true
    wait "$peer" 2>/dev/null || true
}

"$imp" run scripts/bench/z1_lift.imp --quiet --report "$work/sim" > "$work/sim.log" 2>&1
mujoco 61 "$urdf" scripts/bench/z1_lift.imp "$work/mujoco"
mujoco 62 "$work/z1_no_friction.urdf" scripts/bench/z1_lift.imp "$work/mujoco_no_friction"
"$imp" run scripts/bench/z1_arrive.imp --quiet --report "$work/sim_arrive" \
    > "$work/sim_arrive.log" 2>&1 || true
mujoco 63 "$urdf" scripts/bench/z1_arrive.imp "$work/mujoco_arrive"

echo "| run | the tip rose | outcome |"
echo "|---|---|---|"
echo "| z1_lift, imp's simulator | $(rise "$work/sim") | $(outcome "$work/sim") |"
echo "| z1_lift, MuJoCo, the URDF's friction | $(rise "$work/mujoco") | $(outcome "$work/mujoco") |"
echo "| z1_lift, MuJoCo, friction 0 | $(rise "$work/mujoco_no_friction") | $(outcome "$work/mujoco_no_friction") |"
echo "| z1_arrive, imp's simulator | $(rise "$work/sim_arrive") | $(outcome "$work/sim_arrive") |"
echo "| z1_arrive, MuJoCo, the URDF's friction | $(rise "$work/mujoco_arrive") | $(outcome "$work/mujoco_arrive") |"
echo "(reports in $work)"
