"""An independent ROS 2 robot for imp's bridge tests: MuJoCo (PyPI `mujoco`) for the physics and
Cyclone DDS (PyPI `cyclonedds`) for the wire, nothing of imp's.

It loads a URDF (meshes dropped: only the links' inertias matter in free space), steps MuJoCo
at 1 kHz in wall-clock time with gravity on, publishes `sensor_msgs/JointState` for every joint
(fingers and the mimic finger included) stamped with simulation time from 0, and applies
`std_msgs/Float64MultiArray` efforts on /effort_controller/commands of exactly the length of
--joints, counting the ones it refuses. Until the first command the robot is held at its start
(brakes). On SIGINT / SIGTERM or after --duration it writes its counters and the tip position
from MuJoCo's own forward kinematics as JSON to --stats.

  mujoco_robot.py --urdf PANDA.urdf --domain D --joints j1,...,j7 --initial-q j2=-0.785 ...
      --tip-body panda_link7 --tip-offset 0,0,0.2104 --stats out.json
"""

import argparse
import json
import os
import re
import signal
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cyclone_peer import (  # noqa: E402  (also fails loudly without cyclonedds)
    LOOPBACK_CONFIG, Float64MultiArray_, Header_, JointState_, Time_, reliable_qos)
from cyclonedds.domain import Domain, DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402

try:
    import mujoco
    import numpy as np
except ImportError as e:
    sys.exit(f"mujoco_robot.py: cannot import mujoco ({e}); run `bash scripts/setup.sh`")


def load_model(urdf_path):
    text = open(urdf_path).read()
    text = re.sub(r"<visual>.*?</visual>", "", text, flags=re.S)
    text = re.sub(r"<collision>.*?</collision>", "", text, flags=re.S)
    model = mujoco.MjModel.from_xml_string(text)
    model.opt.timestep = 1e-3
    return model


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--urdf", required=True)
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--joints", required=True, help="the effort controller's joints")
    ap.add_argument("--initial-q", nargs="*", default=[])
    ap.add_argument("--tip-body", required=True)
    ap.add_argument("--tip-offset", default="0,0,0")
    ap.add_argument("--duration", type=float, default=120.0)
    ap.add_argument("--stats", required=True)
    args = ap.parse_args()

    model = load_model(args.urdf)
    data = mujoco.MjData(model)
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(model.njnt)]
    qadr = [model.jnt_qposadr[j] for j in range(model.njnt)]
    vadr = [model.jnt_dofadr[j] for j in range(model.njnt)]
    for item in args.initial_q:
        joint, value = item.split("=")
        data.qpos[qadr[names.index(joint)]] = float(value)
    mujoco.mj_forward(model, data)
    driven = [vadr[names.index(j)] for j in args.joints.split(",")]
    tip_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, args.tip_body)
    tip_offset = np.array([float(v) for v in args.tip_offset.split(",")])

    def tip_position():
        mujoco.mj_kinematics(model, data)
        return [float(v) for v in
                data.xpos[tip_body] + data.xmat[tip_body].reshape(3, 3) @ tip_offset]

    tip_start = tip_position()

    domain = Domain(args.domain, LOOPBACK_CONFIG)
    dp = DomainParticipant(args.domain)
    writer = DataWriter(dp, Topic(dp, "rt/joint_states", JointState_), qos=reliable_qos(10))
    reader = DataReader(dp, Topic(dp, "rt/effort_controller/commands", Float64MultiArray_),
                        qos=reliable_qos(1000))

    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    counts = {"num_steps": 0, "num_states": 0, "num_commands": 0, "num_refused": 0,
              "num_slipped_steps": 0}
    tau = np.zeros(len(driven))
    held = True
    print("mujoco_robot: ready", file=sys.stderr, flush=True)
    start = time.monotonic()
    origin = start
    while not stop and time.monotonic() - start < args.duration:
        for msg in reader.take(N=100):
            if not hasattr(msg, "data"):
                continue  # an InvalidSample: the writer went away
            if len(msg.data) != len(driven) or not all(np.isfinite(msg.data)):
                counts["num_refused"] += 1
                continue
            counts["num_commands"] += 1
            tau[:] = msg.data
            held = False
        due = int((time.monotonic() - origin) / model.opt.timestep)
        k = max(due - counts["num_steps"], 1)
        if k > 20:  # a stall: drop the time rather than run a burst on one torque
            counts["num_slipped_steps"] += k - 20
            origin += (k - 20) * model.opt.timestep
            k = 20
        if held:
            origin += k * model.opt.timestep
        else:
            for _ in range(k):
                data.qfrc_applied[:] = 0.0
                data.qfrc_applied[driven] = tau
                mujoco.mj_step(model, data)
            counts["num_steps"] += k
        sim_ns = int(round(data.time * 1e9))
        writer.write(JointState_(
            header=Header_(stamp=Time_(sec=sim_ns // 1_000_000_000, nanosec=sim_ns % 1_000_000_000),
                           frame_id=""),
            name=names,
            position=[float(data.qpos[a]) for a in qadr],
            velocity=[float(data.qvel[a]) for a in vadr],
            effort=[]))
        counts["num_states"] += 1
        pause = origin + (counts["num_steps"] + 1) * model.opt.timestep - time.monotonic()
        if pause > 0:
            time.sleep(pause)
    counts["sim_time_s"] = data.time
    counts["tip_start"] = tip_start
    counts["tip"] = tip_position()
    with open(args.stats, "w") as f:
        json.dump(counts, f)
    print(f"mujoco_robot: {json.dumps(counts)}", file=sys.stderr, flush=True)
    del domain


if __name__ == "__main__":
    main()
