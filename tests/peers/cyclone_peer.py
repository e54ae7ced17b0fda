"""A ROS 2 robot peer written only against Cyclone DDS (PyPI `cyclonedds`), for imp's bridge tests.

Modes:
  samples                      print one JSON line per sample message: its type and the hex of
                               Cyclone's serialization (encapsulation header + CDR body)
  robot --domain D --mapping effort|baxter --count N
                               play the robot on loopback: publish N JointStates at ~1 kHz on
                               rt/joint_states, read the commands, and print them as JSON when
                               the commands have been quiet for a while (bounded by --timeout)
  intruder --domain D --joints a,b,.. --position X --seconds S
                               an unsecured participant: publish fake JointStates (every named
                               joint at X rad) at ~500 Hz on rt/joint_states for S seconds, read
                               rt/effort_controller/commands, and print as JSON how many states it
                               sent, how many commands it read and the most readers / writers it
                               was ever matched with
  inputs --domain D --plan JSON
                               a script's inputs: wait for the first command on
                               rt/effort_controller/commands (the run's first tick), then publish
                               each entry of the plan, a JSON list of {"topic", "type" (bool,
                               float or pose), "value" (true, 0.5, [x, y, z] or
                               [x, y, z, qx, qy, qz, qw]), "frame" (a pose's header.frame_id),
                               "from", "until" (s after that first command)}, at --rate Hz while
                               from <= t < until; print as JSON how many of each it sent
"""

import argparse
import json
import os
import sys
import time
from dataclasses import dataclass

LOOPBACK_CONFIG = """<CycloneDDS><Domain id="any">
  <General>
    <Interfaces><NetworkInterface name="lo"/></Interfaces>
    <AllowMulticast>false</AllowMulticast>
  </General>
  <Discovery>
    <Peers><Peer address="127.0.0.1"/></Peers>
    <ParticipantIndex>auto</ParticipantIndex>
    <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
  </Discovery>
</Domain></CycloneDDS>"""

try:
    from cyclonedds.core import Qos, Policy
    from cyclonedds.domain import Domain, DomainParticipant
    from cyclonedds.idl import IdlStruct
    from cyclonedds.idl.types import float64, int32, sequence, uint32
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration
except ImportError as e:  # fail loudly: the tests must not pass without the peer
    sys.exit(f"cyclone_peer.py: cannot import cyclonedds ({e}); run `bash scripts/setup.sh`")


# ROS 2 types under their DDS names (`pkg::msg::dds_::Type_`).
@dataclass
class Time_(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header_(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time_
    frame_id: str


@dataclass
class JointState_(IdlStruct, typename="sensor_msgs::msg::dds_::JointState_"):
    header: Header_
    name: sequence[str]
    position: sequence[float64]
    velocity: sequence[float64]
    effort: sequence[float64]


@dataclass
class MultiArrayDimension_(IdlStruct, typename="std_msgs::msg::dds_::MultiArrayDimension_"):
    label: str
    size: uint32
    stride: uint32


@dataclass
class MultiArrayLayout_(IdlStruct, typename="std_msgs::msg::dds_::MultiArrayLayout_"):
    dim: sequence[MultiArrayDimension_]
    data_offset: uint32


@dataclass
class Float64MultiArray_(IdlStruct, typename="std_msgs::msg::dds_::Float64MultiArray_"):
    layout: MultiArrayLayout_
    data: sequence[float64]


@dataclass
class Vector3_(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Wrench_(IdlStruct, typename="geometry_msgs::msg::dds_::Wrench_"):
    force: Vector3_
    torque: Vector3_


@dataclass
class WrenchStamped_(IdlStruct, typename="geometry_msgs::msg::dds_::WrenchStamped_"):
    header: Header_
    wrench: Wrench_


@dataclass
class JointCommand_(IdlStruct, typename="baxter_core_msgs::msg::dds_::JointCommand_"):
    mode: int32
    command: sequence[float64]
    names: sequence[str]


@dataclass
class Bool_(IdlStruct, typename="std_msgs::msg::dds_::Bool_"):
    data: bool


@dataclass
class Float64_(IdlStruct, typename="std_msgs::msg::dds_::Float64_"):
    data: float64


@dataclass
class Point_(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Quaternion_(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
class Pose_(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point_
    orientation: Quaternion_


@dataclass
class PoseStamped_(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header_
    pose: Pose_


def sample_messages():
    """Fixed messages; tests/ros2_cdr.rs builds the same ones in Rust."""
    stamp = Time_(sec=1_700_000_123, nanosec=456_789_000)
    return [
        ("Time", stamp),
        ("Header", Header_(stamp=stamp, frame_id="base")),
        ("JointState", JointState_(
            header=Header_(stamp=stamp, frame_id="base"),
            name=["left_s0", "left_s1", "left_e0"],
            position=[0.5, -1.25, 3.0],
            velocity=[0.0, 0.125, -2.5],
            effort=[1.5, -0.75, 10.0])),
        ("JointStateNoEffort", JointState_(
            header=Header_(stamp=Time_(sec=0, nanosec=1), frame_id=""),
            name=["j"], position=[1e-9], velocity=[-7.0], effort=[])),
        ("Float64MultiArray", Float64MultiArray_(
            layout=MultiArrayLayout_(
                dim=[MultiArrayDimension_(label="joints", size=3, stride=3)], data_offset=0),
            data=[1.0, -2.0, 0.1])),
        ("Float64MultiArrayEmpty", Float64MultiArray_(
            layout=MultiArrayLayout_(dim=[], data_offset=0), data=[])),
        ("JointCommand", JointCommand_(
            mode=3, command=[0.25, -4.0, 12.5], names=["right_s0", "right_e1", "right_w2"])),
    ]


def cmd_samples():
    for name, msg in sample_messages():
        print(json.dumps({"type": name, "hex": msg.serialize().hex()}))


def reliable_qos(depth):
    """Reliable, KeepLast(depth), volatile: the bridge's QoS. The peer reads with a deep history
    so that a slow Python loop does not drop commands on its own side."""
    return Qos(Policy.Reliability.Reliable(duration(seconds=1)),
               Policy.History.KeepLast(depth),
               Policy.Durability.Volatile)


def cmd_robot(args):
    domain = Domain(args.domain, LOOPBACK_CONFIG)
    dp = DomainParticipant(args.domain)
    state_topic = Topic(dp, "rt/joint_states", JointState_)
    # Every state of the run kept until acknowledged, as the bridge keeps every command: the
    # test checks loss on the wire, not what a KeepLast(10) writer may drop while the bridge
    # stalls on a loaded machine.
    writer = DataWriter(dp, state_topic, qos=reliable_qos(max(10, args.count)))
    qos = reliable_qos(1000)
    if args.mapping == "effort":
        readers = {"effort": DataReader(
            dp, Topic(dp, "rt/effort_controller/commands", Float64MultiArray_), qos=qos)}
    else:
        readers = {side: DataReader(
            dp, Topic(dp, f"rt/robot/limb/{side}/joint_command", JointCommand_), qos=qos)
            for side in ("left", "right")}
    names = [f"j{i}" for i in range(args.joints)]
    got = {key: [] for key in readers}

    def drain():
        n = 0
        for key, reader in readers.items():
            for msg in reader.take(N=100):
                n += 1
                if args.mapping == "effort":
                    got[key].append({"data": list(msg.data),
                                     "dim": [[d.label, d.size, d.stride] for d in msg.layout.dim]})
                else:
                    got[key].append({"mode": msg.mode, "names": list(msg.names),
                                     "command": list(msg.command)})
        return n

    deadline = time.monotonic() + args.timeout
    while time.monotonic() < deadline:
        if writer.get_publication_matched_status().current_count > 0 and all(
                r.get_subscription_matched_status().current_count > 0 for r in readers.values()):
            break
        time.sleep(0.01)
    else:
        sys.exit("cyclone_peer.py: the bridge was not discovered in time")

    # Joints in reverse order on the wire; position k + i/10, velocity -i, effort 2i.
    order = list(reversed(range(args.joints)))
    start = time.monotonic()
    for k in range(args.count):
        now = time.time_ns()
        writer.write(JointState_(
            header=Header_(stamp=Time_(sec=now // 1_000_000_000, nanosec=now % 1_000_000_000),
                           frame_id="cyclone"),
            name=[names[i] for i in order],
            position=[k + i / 10 for i in order],
            velocity=[-float(i) for i in order],
            effort=[2.0 * i for i in order]))
        drain()
        next_tick = start + (k + 1) * 1e-3
        pause = next_tick - time.monotonic()
        if pause > 0:
            time.sleep(pause)
    # Keep reading until the commands have been quiet for `quiet` seconds.
    last = time.monotonic()
    while time.monotonic() < deadline and time.monotonic() - last < args.quiet:
        if drain():
            last = time.monotonic()
        time.sleep(0.002)
    print(json.dumps({"sent": args.count, "commands": got}))
    sys.stdout.flush()
    del domain


def cmd_intruder(args):
    domain = Domain(args.domain, LOOPBACK_CONFIG)
    dp = DomainParticipant(args.domain)
    writer = DataWriter(dp, Topic(dp, "rt/joint_states", JointState_), qos=reliable_qos(10))
    reader = DataReader(dp, Topic(dp, "rt/effort_controller/commands", Float64MultiArray_),
                        qos=reliable_qos(1000))
    names = args.joints.split(",")
    sent = read = matched_readers = matched_writers = 0
    end = time.monotonic() + args.seconds
    while time.monotonic() < end:
        now = time.time_ns()
        writer.write(JointState_(
            header=Header_(stamp=Time_(sec=now // 1_000_000_000, nanosec=now % 1_000_000_000),
                           frame_id="intruder"),
            name=names, position=[args.position] * len(names),
            velocity=[0.0] * len(names), effort=[]))
        sent += 1
        read += len(reader.take(N=100))
        matched_readers = max(matched_readers,
                              writer.get_publication_matched_status().current_count)
        matched_writers = max(matched_writers,
                              reader.get_subscription_matched_status().current_count)
        time.sleep(0.002)
    print(json.dumps({"sent": sent, "commands_read": read, "max_matched_readers": matched_readers,
                      "max_matched_writers": matched_writers}))
    sys.stdout.flush()
    del domain


def input_message(entry):
    """The ROS 2 message of one plan entry, stamped now."""
    kind, value = entry["type"], entry["value"]
    if kind == "bool":
        return Bool_(data=bool(value))
    if kind == "float":
        return Float64_(data=float(value))
    x, y, z, *q = [float(v) for v in value]
    qx, qy, qz, qw = q if q else (0.0, 0.0, 0.0, 1.0)
    now = time.time_ns()
    return PoseStamped_(
        header=Header_(stamp=Time_(sec=now // 1_000_000_000, nanosec=now % 1_000_000_000),
                       frame_id=entry.get("frame", "")),
        pose=Pose_(position=Point_(x=x, y=y, z=z),
                   orientation=Quaternion_(x=qx, y=qy, z=qz, w=qw)))


def cmd_inputs(args):
    domain = Domain(args.domain, LOOPBACK_CONFIG)
    dp = DomainParticipant(args.domain)
    plan = json.loads(args.plan)
    types = {"bool": Bool_, "float": Float64_, "pose": PoseStamped_}
    writers = {}
    for e in plan:
        if e["topic"] not in writers:
            topic = Topic(dp, "rt" + e["topic"], types[e["type"]])
            writers[e["topic"]] = DataWriter(dp, topic, qos=reliable_qos(10))
    commands = DataReader(dp, Topic(dp, "rt/effort_controller/commands", Float64MultiArray_),
                          qos=reliable_qos(1000))
    deadline = time.monotonic() + args.timeout
    while not commands.take(N=100):
        if time.monotonic() > deadline:
            sys.exit("cyclone_peer.py: no command arrived in time")
        time.sleep(0.001)
    t0 = time.monotonic()
    matched = {t: w.get_publication_matched_status().current_count for t, w in writers.items()}
    sent = [0] * len(plan)
    end = max(e["until"] for e in plan)
    k = 0
    while True:
        t = time.monotonic() - t0
        if t >= end:
            break
        for i, e in enumerate(plan):
            if e["from"] <= t < e["until"]:
                writers[e["topic"]].write(input_message(e))
                sent[i] += 1
        commands.take(N=100)
        k += 1
        pause = t0 + k / args.rate - time.monotonic()
        if pause > 0:
            time.sleep(pause)
    print(json.dumps({"sent": sent, "matched_at_start": matched}))
    sys.stdout.flush()
    del domain


def main():
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="mode", required=True)
    sub.add_parser("samples")
    r = sub.add_parser("robot")
    r.add_argument("--domain", type=int, required=True)
    r.add_argument("--mapping", choices=["effort", "baxter"], required=True)
    r.add_argument("--count", type=int, default=300)
    r.add_argument("--joints", type=int, default=7)
    r.add_argument("--timeout", type=float, default=30.0)
    r.add_argument("--quiet", type=float, default=1.0)
    i = sub.add_parser("intruder")
    i.add_argument("--domain", type=int, required=True)
    i.add_argument("--joints", required=True)
    i.add_argument("--position", type=float, required=True)
    i.add_argument("--seconds", type=float, required=True)
    n = sub.add_parser("inputs")
    n.add_argument("--domain", type=int, required=True)
    n.add_argument("--plan", required=True)
    n.add_argument("--rate", type=float, default=50.0)
    n.add_argument("--timeout", type=float, default=60.0)
    args = ap.parse_args()
    if args.mode == "samples":
        cmd_samples()
    elif args.mode == "inputs":
        cmd_inputs(args)
    elif args.mode == "intruder":
        cmd_intruder(args)
    else:
        cmd_robot(args)


if __name__ == "__main__":
    main()
