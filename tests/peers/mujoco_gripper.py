"""The MuJoCo Panda's hand and a pick's world, for mujoco_robot.py's --gripper-action, --table
and --block: the URDF's own collision boxes on the finger links (among them the rubber fingertip
pads, 17.5 x 18.5 mm), a fixed table and a free block with friction, the two finger joints
driven by a position servo with a force limit, and a control_msgs/action/GripperCommand server
(gripper_server.py's ActionServer) whose results come from MuJoCo's own finger state.

The goal's `position` is the gap between the pads (the sum of the two finger joints, as the
message's "gripper gap size"); each finger's setpoint moves from where it is toward half of it
at --gripper-speed / 2, and each finger is pushed with kp (setpoint - q) - kd q', clamped to
the goal's `max_effort` (N, per finger: the force on what the fingers hold). A goal ends as
ros2_controllers' gripper_action_controller decides (`check_for_success` in
gripper_controllers/include/gripper_controllers/gripper_action_controller_impl.hpp, and its
successor parallel_gripper_controller): `reached_goal` (SUCCEEDED) once the gap is within
--gripper-goal-tolerance of the goal; `stalled` once the fingers have moved slower than
--gripper-stall-velocity for --gripper-stall-timeout (simulation time) short of the goal, here
also with both fingers at the force limit (the message's "exerting max effort and not moving"):
ABORTED, or SUCCEEDED with --gripper-allow-stalling. A result's `position` is the gap and its
`effort` the fingers' force. MuJoCo makes the URDF's `<mimic>` a joint equality, so the two
fingers move together, as the Panda's do. After a goal the servo keeps its setpoint and force
limit (the controller keeps commanding the last goal): a grasped block stays squeezed. A new
goal preempts the one under way (CANCELED), and a cancelled goal holds the fingers where they
are.
"""

import math
import time
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

from gripper_server import ABORTED, CANCELED, SUCCEEDED, ActionServer

# The force limit of the servo before the first goal (parallel_gripper_controller's default
# max_effort), N.
HOLD_EFFORT = 10.0
# How often the action's requests are taken (wall clock), s.
POLL_PERIOD = 0.005
# The contacts of the pads and the block: stiffer than MuJoCo's default (solref 0.02 s, solimp
# 0.9 / 0.95), under which 20 N pressed the pads 3.2 mm into the block and the lifted block crept
# down through the pads at about 3.5 mm/s (MuJoCo's soft friction: 8 contacts each carrying
# 0.12 N of its weight against 5 N of normal force, far inside the friction cone) until it fell
# out during the carry. These stiffer contacts press 0.1 mm and creep 0.7 mm/s; MuJoCo's noslip
# solver (below) removes the creep.
CONTACT_SOLREF = [0.004, 1.0]
CONTACT_SOLIMP = [0.95, 0.99, 0.001, 0.5, 2.0]
NOSLIP_ITERATIONS = 3


def add_arguments(ap):
    g = ap.add_argument_group("the hand and a pick's world (mujoco_gripper.py)")
    g.add_argument("--gripper-action",
                   help="serve control_msgs/action/GripperCommand on this action name")
    g.add_argument("--finger-joints", default="panda_finger_joint1,panda_finger_joint2")
    g.add_argument("--gripper-speed", type=float, default=0.1, help="of the gap, m/s")
    g.add_argument("--gripper-stiffness", type=float, default=2000.0, help="per finger, N/m")
    g.add_argument("--gripper-damping", type=float, default=5.0, help="per finger, N s/m")
    g.add_argument("--gripper-goal-tolerance", type=float, default=0.001, help="m")
    g.add_argument("--gripper-stall-velocity", type=float, default=0.001, help="m/s")
    g.add_argument("--gripper-stall-timeout", type=float, default=1.0, help="s")
    g.add_argument("--gripper-allow-stalling", action="store_true")
    g.add_argument("--table", help="x,y,z,sx,sy,sz: a fixed box, its centre and full size (m)")
    g.add_argument("--table-friction", type=float, default=0.8)
    g.add_argument("--block", help="x,y,z,sx,sy,sz,mass: a free box (m, kg)")
    g.add_argument("--block-friction", type=float, default=0.8)
    g.add_argument("--pad-friction", type=float, default=1.0)
    g.add_argument("--block-every", type=int, default=100,
                   help="the stats' block_path: the block every N steps")


def wanted(args):
    return bool(args.gripper_action or args.table or args.block)


def numbers(text, n):
    v = [float(x) for x in text.split(",")]
    if len(v) != n:
        raise SystemExit(f"mujoco_robot.py: `{text}` is not {n} numbers")
    return v


def rpy_quat(rpy):
    """URDF roll-pitch-yaw (fixed axes x, y, z) as a MuJoCo quaternion (w, x, y, z)."""
    out = np.array([1.0, 0, 0, 0])
    for axis, angle in zip(np.eye(3), rpy):
        q = np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis])
        res = np.zeros(4)
        mujoco.mju_mulQuat(res, q, out)  # the later rotation about a fixed axis goes left
        out = res
    return out


def finger_boxes(urdf_path, joints):
    """The collision boxes of the links the finger joints move, from the URDF: {link: [(pos,
    quat, half size)]}."""
    root = ET.parse(urdf_path).getroot()
    child = {j.get("name"): j.find("child").get("link") for j in root.iter("joint")}
    out = {}
    for link in root.iter("link"):
        if link.get("name") not in [child.get(j) for j in joints]:
            continue
        boxes = []
        for c in link.iter("collision"):
            box = c.find("geometry/box")
            if box is None:
                continue
            o = c.find("origin")
            xyz = [float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()]
            rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
            size = [float(v) / 2 for v in box.get("size").split()]
            boxes.append((xyz, rpy_quat(rpy), size))
        out[link.get("name")] = boxes
    return out


def add_world(spec, args, urdf_path):
    """Adds the finger boxes (with --gripper-action), the table and the block to `spec`."""
    box = mujoco.mjtGeom.mjGEOM_BOX
    if args.gripper_action:
        joints = args.finger_joints.split(",")
        bodies = finger_boxes(urdf_path, joints)
        for name, boxes in bodies.items():
            body = spec.body(name)
            for k, (pos, quat, half) in enumerate(boxes):
                body.add_geom(name=f"{name}_box{k}", type=box, size=half, pos=pos, quat=quat,
                              friction=[args.pad_friction, 0.005, 0.0001],
                              solref=CONTACT_SOLREF, solimp=CONTACT_SOLIMP)
        names = list(bodies)
        for i, a in enumerate(names):
            for b in names[i + 1:]:
                spec.add_exclude(bodyname1=a, bodyname2=b)  # closed, the pads touch
    if args.table:
        x, y, z, sx, sy, sz = numbers(args.table, 6)
        spec.worldbody.add_geom(name="pick_table", type=box, size=[sx / 2, sy / 2, sz / 2],
                                pos=[x, y, z], friction=[args.table_friction, 0.005, 0.0001])
    if args.block:
        x, y, z, sx, sy, sz, mass = numbers(args.block, 7)
        body = spec.worldbody.add_body(name="block", pos=[x, y, z])
        body.add_freejoint(name="block_free")
        body.add_geom(name="block", type=box, size=[sx / 2, sy / 2, sz / 2], mass=mass,
                      friction=[args.block_friction, 0.005, 0.0001],
                      solref=CONTACT_SOLREF, solimp=CONTACT_SOLIMP)
        spec.option.noslip_iterations = NOSLIP_ITERATIONS


class Hand:
    """The finger servo, the action server on participant `dp` (with --gripper-action), and
    what the block does."""

    def __init__(self, dp, model, data, args):
        self.model, self.data, self.args = model, data, args
        self.server = ActionServer(dp, args.gripper_action) if args.gripper_action else None
        self.block = None
        if args.block:
            self.block = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "block")
            self.block_geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "block")
            free = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "block_free")
            self.block_dof = model.jnt_dofadr[free]  # its linear velocity, then angular
        self.table_geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "pick_table")
        self.block_max_z = -math.inf
        self.block_path = []
        self.results = []
        if self.server is None:
            return
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)
               for j in args.finger_joints.split(",")]
        self.qadr = np.array([model.jnt_qposadr[j] for j in ids])
        self.dadr = np.array([model.jnt_dofadr[j] for j in ids])
        self.lo = np.array([model.jnt_range[j][0] for j in ids])
        self.hi = np.array([model.jnt_range[j][1] for j in ids])
        self.setpoint = data.qpos[self.qadr].copy()
        self.target = self.setpoint.copy()
        self.limit = HOLD_EFFORT
        self.force = np.zeros(len(ids))
        self.goal = None
        self.last_move = 0.0
        self.last_feedback = -math.inf
        self.last_poll = -math.inf

    def gap(self):
        return float(np.sum(self.data.qpos[self.qadr]))

    def apply(self):
        """The fingers' forces for the next step (on top of qfrc_applied)."""
        if self.server is None:
            return
        d = self.data
        step = self.args.gripper_speed / 2 * self.model.opt.timestep
        self.setpoint += np.clip(self.target - self.setpoint, -step, step)
        f = (self.args.gripper_stiffness * (self.setpoint - d.qpos[self.qadr])
             - self.args.gripper_damping * d.qvel[self.dadr])
        self.force = np.clip(f, -self.limit, self.limit)
        d.qfrc_applied[self.dadr] += self.force

    def after_step(self):
        """The goal's end, decided on the step's finger state; the block's track."""
        if self.block is not None:
            z = float(self.data.xpos[self.block][2])
            self.block_max_z = max(self.block_max_z, z)
        if self.goal is None:
            return
        a, t = self.args, self.data.time
        gap = self.gap()
        if abs(self.goal.target - gap) < a.gripper_goal_tolerance:
            self.end(SUCCEEDED, stalled=False, reached=True)
        elif (abs(float(np.sum(self.data.qvel[self.dadr]))) > a.gripper_stall_velocity
              or np.min(np.abs(self.force)) < 0.99 * self.limit):
            self.last_move = t
        elif t - self.last_move > a.gripper_stall_timeout:
            self.end(SUCCEEDED if a.gripper_allow_stalling else ABORTED, stalled=True,
                     reached=False)

    def end(self, status, stalled, reached):
        g, self.goal = self.goal, None
        effort = float(np.mean(np.abs(self.force)))
        self.server.finish(g, status, self.gap(), effort, stalled, reached)
        self.results.append({"sim_time_s": self.data.time, "goal": g.target, "status": status,
                             "position": self.gap(), "effort": effort, "stalled": stalled,
                             "reached_goal": reached, "contacts": self.block_contacts()})

    def hold_here(self):
        q = self.data.qpos[self.qadr]
        self.setpoint[:] = q
        self.target[:] = q

    def poll(self):
        """Goals, result and cancel requests, feedback (between steps)."""
        every = self.args.block_every * self.model.opt.timestep
        if self.block is not None and self.data.time >= len(self.block_path) * every:
            self.block_path.append([self.data.time] + self.block_pose()["position"])
        if self.server is None or time.monotonic() - self.last_poll < POLL_PERIOD:
            return
        self.last_poll = time.monotonic()
        for g in self.server.take_goals(lambda _: True):
            if self.goal is not None:  # preempted by the new goal
                self.end(CANCELED, stalled=False, reached=False)
            self.goal = g
            self.setpoint = self.data.qpos[self.qadr].copy()
            self.target = np.clip(np.full(len(self.qadr), g.target / 2), self.lo, self.hi)
            self.limit = abs(g.effort)
            self.last_move = self.data.time

        def cancel(g):
            if g is self.goal:
                self.hold_here()
                self.end(CANCELED, stalled=False, reached=False)

        self.server.take_requests(cancel)
        if self.goal is not None and self.data.time - self.last_feedback >= 0.01:
            self.last_feedback = self.data.time
            self.server.feedback(self.goal, self.gap(), float(np.mean(np.abs(self.force))))

    def block_contacts(self):
        """The block's contacts now: the other geom's name and the normal force, N."""
        if self.block is None:
            return []
        out = []
        f6 = np.zeros(6)
        for i in range(self.data.ncon):
            c = self.data.contact[i]
            if self.block_geom not in (c.geom1, c.geom2):
                continue
            other = c.geom2 if c.geom1 == self.block_geom else c.geom1
            mujoco.mj_contactForce(self.model, self.data, i, f6)
            out.append([mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, other),
                        float(f6[0])])
        return out

    def block_pose(self):
        d = self.data
        rot = d.xmat[self.block].reshape(3, 3)
        return {"position": [float(v) for v in d.xpos[self.block]],
                "quat": [float(v) for v in d.xquat[self.block]],
                "tilt_deg": math.degrees(math.acos(max(-1.0, min(1.0, rot[2, 2])))),
                "speed": float(np.linalg.norm(d.qvel[self.block_dof:self.block_dof + 3]))}

    def stats(self):
        out = {}
        if self.server is not None:
            out["gripper"] = dict(self.server.report, width=self.gap(), results_sim=self.results)
        if self.block is not None:
            final = self.block_pose()
            contacts = self.block_contacts()
            final["table_force"] = sum(f for name, f in contacts if name == "pick_table")
            final["contacts"] = contacts
            out["block"] = final
            out["block_max_z"] = self.block_max_z
            out["block_path"] = self.block_path
        return out
