"""The controller node's answer to each state it receives: the state's bytes (a raw
subscription: no message built in Python) into the compiled controller step
(:meth:`robotctl_ros.control.step.ControllerStep.answer`: the joints read by name, the
freshness and finiteness checks, the law, the safety layer, the command and its telemetry in one
call), then the command published and each outcome said: what the node around it does."""
from __future__ import annotations

import numpy as np
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from robotctl_ros.bag import cdr
from robotctl_ros.control.limits import beyond_message
from robotctl_ros.kernels.steps import (
    AGE_NS,
    COMMAND,
    FIRST,
    GAP_NS,
    MISMATCHES,
    ORIGIN_NS,
    REFERENCE,
    SIGNALS,
    STAMP_NS,
    TELEMETRY,
    Answer,
)
from robotctl_ros.nodes.conversions import StateError
from robotctl_ros.nodes.diagnostics import now_ns
from robotctl_ros.nodes.handover import Outlet
from robotctl_ros.nodes.intake import newest

NO_COMMAND = "no command sent"


class Responder:
    """What the controller node does with a state (``node``: its loop, intake, publishers,
    time origin, statistics)."""

    def __init__(self, node):
        self.node = node
        #: the last command published (serialized)
        self.command = b""

    def on_state(self, raw: bytes) -> None:
        node = self.node
        if not node.active:
            return
        start = now_ns()
        raw, dropped = newest(node.state_subscription, raw)
        node.superseded += dropped
        if "wrench" in node.loop.law.reads and not node.wrench_for(raw):
            return
        self.answer(raw, start)

    def answer(self, raw: bytes, start: int) -> None:
        """The step on ``raw`` and what follows from its outcome."""
        node = self.node
        now = node.intake.clock_ns(NO_COMMAND)
        if now is None:
            return
        step, data = node.loop.stepper, np.frombuffer(raw, np.uint8)
        self._retune(data)
        pub = node.pub_command          # (an outlet in the lockstep graph: its polled count)
        matched = pub.matched if isinstance(pub, Outlet) else pub.get_subscription_count()
        status = step.answer(data, now, matched)
        if status == Answer.NEW_NAMES:
            if not self._map_names(data):
                return
            status = step.answer(data, now, matched)
        if status == Answer.ANSWERED:
            self._answered(start)
        elif status == Answer.REPUBLISH:
            node.pub_command.publish(self.command)
        elif status != Answer.IGNORED:
            self._refused(status, raw)

    def _retune(self, data: np.ndarray) -> None:
        """Values changed while running take effect at this sample, before the law steps."""
        node = self.node
        live = node.live
        if not (live.pending or live.schedule.pending):
            return
        proto = node.loop.stepper.proto
        stamp = cdr.stamp_ns(data)
        origin = proto[ORIGIN_NS] if proto[ORIGIN_NS] >= 0 else stamp
        for values, new in live.due(round((stamp - origin) / node.loop.stepper.period_ns)):
            node.loop.adopt(new)
            live.took_effect(stamp, values)

    def _map_names(self, data: np.ndarray) -> bool:
        """A message of a name block not seen before: the joints found by name (refused if
        some are missing or named twice)."""
        node = self.node
        try:
            names = cdr.joint_state_names(data)
        except (ValueError, IndexError, UnicodeDecodeError):
            return True          # (MALFORMED on the next answer)
        try:
            node.intake.reader.check_names(names)
        except StateError as err:
            node.intake.refuse(f"{err}; {NO_COMMAND}")
            return False
        node.loop.stepper.map_names(data, names)
        return True

    def _answered(self, start: int) -> None:
        node, step = self.node, self.node.loop.stepper
        proto, box = step.proto, step.outbox
        self.command = box.message(COMMAND)
        node.pub_command.publish(self.command)
        if proto[TELEMETRY]:
            node.pub_reference.publish(box.message(REFERENCE))
            node.pub_signals.publish(box.message(SIGNALS))
        node.last_command = step.s["u"].copy()
        stamp = int(proto[STAMP_NS])
        if proto[GAP_NS] and node.throttle.due("gap"):
            node.get_logger().warning(
                f"joint_states: {proto[GAP_NS] * 1e-9:.6f} s since the last state answered, "
                f"period_s is {step.period_ns * 1e-9:g} s ({proto[MISMATCHES]} such gaps): "
                f"samples lost, or the driver runs at another rate")
        if proto[FIRST]:
            node.first_answer_age_ns = int(proto[AGE_NS])
            node.get_logger().info(f"time origin: the laws' t = 0 is the stamp {stamp} ns "
                                   f"({stamp * 1e-9:.6f} s) of the first sample answered")
        node.diagnostics.stats.sample(start, now_ns())
        if node.trajectories is not None:
            node.trajectories.after(stamp)

    def _refused(self, status: int, raw: bytes) -> None:
        """A state not answered, said (a state beyond a soft limit stops the controller)."""
        node, step = self.node, self.node.loop.stepper
        law, t = node.loop.law, (step.proto[STAMP_NS] - max(step.proto[ORIGIN_NS], 0)) * 1e-9
        if status == Answer.BEYOND_LIMITS:
            s = step.s
            why = beyond_message(int(step.law_status[0]), s["q_meas"], s["dq_meas"],
                                 node.loop.pc, node.loop.joint_names)
            node.stop_at_limit(f"{why} at t = {t:.6f} s")
        elif status == Answer.LAW_REFUSED:
            node.law_refused += 1
            node.last_law_refusal = f"law '{law.kind}' at t = {t:.6f} s: {step.failure(status)}"
            node.intake.refuse(f"{node.last_law_refusal}; {NO_COMMAND}")
        elif status == Answer.NON_FINITE_COMMAND:
            node.intake.refuse(f"law '{law.kind}' produced a non-finite command "
                               f"{step.s['u'].tolist()} at t = {t:.6f} s; not sent")
        elif status == Answer.UNMATCHED:
            node.unmatched()
        elif status in (Answer.STALE, Answer.FUTURE):
            node.intake.refuse(node.intake.age_problem(int(step.proto[STAMP_NS]),
                                                       int(step.proto[AGE_NS]), NO_COMMAND))
        else:
            node.intake.refuse(self._problem(status, raw))

    def _problem(self, status: int, raw: bytes) -> str:
        """Why a state that cannot be read was refused, in the reader's words."""
        reader = self.node.intake.reader
        try:
            msg = deserialize_message(raw, JointState)
            reader.read(msg)
            if status in (Answer.NO_EFFORT, Answer.NON_FINITE_EFFORT):
                reader.effort(msg)
        except StateError as err:
            return f"{err}; {NO_COMMAND}"
        except Exception as err:   # noqa: BLE001 - (what rclpy cannot decode)
            return f"joint_states: not a sensor_msgs/JointState ({err}); {NO_COMMAND}"
        return f"joint_states: {Answer(status).name.lower()}; {NO_COMMAND}"
