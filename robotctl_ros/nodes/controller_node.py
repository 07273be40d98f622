"""The generic controller node: hosts any registered control law.

Subscribes to ``joint_states`` (matched by joint name, so any publisher - simulator or hardware
driver - will do; its ``effort`` too if the law reads it), and to ``wrench`` if the law reads
the contact force (the sample with the state's stamp is used). Per sample publishes
``commands/<effort|voltage>`` (Float64MultiArray, joint order), ``reference`` (JointState: the
desired coordinates used, q_d in position, q̇_d in velocity; joint names, or task coordinates
for a task-space reference) and ``controller/state`` (JointState whose ``name`` are signal
labels such as ``s.joint1`` and ``position`` their values: a stamped, labelled, numeric
standard message every ROS tool plots), these two every ``telemetry_every`` answered samples
(the command always first). Headers carry the sample's stamp.

A managed (lifecycle) node (:mod:`robotctl_ros.nodes.managed`): it commands only while active.
Time origin: the laws and the reference see t = stamp - t0, t0 the stamp of the first sample
answered after activation (in simulation sample 0 at 0 s, so t is the simulated time; on
hardware, wall-clock stamps from any epoch give the same trajectory); t0 is logged and on
``/diagnostics`` (``time_origin_ns``). QoS of every topic from the ``qos.*`` parameters.

Commands are in the controller's ``joint_names`` order, which must be the receiver's configured
order (ros2_control's forward-command convention: forward_command_controller reads the values in
the order of its ``joints`` parameter), whatever order ``joint_states`` lists the joints in and
whatever other joints it carries; ``layout.dim[0].label`` names them (``joint1,joint2,...``),
so plant_sim and the example driver refuse a command in another order. Each sample stamp is
answered once, and always the newest state received: states queued behind a newer one (a loop
that fell behind, a reactivation) are dropped unanswered and counted (``superseded`` on
``/diagnostics``);
a state that repeats or precedes the last stamp is not answered again, and one older than
``state_timeout_s`` on the node clock or with missing / non-finite values is refused with an
error naming the topic, and no command is sent for it; so is a sample where the law itself
cannot answer (:class:`ControlLawError`, e.g. a violated barrier). Discovery races: a sample
that arrives while no subscriber is matched to the command topic is left unanswered (the plant
re-sends it), and a re-send of the sample answered last gets the same command again (law not
stepped) only if a subscriber was matched after the answer, i.e. may have missed it; so no
command is lost and none is duplicated.
"""
from __future__ import annotations

from functools import partial

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.duration import Duration
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from robotctl_ros.bag import cdr
from robotctl_ros.control.base import ControlLawError
from robotctl_ros.control.limits import LimitExceeded
from robotctl_ros.control.loop import ControlLoop, parse_controller_node
from robotctl_ros.control.protocol import (
    Answering,
    Decimation,
    PeriodCheck,
    TimeOrigin,
    Verdict,
    WrenchPairing,
)
from robotctl_ros.nodes.conversions import StateError, stamp_ns
from robotctl_ros.nodes.diagnostics import LoopDiagnostics, now_ns, set_up_realtime
from robotctl_ros.nodes.intake import Intake, IntakeNode, newest
from robotctl_ros.nodes.ros_params import (
    LiveParameters,
    declare_section,
    declare_validated,
    override_values,
)
from robotctl_ros.nodes.throttle import Throttle
from robotctl_ros.params import ParameterError
from robotctl_ros.retune import is_live, split_schedule
from robotctl_ros.sampling import seconds
from robotctl_ros.scenario import CONTROLLER_NODE, ROS_BUILTIN

#: how long deactivation waits for reliable subscribers to acknowledge the safe command
SAFE_ACK_S = 0.2


class ControllerNode(IntakeNode):
    def __init__(self, law_kind: str | None = None, **node_kwargs):
        node_kwargs.setdefault("node_name", CONTROLLER_NODE)
        super().__init__(**node_kwargs)
        self._law_kind = law_kind
        self.live: LiveParameters | None = None
        self.loop: ControlLoop | None = self._parse()
        law, ref = self.loop.law, self.loop.reference
        live = partial(is_live, CONTROLLER_NODE)
        declare_validated(self, self.loop.params, live=live)
        declare_section(self, "law", law.kind, law.params, live)
        declare_section(self, "reference", ref.kind, ref.params, live)
        if self.loop.model is not None:
            declare_section(self, "nominal", self.loop.model.kind, self.loop.model.p)
        self.joint_names = self.loop.joint_names
        self.signal_labels = list(self.loop.signal_labels)
        self.intake = Intake(self, self.joint_names, self.loop.params.state_timeout_s)
        # the protocol's pure parts (robotctl_ros.control.protocol)
        self.origin = TimeOrigin()
        self.answering = Answering()
        self.wrench = WrenchPairing()
        self.period = PeriodCheck(round(self.loop.params.period_s * 1e9))
        self.telemetry = Decimation(self.loop.params.telemetry_every)
        #: states dropped unanswered because a newer one was already queued behind them
        self.superseded = 0
        self.throttle = Throttle()      # (per-sample warnings: once a second per kind)
        self.activations = 0
        #: why the controller last stopped itself at a soft limit ("" if it never did)
        self.limit_stop = ""
        #: the age [ns] on the node clock of the first state answered since the last
        #: activation (None: none answered yet): how far behind a reactivation starts
        self.first_answer_age_ns: int | None = None
        self._out = cdr.Templates()      # the messages, serialized from templates
        self._command = b""              # the last command published (serialized)
        #: the last command published [N·m / N or V], in joint_names order
        self.last_command = np.zeros(0)
        self._label = cdr.joint_label(self.joint_names)   # the command's layout label
        self._input_subs: list = []
        self.pub_command = self.pub_reference = self.pub_signals = None
        self.diagnostics = LoopDiagnostics(self, "control", self.loop.params.period_s,
                                           status=self.status)
        set_up_realtime(self, self.loop.params.realtime)
        flat, events = split_schedule(override_values(self), CONTROLLER_NODE)
        self.live = LiveParameters(self, CONTROLLER_NODE, flat, self._retuned,
                                   self.loop.params.period_s, events)
        self.get_logger().info(f"law '{law.kind}' on {list(self.joint_names)}, "
                               f"reference '{ref.kind}', output commands/{law.output}; "
                               f"limits: {self.loop.params.limits.summary()}; approach_s "
                               f"{self.loop.params.approach_s:g}")
        self.start(self.loop.params.autostart)

    def _parse(self, flat: dict | None = None) -> ControlLoop:
        """The validated parameters as a ready loop (one-off design work included): the
        node's overrides, or the values changed since (``live``)."""
        if flat is None:
            flat = self.live.flat if self.live is not None else override_values(self)
        return parse_controller_node(flat, self.get_name(), self._law_kind, ROS_BUILTIN)

    def _retuned(self, flat: dict) -> ControlLoop:
        """The loop of changed values, checked to fit the running one (same state size and
        signals), or a ParameterError."""
        new = self._parse(flat)
        if self.loop is not None and (new.law.state_size != self.loop.law.state_size or
                                      new.signal_labels != self.loop.signal_labels):
            raise ParameterError("law", "these values change the law state's size or its "
                                 "signals: they cannot change while it runs")
        return new

    # -- lifecycle --------------------------------------------------------------------------
    def configure(self) -> None:
        if self.loop is None:       # configured again after a cleanup: a fresh loop
            self.loop = self._parse()
            self.telemetry = Decimation(self.loop.params.telemetry_every)
        law, qos = self.loop.law, self.loop.params.qos
        self.pub_command = self.advertise(Float64MultiArray, f"commands/{law.output}",
                                          qos.command, "qos.command.reliability")
        self.pub_reference = self.advertise(JointState, "reference", qos.telemetry,
                                            "qos.telemetry.reliability")
        self.pub_signals = self.advertise(JointState, "controller/state", qos.telemetry,
                                          "qos.telemetry.reliability")
        self._input_subs = [self.subscribe(JointState, "joint_states", self._on_state,
                                           qos.state, "qos.state.reliability")]
        if "wrench" in law.reads:
            self._input_subs.append(self.subscribe(WrenchStamped, "wrench", self._on_wrench,
                                                   qos.state, "qos.state.reliability"))

    def activate(self) -> None:
        self.loop.reset()
        self.activations += 1
        self.first_answer_age_ns = None
        self.origin = TimeOrigin()
        self.answering = Answering()
        self.telemetry.answered = 0
        self.wrench.reset()

    @property
    def time_origin_ns(self) -> int | None:
        """The stamp of the first sample answered since activation: the laws' t = 0."""
        return self.origin.origin_ns

    @property
    def period_mismatches(self) -> int:
        return self.period.mismatches

    def deactivate(self) -> None:
        u = self.loop.law.safe_command()
        self.pub_command.publish(self._out.command(u, self._label))
        acked = self.pub_command.wait_for_all_acked(Duration(seconds=SAFE_ACK_S))
        self.get_logger().info(f"deactivated: safe command {u.tolist()} sent on "
                               f"{self.pub_command.topic_name}"
                               f"{'' if acked else f' (not acknowledged within {SAFE_ACK_S} s)'}"
                               f"; law state kept")

    def cleanup(self) -> None:
        for sub in self._input_subs:
            self.destroy_subscription(sub)
        for pub in (self.pub_command, self.pub_reference, self.pub_signals):
            self.destroy_publisher(pub)
        self._input_subs = []
        self.pub_command = self.pub_reference = self.pub_signals = None
        self.loop = None

    def status(self) -> dict[str, str]:
        out = super().status()
        out["time_origin_ns"] = "none" if self.time_origin_ns is None else str(self.time_origin_ns)
        out["period_mismatches"] = str(self.period_mismatches)
        out["superseded"] = str(self.superseded)
        out["activations"] = str(self.activations)
        out["limited_samples"] = "none" if self.loop is None else str(
            self.loop.limited_samples)
        out["limit_stop"] = self.limit_stop or "none"
        out["first_answer_age_us"] = ("none" if self.first_answer_age_ns is None else
                                      f"{self.first_answer_age_ns * 1e-3:.1f}")
        out["telemetry_every"] = str(self.telemetry.every)
        return out

    def _on_wrench(self, msg: WrenchStamped) -> None:
        f, tq = msg.wrench.force, msg.wrench.torque
        waiting = self.wrench.wrench(stamp_ns(msg.header.stamp),
                                     np.array([f.x, f.y, f.z, tq.x, tq.y, tq.z]))
        if waiting is not None:
            self._on_state(waiting)

    def _inputs(self, msg: JointState, t_ns: int):
        """(effort, wrench) for the law, as it needs them, or None: the effort of the state,
        the wrench of the state's stamp (:class:`~robotctl_ros.control.protocol.WrenchPairing`:
        the state waits for it)."""
        law = self.loop.law
        effort = wrench = None
        try:
            if "effort" in law.reads:
                effort = self.intake.reader.effort(msg)
        except StateError as err:
            self.intake.refuse(f"{err}; no command sent")
            return None
        if "wrench" in law.reads:
            wrench, refusals = self.wrench.for_state(t_ns, msg)
            for problem in refusals:
                self.intake.refuse(problem)
            if wrench is None:
                return None
        return effort, wrench

    def _stop_at_limit(self, why: str) -> None:
        """A measured state beyond a soft limit: the safe command once (the deactivation's),
        deactivated, one line naming the joint, the value and the limit."""
        self.limit_stop = why
        self.get_logger().error(f"{why}: stopping (safe command, then inactive; activate "
                                f"again once the arm is back within its limits)")
        self.trigger_deactivate()

    def _on_state(self, msg: JointState) -> None:
        if not self.active:
            return
        start = now_ns()
        msg, dropped = newest(self._input_subs[0], msg)
        self.superseded += dropped
        state = self.intake.read(msg, "no command sent")
        if state is None:
            return
        t_ns, q, dq = state
        matched = self.pub_command.get_subscription_count()
        verdict = self.answering.verdict(t_ns, matched)
        if verdict is Verdict.REPUBLISH:       # a re-send a new subscriber may have missed
            self.pub_command.publish(self._command)
        if verdict is not Verdict.ANSWER:
            return
        if not self.intake.fresh(t_ns, "no command sent"):
            return
        if matched == 0:
            # nobody would receive the command: leave the sample unanswered (and the law
            # unstepped) until a re-send of it finds the plant listening
            if self.throttle.due("unmatched"):
                self.get_logger().warning(
                    f"{self.pub_command.topic_name}: no subscriber matched yet; sample not "
                    f"answered (law '{self.loop.law.kind}' commands {self.loop.law.output}: "
                    f"does the plant or driver take {self.pub_command.topic_name}?)")
            return
        inputs = self._inputs(msg, t_ns)
        if inputs is None:
            return
        t = self.origin.t(t_ns)
        for values, new in self.live.due(round(t / self.loop.params.period_s)):
            self.loop.adopt(new)       # at this sample boundary, before the law steps
            self.live.took_effect(t_ns, values)
        try:
            out = self.loop.step(t, q, dq, *inputs)
        except LimitExceeded as err:
            self._stop_at_limit(f"{err} at t = {t:.6f} s")
            return
        except ControlLawError as err:
            self.intake.refuse(f"law '{self.loop.law.kind}' at t = {t:.6f} s: {err}; no "
                               f"command sent")
            return
        if not np.isfinite(out.u).all():
            self.intake.refuse(f"law '{self.loop.law.kind}' produced a non-finite command "
                               f"{out.u.tolist()} at t = {t:.6f} s; not sent")
            return
        gap = self.period.gap(self.answering.last_ns, t_ns)
        if gap is not None and self.throttle.due("gap"):
            self.get_logger().warning(
                f"joint_states: {gap * 1e-9:.6f} s since the last state answered, period_s "
                f"is {self.period.period_ns * 1e-9:g} s ({self.period.mismatches} such gaps): "
                f"samples lost, or the driver runs at another rate")
        if self.origin.set(t_ns):
            self.first_answer_age_ns = self.get_clock().now().nanoseconds - t_ns
            self.get_logger().info(f"time origin: the laws' t = 0 is the stamp {t_ns} ns "
                                   f"({seconds(t_ns):.6f} s) of the first sample answered")
        self.answering.answered(t_ns, matched)
        box = self._out
        self.last_command = out.u
        self._command = box.command(out.u, self._label)
        self.pub_command.publish(self._command)
        if self.telemetry.due():
            self.pub_reference.publish(box.joint_state(
                "reference", self.loop.reference_names, t_ns, out.desired.q, out.desired.dq))
            self.pub_signals.publish(box.joint_state("signals", self.signal_labels, t_ns,
                                                     out.signals))
        self.diagnostics.stats.sample(start, now_ns())
