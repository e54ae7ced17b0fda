"""An independent ROS 2 robot for imp's bridge tests: MuJoCo (PyPI `mujoco`) for the physics and
Cyclone DDS (PyPI `cyclonedds`) for the wire, nothing of imp's.

It loads a URDF (meshes dropped: only the links' inertias matter in free space), steps MuJoCo
at 1 kHz in wall-clock time with gravity on, publishes `sensor_msgs/JointState` for every joint
(fingers and the mimic finger included) stamped with simulation time from 0, and applies
`std_msgs/Float64MultiArray` efforts on /effort_controller/commands (--command-topic; states on
--state-topic, default /joint_states) of exactly the length of
--joints, counting the ones it refuses. Until the first command the robot is held at its start
(brakes). On SIGINT / SIGTERM or after --duration it writes its counters and the tip position
from MuJoCo's own forward kinematics as JSON to --stats.

  mujoco_robot.py --urdf PANDA.urdf --domain D --joints j1,...,j7 --initial-q j2=-0.785 ...
      --tip-body panda_link7 --tip-offset 0,0,0.2104 --stats out.json

With --table-gap G a table (a fixed box) is put G metres below the tip's start position and a
small sphere at the tip touches it. With --wrench-topic T the robot publishes, every
--wrench-every steps, a `geometry_msgs/WrenchStamped` from MuJoCo's own contact forces: the
force and torque the world exerts on the tip sphere, about and in the frame of
--wrench-frame (a body; `header.frame_id` is --wrench-frame-id, default the same name). It
stops publishing --wrench-for seconds (wall time) after the first command, if given. The stats then hold the
mean world-frame contact force over the 0.5 s of simulation that end 0.3 s before the last
command arrived (`contact_force_world`: while the task still ran, before imp's 0.2 s
end-of-run hold and after which the arm is left to itself; `contact_force_world_median` the
median of the same window).

With --publish-clock it publishes `rosgraph_msgs/Clock` on /clock (the simulation time, before
each state) and steps once per state (behind its pace it runs slower, as a simulator's real-time
factor drops, instead of several steps on one command), and --rtf F runs the simulation at F times real time (0.25: four wall-clock
milliseconds per 1 ms step). With --path-every N the stats hold `path`: every N steps after
the first command, `[simulation time s, tip x, y, z]`. faulty_writer.py adds faults of the
peer's own state writes (delay, reordering, duplicates, a restarted writer). With
--hold-controller NAME it serves ros2_control's /controller_manager/switch_controller, and a
switch to NAME (away from the effort controller) starts the robot's own position hold
(controller_manager.py; --switch-reply refuse / none to refuse or ignore switches);
--command-timeout S starts that hold when no command came for S seconds.

For a pick (mujoco_gripper.py): --gripper-action NAME gives the fingers the URDF's collision
boxes and a force-limited position servo, served as control_msgs/action/GripperCommand on NAME;
--table x,y,z,sx,sy,sz and --block x,y,z,sx,sy,sz,mass add a fixed table and a free block (the
stats then hold the block's final pose, contacts and highest point). The block's free joint is
not a joint of the published JointState.
"""

import argparse
import json
import os
import signal
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cyclone_peer import (  # noqa: E402  (also fails loudly without cyclonedds)
    LOOPBACK_CONFIG, Float64MultiArray_, Header_, JointState_, Time_, Vector3_, Wrench_,
    WrenchStamped_, reliable_qos)
from cyclonedds.domain import Domain, DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from dataclasses import dataclass  # noqa: E402
import faulty_writer  # noqa: E402
import controller_manager  # noqa: E402

try:
    import mujoco
    import numpy as np
    from mujoco_urdf import compile_spec, load_spec
except ImportError as e:
    sys.exit(f"mujoco_robot.py: cannot import mujoco ({e}); run `bash scripts/setup.sh`")


TIP_RADIUS = 0.01


@dataclass
class Clock_(IdlStruct, typename="rosgraph_msgs::msg::dds_::Clock_"):
    clock: Time_


def add_table(spec, tip_body, tip_offset, tip_world, gap):
    """A 40 x 40 x 10 cm box whose top is `gap` below the tip, and a sphere at the tip."""
    body = spec.body(tip_body)
    body.add_geom(name="tip_sphere", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                  size=[TIP_RADIUS, 0, 0], pos=list(tip_offset))
    top = tip_world[2] - TIP_RADIUS - gap
    spec.worldbody.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX,
                            size=[0.2, 0.2, 0.05], pos=[tip_world[0], tip_world[1], top - 0.05])


def tip_contact(model, data, frame_body):
    """The world's force on the tip sphere (world frame), and the wrench about and in the frame
    of `frame_body`, from MuJoCo's contact forces."""
    sphere = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "tip_sphere")
    force = np.zeros(3)
    torque = np.zeros(3)
    origin = data.xpos[frame_body]
    f6 = np.zeros(6)
    for i in range(data.ncon):
        c = data.contact[i]
        if sphere not in (c.geom1, c.geom2):
            continue
        mujoco.mj_contactForce(model, data, i, f6)
        # The contact frame's rows are its axes in world coordinates; the force acts from geom1
        # on geom2 along the normal.
        f = c.frame.reshape(3, 3).T @ f6[:3]
        if c.geom1 == sphere:
            f = -f
        force += f
        torque += np.cross(c.pos - origin, f)
    rot = data.xmat[frame_body].reshape(3, 3)
    return force, rot.T @ force, rot.T @ torque


def start_state(model, data, args):
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(model.njnt)]
    for item in args.initial_q:
        joint, value = item.split("=")
        data.qpos[model.jnt_qposadr[names.index(joint)]] = float(value)
    mujoco.mj_forward(model, data)
    return data


def tip_point(model, data, args):
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, args.tip_body)
    offset = np.array([float(v) for v in args.tip_offset.split(",")])
    mujoco.mj_kinematics(model, data)
    return data.xpos[body] + data.xmat[body].reshape(3, 3) @ offset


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
    ap.add_argument("--state-topic", default="/joint_states")
    ap.add_argument("--command-topic", default="/effort_controller/commands")
    ap.add_argument("--table-gap", type=float)
    ap.add_argument("--wrench-topic")
    ap.add_argument("--wrench-frame", default="panda_link7")
    ap.add_argument("--wrench-frame-id")
    ap.add_argument("--wrench-every", type=int, default=2)
    ap.add_argument("--wrench-for", type=float)
    ap.add_argument("--publish-clock", action="store_true")
    ap.add_argument("--rtf", type=float, default=1.0, help="real-time factor")
    ap.add_argument("--path-every", type=int)
    faulty_writer.add_arguments(ap)
    controller_manager.add_arguments(ap)
    # The pick's hand and world, loaded only when asked for: without them the robot is
    # stepped and published as before.
    pick = any(a.split("=")[0] in ("--gripper-action", "--table", "--block") for a in sys.argv)
    if pick:
        import mujoco_gripper
        mujoco_gripper.add_arguments(ap)
    ap.add_argument("--nack-delay-ms", type=float,
                    help="Cyclone DDS's Internal/NackDelay for this robot (default 100 ms): how "
                         "soon its readers ask again for a lost command")
    ap.add_argument("--mute-states-at", type=float,
                    help="stop publishing states this many seconds (wall) after the first "
                         "command, still applying commands: a robot whose states are lost")
    ap.add_argument("--mute-states-for", type=float,
                    help="publish states again after this many seconds (default: never)")
    args = ap.parse_args()

    spec = load_spec(args.urdf)
    if pick and mujoco_gripper.wanted(args):
        mujoco_gripper.add_world(spec, args, args.urdf)
    model = compile_spec(spec)
    data = mujoco.MjData(model)
    if args.table_gap is not None:
        data = start_state(model, data, args)
        tip_world = tip_point(model, data, args)
        add_table(spec, args.tip_body, [float(v) for v in args.tip_offset.split(",")], tip_world,
                  args.table_gap)
        model = compile_spec(spec)
        data = mujoco.MjData(model)
    data = start_state(model, data, args)
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(model.njnt)]
    qadr = [model.jnt_qposadr[j] for j in range(model.njnt)]
    vadr = [model.jnt_dofadr[j] for j in range(model.njnt)]
    driven = [vadr[names.index(j)] for j in args.joints.split(",")]
    driven_q = [qadr[names.index(j)] for j in args.joints.split(",")]
    published = [j for j in range(model.njnt) if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE]
    tip_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, args.tip_body)
    tip_offset = np.array([float(v) for v in args.tip_offset.split(",")])

    def tip_position():
        mujoco.mj_kinematics(model, data)
        return [float(v) for v in
                data.xpos[tip_body] + data.xmat[tip_body].reshape(3, 3) @ tip_offset]

    tip_start = tip_position()

    config = LOOPBACK_CONFIG
    if args.nack_delay_ms is not None:
        config = config.replace(
            "</Domain>",
            f"  <Internal><NackDelay>{args.nack_delay_ms}ms</NackDelay></Internal>\n</Domain>")
    domain = Domain(args.domain, config)
    dp = DomainParticipant(args.domain)
    writer = faulty_writer.FaultyWriter(dp, Topic(dp, "rt" + args.state_topic, JointState_),
                                        reliable_qos(10), args)
    clock_writer = None
    if args.publish_clock:
        clock_writer = DataWriter(dp, Topic(dp, "rt/clock", Clock_), qos=reliable_qos(10))
    step_wall = model.opt.timestep / args.rtf
    path = []
    reader = DataReader(dp, Topic(dp, "rt" + args.command_topic, Float64MultiArray_),
                        qos=reliable_qos(1000))
    manager = controller_manager.ControllerManager(dp, args, model, data, driven, driven_q)
    hand = mujoco_gripper.Hand(dp, model, data, args) if pick and mujoco_gripper.wanted(args) else None
    wrench_writer = None
    if args.wrench_topic:
        wrench_writer = DataWriter(dp, Topic(dp, "rt" + args.wrench_topic, WrenchStamped_),
                                   qos=reliable_qos(10))
    frame_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, args.wrench_frame)
    frame_id = args.wrench_frame_id or args.wrench_frame
    recent_forces = []
    first_command = None
    last_command_sim = 0.0
    # The tip every 10 ms (wall time) and the wall time of the last command, for the motion
    # after the commander went away (`drift_2s_m`).
    tip_track = []
    last_command_wall = None
    first_command_wall = None
    last_command = None

    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    counts = {"num_steps": 0, "num_states": 0, "num_commands": 0, "num_refused": 0,
              "num_slipped_steps": 0, "num_wrenches": 0}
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
            if manager.holding:  # the effort controller is inactive
                manager.counts["num_commands_ignored"] += 1
                continue
            counts["num_commands"] += 1
            last_command_sim = data.time
            last_command_wall = time.monotonic()
            if first_command_wall is None:
                first_command_wall = last_command_wall
            last_command = [float(v) for v in msg.data]
            tau[:] = msg.data
            held = False
            writer.on_first_command()
        manager.poll(time.monotonic(), last_command_wall)
        if hand is not None:
            hand.poll()
        due = int((time.monotonic() - origin) / step_wall)
        k = max(due - counts["num_steps"], 1)
        if args.publish_clock and k > 1:
            # A simulator with a clock steps once per state, as gz_ros2_control updates once
            # per step: a loop that falls behind runs slower than real time, not in bursts.
            counts["num_slipped_steps"] += k - 1
            origin += (k - 1) * step_wall
            k = 1
        if k > 20:  # a stall: drop the time rather than run a burst on one torque
            counts["num_slipped_steps"] += k - 20
            origin += (k - 20) * step_wall
            k = 20
        if held:
            origin += k * step_wall
        else:
            for _ in range(k):
                data.qfrc_applied[:] = 0.0
                data.qfrc_applied[driven] = manager.hold_torque() if manager.holding else tau
                if hand is not None:
                    hand.apply()
                mujoco.mj_step(model, data)
                if hand is not None:
                    hand.after_step()
                counts["num_steps"] += 1
                if args.path_every and counts["num_steps"] % args.path_every == 0:
                    path.append([data.time] + tip_position())
        now = time.monotonic()
        if not held and (not tip_track or now - tip_track[-1][0] >= 0.01):
            tip_track.append((now, tip_position()))
        sim_ns = int(round(data.time * 1e9))
        if clock_writer is not None:
            clock_writer.write(Clock_(clock=Time_(sec=sim_ns // 1_000_000_000,
                                                  nanosec=sim_ns % 1_000_000_000)))
        muted = (args.mute_states_at is not None and first_command_wall is not None
                 and now - first_command_wall >= args.mute_states_at
                 and (args.mute_states_for is None
                      or now - first_command_wall < args.mute_states_at + args.mute_states_for))
        if muted:
            counts["num_muted_states"] = counts.get("num_muted_states", 0) + 1
        else:
            writer.write(JointState_(
                header=Header_(stamp=Time_(sec=sim_ns // 1_000_000_000, nanosec=sim_ns % 1_000_000_000),
                               frame_id=""),
                name=[names[j] for j in published],
                position=[float(data.qpos[qadr[j]]) for j in published],
                velocity=[float(data.qvel[vadr[j]]) for j in published],
                effort=[]))
            counts["num_states"] += 1
        if args.table_gap is not None:
            world, f_body, t_body = tip_contact(model, data, frame_body)
            if not held:
                recent_forces.append((data.time, world))
            while recent_forces and recent_forces[0][0] < data.time - 2.0:
                recent_forces.pop(0)
            if first_command is None and not held:
                first_command = time.monotonic()
            if (wrench_writer is not None
                    and counts["num_states"] % args.wrench_every == 0
                    and (args.wrench_for is None or first_command is None
                         or time.monotonic() - first_command < args.wrench_for)):
                wrench_writer.write(WrenchStamped_(
                    header=Header_(stamp=Time_(sec=sim_ns // 1_000_000_000,
                                               nanosec=sim_ns % 1_000_000_000),
                                   frame_id=frame_id),
                    wrench=Wrench_(force=Vector3_(*map(float, f_body)),
                                   torque=Vector3_(*map(float, t_body)))))
                counts["num_wrenches"] += 1
        writer.pump()
        pause = origin + (counts["num_steps"] + 1) * step_wall - time.monotonic()
        if writer.queue:  # a delayed state is due before the next step
            pause = min(pause, writer.queue[0][0] - time.monotonic())
        if pause > 0:
            time.sleep(pause)
    counts["sim_time_s"] = data.time
    counts["tip_start"] = tip_start
    counts["tip"] = tip_position()
    counts.update(writer.counts)
    counts.update(manager.counts)
    if hand is not None:
        counts.update(hand.stats())
    if args.path_every:
        counts["path"] = path
    if last_command_wall is not None:
        after = [p for t, p in tip_track if last_command_wall <= t <= last_command_wall + 2.0]
        if after:
            p0 = np.array(after[0])
            counts["drift_2s_m"] = float(max(np.linalg.norm(np.array(p) - p0) for p in after))
            counts["watched_after_last_command_s"] = float(tip_track[-1][0] - last_command_wall)
        counts["last_command"] = last_command
    window = [f for t, f in recent_forces
              if last_command_sim - 0.8 <= t <= last_command_sim - 0.3]
    if window:
        counts["contact_force_world"] = [float(v) for v in np.mean(window, axis=0)]
        # Robust to a contact that chatters for a few steps (a loaded machine's late commands).
        counts["contact_force_world_median"] = [float(v) for v in np.median(window, axis=0)]
    with open(args.stats, "w") as f:
        json.dump(counts, f)
    brief = {k: v for k, v in counts.items() if k not in ("path", "block_path")}
    print(f"mujoco_robot: {json.dumps(brief)}", file=sys.stderr, flush=True)
    del domain


if __name__ == "__main__":
    main()
