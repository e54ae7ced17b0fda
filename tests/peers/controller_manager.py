"""The robot side's controller manager for mujoco_robot.py, over Cyclone DDS only: it serves
ros2_control's `/controller_manager/switch_controller` (controller_manager_msgs/srv/SwitchController)
on the raw request/reply topics, and owns the robot's own hold (a joint position hold).

Requests and replies carry the header rmw_cyclonedds puts before a service payload, as
ros2-client's Cyclone service mapping writes it: the last 8 bytes of the client's GUID and the
request's sequence number as (int32 high, uint32 low); a reply echoes it.

The hold is a stiff PD about the joint positions held when it started, plus MuJoCo's own bias
forces (gravity and Coriolis), like a joint position controller: each joint's gains follow its
inertia (a 6 Hz, critically damped joint). It starts on a switch that activates the hold
controller and deactivates the effort controller, or (--command-timeout) when no effort command
came for that long after the first: the effort commands are then ignored.
"""

from dataclasses import dataclass

import mujoco
import numpy as np
from cyclone_peer import reliable_qos
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, int32, sequence, uint8, uint32
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

HOLD_HZ = 6.0


@dataclass
class Duration_(IdlStruct, typename="builtin_interfaces::msg::dds_::Duration_"):
    sec: int32
    nanosec: uint32


@dataclass
class SwitchRequest_(IdlStruct,
                     typename="controller_manager_msgs::srv::dds_::SwitchController_Request_"):
    guid_low: array[uint8, 8]
    seq_high: int32
    seq_low: uint32
    activate_controllers: sequence[str]
    deactivate_controllers: sequence[str]
    strictness: int32
    activate_asap: bool
    timeout: Duration_


@dataclass
class SwitchReply_(IdlStruct,
                   typename="controller_manager_msgs::srv::dds_::SwitchController_Response_"):
    guid_low: array[uint8, 8]
    seq_high: int32
    seq_low: uint32
    ok: bool
    message: str


def add_arguments(ap):
    ap.add_argument("--hold-controller",
                    help="serve /controller_manager/switch_controller: activating this "
                         "controller (and deactivating the effort controller) starts the hold")
    ap.add_argument("--switch-reply", choices=["accept", "refuse", "none"], default="accept",
                    help="answer switches (accept), refuse them (ok: false), or never answer")
    ap.add_argument("--command-timeout", type=float,
                    help="seconds without an effort command after which the robot holds "
                         "on its own")


class ControllerManager:
    def __init__(self, dp, args, model, data, driven_dofs, driven_qpos):
        self.args = args
        self.model, self.data = model, data
        self.dofs, self.qpos = driven_dofs, driven_qpos
        # A forward command controller NAME reads /NAME/commands.
        self.effort_controller = args.command_topic.rstrip("/").split("/")[-2]
        self.hold_q = None
        self.kp = self.kd = None
        self.counts = {"num_switch_requests": 0, "num_commands_ignored": 0}
        self.reader = self.writer = None
        if args.hold_controller:
            name = "controller_manager/switch_controller"
            self.reader = DataReader(dp, Topic(dp, f"rq/{name}Request", SwitchRequest_),
                                     qos=reliable_qos(10))
            self.writer = DataWriter(dp, Topic(dp, f"rr/{name}Reply", SwitchReply_),
                                     qos=reliable_qos(10))

    @property
    def holding(self):
        return self.hold_q is not None

    def start_hold(self, reason, wall):
        if self.holding:
            return
        self.hold_q = np.array([self.data.qpos[a] for a in self.qpos])
        m = np.array([self.model.dof_M0[d] for d in self.dofs])  # diagonal inertia at qpos0
        w = 2 * np.pi * HOLD_HZ
        self.kp, self.kd = m * w * w, 2 * m * w
        self.counts["hold_reason"] = reason
        self.counts["hold_started_wall"] = wall

    def hold_torque(self):
        q = np.array([self.data.qpos[a] for a in self.qpos])
        v = self.data.qvel[self.dofs]
        return self.kp * (self.hold_q - q) - self.kd * v + self.data.qfrc_bias[self.dofs]

    def poll(self, wall, last_command_wall):
        """Serves the switch requests that came; starts the hold on a command timeout."""
        if self.reader is not None:
            for req in self.reader.take(N=10):
                if not hasattr(req, "strictness"):
                    continue
                self.counts["num_switch_requests"] += 1
                self.counts["last_switch"] = {"activate": list(req.activate_controllers),
                                              "deactivate": list(req.deactivate_controllers),
                                              "strictness": req.strictness}
                ok = (self.args.switch_reply == "accept"
                      and list(req.activate_controllers) == [self.args.hold_controller]
                      and self.effort_controller in req.deactivate_controllers)
                if self.args.switch_reply != "none":
                    self.writer.write(SwitchReply_(
                        guid_low=req.guid_low, seq_high=req.seq_high, seq_low=req.seq_low,
                        ok=ok, message="switched" if ok else "refused by the test peer"))
                if ok:
                    self.start_hold("switch", wall)
        timeout = self.args.command_timeout
        if (timeout is not None and last_command_wall is not None
                and wall - last_command_wall > timeout):
            self.start_hold("command timeout", wall)
