"""A control_msgs/action/GripperCommand server written only against Cyclone DDS (PyPI
`cyclonedds`), for imp's gripper action tests. It serves the action's DDS topics on loopback:

  rq/<action>/_action/send_goalRequest   rr/<action>/_action/send_goalReply
  rq/<action>/_action/get_resultRequest  rr/<action>/_action/get_resultReply
  rq/<action>/_action/cancel_goalRequest rr/<action>/_action/cancel_goalReply
  rt/<action>/_action/feedback           rt/<action>/_action/status

Requests and replies carry the request header the way ros2-client frames it for Cyclone DDS
(its `ServiceMapping::Cyclone`): the lower 8 bytes of the client's writer GUID, then the
sequence number as int32 high and uint32 low words, before the request; a reply echoes it.

  gripper_server.py --domain D --action /gripper/gripper_action --mode MODE [--seconds S]

The fingers start `--start` m apart and move at `--speed` m/s towards the goal's position.
Modes, for every goal:
  reach   accept; the fingers reach the goal: SUCCEEDED, reached_goal
  stall   accept; the fingers stop on an object `--object` m wide: ABORTED, stalled and not
          reached_goal (as a gripper_action_controller that does not allow stalling reports a
          grasp)
  reject  reply not accepted
  abort   accept; ABORTED after 0.1 s, neither stalled nor reached_goal
  cancel  accept; the server cancels the goal itself after 0.1 s: CANCELED
  silent  never answer anything
A cancel_goal request cancels a goal under way (CANCELED). Prints `{"ready": true}` once its
endpoints exist, and when its stdin closes (or after `--seconds`) a JSON report of the goals,
cancels and results.

`ActionServer` is the action's DDS side alone, for a peer whose fingers are simulated
(mujoco_gripper.py, in the MuJoCo Panda).
"""

import argparse
import json
import select
import sys
import time
from dataclasses import dataclass

from cyclone_peer import LOOPBACK_CONFIG, Time_, reliable_qos

try:
    from cyclonedds.domain import Domain, DomainParticipant
    from cyclonedds.idl import IdlStruct
    from cyclonedds.idl.types import array, float64, int8, int32, sequence, uint8, uint32
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
except ImportError as e:  # fail loudly: the tests must not pass without the peer
    sys.exit(f"gripper_server.py: cannot import cyclonedds ({e}); run `bash scripts/setup.sh`")

# action_msgs/msg/GoalStatus values.
ACCEPTED, EXECUTING, CANCELING, SUCCEEDED, CANCELED, ABORTED = 1, 2, 3, 4, 5, 6


@dataclass
class RequestHeader(IdlStruct, typename="imp_test::RequestHeader"):
    guid_low: array[uint8, 8]
    seq_high: int32
    seq_low: uint32


@dataclass
class UUID_(IdlStruct, typename="unique_identifier_msgs::msg::dds_::UUID_"):
    uuid: array[uint8, 16]


@dataclass
class GripperCommand_(IdlStruct, typename="control_msgs::msg::dds_::GripperCommand_"):
    position: float64
    max_effort: float64


@dataclass
class Goal_(IdlStruct, typename="control_msgs::action::dds_::GripperCommand_Goal_"):
    command: GripperCommand_


@dataclass
class Result_(IdlStruct, typename="control_msgs::action::dds_::GripperCommand_Result_"):
    position: float64
    effort: float64
    stalled: bool
    reached_goal: bool


@dataclass
class Feedback_(IdlStruct, typename="control_msgs::action::dds_::GripperCommand_Feedback_"):
    position: float64
    effort: float64
    stalled: bool
    reached_goal: bool


ACTION = "control_msgs::action::dds_::GripperCommand_"


@dataclass
class SendGoalRequest(IdlStruct, typename=ACTION + "SendGoal_Request_"):
    header: RequestHeader
    goal_id: UUID_
    goal: Goal_


@dataclass
class SendGoalResponse(IdlStruct, typename=ACTION + "SendGoal_Response_"):
    header: RequestHeader
    accepted: bool
    stamp: Time_


@dataclass
class GetResultRequest(IdlStruct, typename=ACTION + "GetResult_Request_"):
    header: RequestHeader
    goal_id: UUID_


@dataclass
class GetResultResponse(IdlStruct, typename=ACTION + "GetResult_Response_"):
    header: RequestHeader
    status: int8
    result: Result_


@dataclass
class FeedbackMessage(IdlStruct, typename=ACTION + "FeedbackMessage_"):
    goal_id: UUID_
    feedback: Feedback_


@dataclass
class GoalInfo_(IdlStruct, typename="action_msgs::msg::dds_::GoalInfo_"):
    goal_id: UUID_
    stamp: Time_


@dataclass
class GoalStatus_(IdlStruct, typename="action_msgs::msg::dds_::GoalStatus_"):
    goal_info: GoalInfo_
    status: int8


@dataclass
class GoalStatusArray_(IdlStruct, typename="action_msgs::msg::dds_::GoalStatusArray_"):
    status_list: sequence[GoalStatus_]


@dataclass
class CancelGoalRequest(IdlStruct, typename="action_msgs::srv::dds_::CancelGoal_Request_"):
    header: RequestHeader
    goal_info: GoalInfo_


@dataclass
class CancelGoalResponse(IdlStruct, typename="action_msgs::srv::dds_::CancelGoal_Response_"):
    header: RequestHeader
    return_code: int8
    goals_canceling: sequence[GoalInfo_]


def take(reader, typ):
    """The data samples waiting on `reader` (not the invalid samples of a writer that left)."""
    return [s for s in reader.take(N=10) if isinstance(s, typ)]


def now_stamp():
    ns = time.time_ns()
    return Time_(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


class Goal:
    def __init__(self, goal_id, target, effort, stamp):
        self.goal_id = goal_id
        self.target = target
        self.effort = effort
        self.stamp = stamp
        self.start = time.monotonic()
        self.status = EXECUTING
        self.result = None
        self.result_headers = []


class ActionServer:
    """The DDS side of a GripperCommand action server on participant `dp`: the goal, result and
    cancel services, feedback and status, and the goals' bookkeeping. What the fingers do is the
    caller's (the modes below, or mujoco_gripper.py's MuJoCo fingers)."""

    def __init__(self, dp, action):
        base = action.strip("/") + "/_action/"
        qos = reliable_qos(100)

        def reader(name, typ):
            return DataReader(dp, Topic(dp, "rq/" + base + name + "Request", typ), qos=qos)

        def writer(prefix, name, typ):
            return DataWriter(dp, Topic(dp, prefix + base + name, typ), qos=qos)

        self.goal_req = reader("send_goal", SendGoalRequest)
        self.goal_rep = writer("rr/", "send_goalReply", SendGoalResponse)
        self.result_req = reader("get_result", GetResultRequest)
        self.result_rep = writer("rr/", "get_resultReply", GetResultResponse)
        self.cancel_req = reader("cancel_goal", CancelGoalRequest)
        self.cancel_rep = writer("rr/", "cancel_goalReply", CancelGoalResponse)
        self.feedback_writer = writer("rt/", "feedback", FeedbackMessage)
        self.status = writer("rt/", "status", GoalStatusArray_)
        self.goals = {}
        self.report = {"goals": [], "cancels": 0, "results": [], "feedback": 0}

    def publish_status(self):
        self.status.write(GoalStatusArray_(status_list=[
            GoalStatus_(goal_info=GoalInfo_(goal_id=UUID_(uuid=list(g.goal_id)), stamp=g.stamp),
                        status=g.status) for g in self.goals.values()]))

    def active(self):
        """The goals under way (accepted, no result yet)."""
        return [g for g in self.goals.values() if g.result is None]

    def finish(self, g, status, position, effort, stalled, reached):
        """Ends goal `g` with `status` and this result, answering its result requests."""
        g.status = status
        g.result = Result_(position=position, effort=effort, stalled=stalled,
                           reached_goal=reached)
        self.publish_status()
        for h in g.result_headers:
            self.send_result(h, g)
        g.result_headers = []

    def send_result(self, header, g):
        self.result_rep.write(GetResultResponse(header=header, status=g.status, result=g.result))
        self.report["results"].append({"status": g.status, "position": g.result.position,
                                       "effort": g.result.effort, "stalled": g.result.stalled,
                                       "reached_goal": g.result.reached_goal})

    def feedback(self, g, position, effort):
        self.report["feedback"] += 1
        self.feedback_writer.write(FeedbackMessage(
            goal_id=UUID_(uuid=list(g.goal_id)),
            feedback=Feedback_(position=position, effort=effort, stalled=False,
                               reached_goal=False)))

    def take_goals(self, decide):
        """Answers the goals that came: `decide(command)` is True (accept), False (reject) or None
        (no answer). Returns the accepted goals."""
        accepted = []
        for req in take(self.goal_req, SendGoalRequest):
            cmd = req.goal.command
            self.report["goals"].append({"position": cmd.position, "max_effort": cmd.max_effort})
            verdict = decide(cmd)
            if verdict is None:
                continue
            stamp = now_stamp()
            self.goal_rep.write(SendGoalResponse(header=req.header, accepted=verdict,
                                                 stamp=stamp))
            if verdict:
                g = Goal(bytes(req.goal_id.uuid), cmd.position, cmd.max_effort, stamp)
                self.goals[g.goal_id] = g
                self.publish_status()
                accepted.append(g)
        return accepted

    def take_requests(self, on_cancel, answer_cancels=True):
        """Answers result requests (now, or when the goal ends) and cancel requests; a goal under
        way that is cancelled goes to `on_cancel(goal)`, which must finish it."""
        for req in take(self.result_req, GetResultRequest):
            g = self.goals.get(bytes(req.goal_id.uuid))
            if g is None:
                continue
            if g.result is not None:
                self.send_result(req.header, g)
            else:
                g.result_headers.append(req.header)
        for req in take(self.cancel_req, CancelGoalRequest):
            self.report["cancels"] += 1
            if not answer_cancels:
                continue
            g = self.goals.get(bytes(req.goal_info.goal_id.uuid))
            if g is None:
                code, canceling = 2, []
            elif g.result is not None:
                code, canceling = 3, []
            else:
                code = 0
                canceling = [GoalInfo_(goal_id=UUID_(uuid=list(g.goal_id)), stamp=g.stamp)]
            self.cancel_rep.write(CancelGoalResponse(header=req.header, return_code=code,
                                                     goals_canceling=canceling))
            if code == 0:
                on_cancel(g)


class Server:
    """The test server of this file: fingers without physics, moving at `--speed`, each goal
    ending as `--mode` says."""

    def __init__(self, args):
        self.args = args
        self.domain = Domain(args.domain, LOOPBACK_CONFIG)
        self.action = ActionServer(DomainParticipant(args.domain), args.action)
        self.action.report["mode"] = args.mode
        self.width = args.start
        self.last_step = time.monotonic()
        self.last_feedback = 0.0

    def finish(self, g, status, stalled, reached):
        self.action.finish(g, status, self.width, g.effort if stalled else 0.0, stalled, reached)

    def step(self):
        now = time.monotonic()
        dt, self.last_step = now - self.last_step, now
        mode = self.args.mode
        for g in self.action.active():
            age = now - g.start
            if mode in ("abort", "cancel") and age > 0.1:
                self.finish(g, ABORTED if mode == "abort" else CANCELED, False, False)
                continue
            stop = max(g.target, self.args.object) if mode == "stall" else g.target
            move = self.args.speed * dt
            if abs(stop - self.width) <= move:
                self.width = stop
                if mode == "stall" and stop > g.target:
                    self.finish(g, ABORTED, True, False)
                else:
                    self.finish(g, SUCCEEDED, False, True)
                continue
            self.width += move if stop > self.width else -move
            if now - self.last_feedback > 0.01:
                self.last_feedback = now
                self.action.feedback(g, self.width, 0.0)

    def run(self):
        print(json.dumps({"ready": True}))
        sys.stdout.flush()
        mode = self.args.mode
        decide = {"silent": lambda _: None, "reject": lambda _: False}.get(mode, lambda _: True)
        deadline = time.monotonic() + self.args.seconds
        while time.monotonic() < deadline:
            if select.select([sys.stdin], [], [], 0)[0] and not sys.stdin.readline().strip():
                break  # stdin closed (or an empty line): stop
            self.action.take_goals(decide)
            self.action.take_requests(lambda g: self.finish(g, CANCELED, False, False),
                                      answer_cancels=mode != "silent")
            self.step()
            time.sleep(0.002)
        self.action.report["width"] = self.width
        print(json.dumps(self.action.report))
        sys.stdout.flush()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--action", required=True)
    ap.add_argument("--mode", required=True,
                    choices=["reach", "stall", "reject", "abort", "cancel", "silent"])
    ap.add_argument("--start", type=float, default=0.08)
    ap.add_argument("--speed", type=float, default=0.1)
    ap.add_argument("--object", type=float, default=0.04)
    ap.add_argument("--seconds", type=float, default=60.0)
    Server(ap.parse_args()).run()


if __name__ == "__main__":
    main()
