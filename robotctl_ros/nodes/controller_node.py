"""The generic controller node: hosts any registered control law (the protocol:
docs/protocol.md).

Subscribes to ``joint_states`` (joints matched by name: any publisher, simulator or driver;
its ``effort`` if the law reads it), to ``wrench`` if the law reads the contact force (the
sample of the state's stamp) and, for a ``trajectory`` reference, to ``~/joint_trajectory``
(:mod:`robotctl_ros.nodes.trajectory_topic`); each state's bytes go into the compiled
controller step, one call per sample (:mod:`robotctl_ros.nodes.answering`), which writes
``commands/<effort|voltage>`` (Float64MultiArray in ``joint_names`` order, labelled in
``layout.dim[0].label``: ros2_control's forward-command convention), ``reference`` (JointState:
q_d in position, q̇_d in velocity) and ``controller/state`` (JointState: the law's signals by
label), these two every ``telemetry_every`` answered samples, the command always first, headers
with the sample's stamp. With ``telemetry_ring`` (``robotctl run --mode realtime`` sets it) the
step also hands the command and the telemetry to the recorder's ring
(:mod:`robotctl_ros.bag.handoff`), the telemetry on DDS only while a subscription is matched.

A managed (lifecycle) node (:mod:`robotctl_ros.nodes.managed`): it commands only while active.
The laws' t = stamp - t0, t0 the stamp of the first sample answered after activation (logged, on
``/diagnostics`` as ``time_origin_ns``). Each stamp is answered once, always the newest state
(older ones queued behind it are dropped and counted: ``superseded``); a state that is stale,
from the future, unreadable or non-finite, or one the law cannot answer, is refused naming the
topic and the problem, and no command is sent for it; a state beyond a soft limit sends the
safe command and deactivates. QoS of every topic from the ``qos.*`` parameters.
"""
from __future__ import annotations

import gc
from functools import partial

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.duration import Duration
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from robotctl_ros.bag import cdr
from robotctl_ros.control.loop import ControlLoop, parse_controller_node
from robotctl_ros.control.protocol import WrenchPairing
from robotctl_ros.kernels.steps import MISMATCHES, ORIGIN_NS
from robotctl_ros.nodes.answering import Responder
from robotctl_ros.nodes.diagnostics import LoopDiagnostics, now_ns, set_up_realtime
from robotctl_ros.nodes.intake import Intake, IntakeNode
from robotctl_ros.nodes.outlets import open_ring
from robotctl_ros.nodes.ros_params import (
    LiveParameters,
    declare_section,
    declare_validated,
    override_values,
)
from robotctl_ros.nodes.throttle import Throttle
from robotctl_ros.nodes.trajectory_topic import TrajectoryTopic
from robotctl_ros.params import ParameterError
from robotctl_ros.retune import is_live, split_schedule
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
        self._declare()
        self.joint_names = self.loop.joint_names
        self.signal_labels = list(self.loop.signal_labels)
        self.intake = Intake(self, self.joint_names, self.loop.params.state_timeout_s,
                             ahead_s=self.loop.params.period_s)
        self.responder = Responder(self)
        self.wrench = WrenchPairing()
        #: states dropped unanswered because a newer one was already queued behind them
        self.superseded = 0
        self.throttle = Throttle()      # (per-sample warnings: once a second per kind)
        self.activations = 0
        #: why the controller last stopped itself at a soft limit ("" if it never did)
        self.limit_stop = ""
        #: samples the law refused (ControlLawError) and the last one's reason
        self.law_refused, self.last_law_refusal = 0, ""
        #: the age [ns] of the first state answered since activation (None: none yet)
        self.first_answer_age_ns: int | None = None
        #: the last command published [N·m / N or V], in joint_names order
        self.last_command = np.zeros(0)
        self._input_subs: list = []
        self.pub_command = self.pub_reference = self.pub_signals = self.ring = None
        self.trajectories: TrajectoryTopic | None = None
        self.diagnostics = LoopDiagnostics(self, "control", self.loop.params.period_s,
                                           status=self.status)
        set_up_realtime(self, self.loop.params.realtime)
        flat, events = split_schedule(override_values(self), CONTROLLER_NODE)
        self.live = LiveParameters(self, CONTROLLER_NODE, flat, self._retuned,
                                   self.loop.params.period_s, events)
        self.loop.warm_up()
        law, ref = self.loop.law, self.loop.reference
        self.get_logger().info(f"law '{law.kind}' on {list(self.joint_names)}, "
                               f"reference '{ref.kind}', output commands/{law.output}; "
                               f"limits: {self.loop.params.limits.summary()}; approach_s "
                               f"{self.loop.params.approach_s:g}")
        self.start(self.loop.params.autostart)

    def _declare(self) -> None:
        loop, live = self.loop, partial(is_live, CONTROLLER_NODE)
        declare_validated(self, loop.params, live=live)
        declare_section(self, "law", loop.law.kind, loop.law.params, live)
        declare_section(self, "reference", loop.reference.kind, loop.reference.params, live)
        if loop.model is not None:
            declare_section(self, "nominal", loop.model.kind, loop.model.p)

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
        law, qos = self.loop.law, self.loop.params.qos
        self.pub_command = self.advertise(Float64MultiArray, f"commands/{law.output}",
                                          qos.command, "qos.command.reliability")
        self.pub_reference = self.advertise(JointState, "reference", qos.telemetry,
                                            "qos.telemetry.reliability", telemetry=True)
        self.pub_signals = self.advertise(JointState, "controller/state", qos.telemetry,
                                          "qos.telemetry.reliability", telemetry=True)
        self.ring = open_ring(self, self.loop.params.telemetry_ring,
                              [self.pub_command, self.pub_reference, self.pub_signals])
        if self.ring is not None:
            self.loop.stepper.hand_off(self.ring, [p.topic_name for p in (
                self.pub_command, self.pub_reference, self.pub_signals)])
        self._input_subs = [self.subscribe(JointState, "joint_states",
                                           self.responder.on_state, qos.state,
                                           "qos.state.reliability", raw=True)]
        if "wrench" in law.reads:
            self._input_subs.append(self.subscribe(WrenchStamped, "wrench", self._on_wrench,
                                                   qos.state, "qos.state.reliability",
                                                   raw=True))
        if self.loop.trajectory is not None:
            self.trajectories = TrajectoryTopic(self)

    @property
    def state_subscription(self):
        return self._input_subs[0]

    def activate(self) -> None:
        self.loop.reset()
        gc.freeze()          # (what exists now is never scanned again: short collections)
        self.activations += 1
        self.first_answer_age_ns = None
        self.wrench.reset()

    @property
    def time_origin_ns(self) -> int | None:
        """The stamp of the first sample answered since activation: the laws' t = 0."""
        origin = int(self.loop.stepper.proto[ORIGIN_NS]) if self.loop is not None else -1
        return origin if origin >= 0 else None

    def deactivate(self) -> None:
        u = self.loop.law.safe_command()
        self.pub_command.publish(cdr.float64_multi_array(u, cdr.joint_label(self.joint_names)))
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
        if self.trajectories is not None:
            self.trajectories.close()
        self._input_subs, self.trajectories = [], None
        self.pub_command = self.pub_reference = self.pub_signals = None
        self.loop = None

    def status(self) -> dict[str, str]:
        out = super().status()
        out["time_origin_ns"] = "none" if self.time_origin_ns is None else str(self.time_origin_ns)
        out["period_mismatches"] = str(int(self.loop.stepper.proto[MISMATCHES]) if self.loop
                                       else 0)
        out["superseded"] = str(self.superseded)
        out["activations"] = str(self.activations)
        out["limited_samples"] = "none" if self.loop is None else str(
            self.loop.limited_samples)
        out["limit_stop"] = self.limit_stop or "none"
        out["law_refused"] = str(self.law_refused)
        out["last_law_refusal"] = self.last_law_refusal or "none"
        out["first_answer_age_us"] = ("none" if self.first_answer_age_ns is None else
                                      f"{self.first_answer_age_ns * 1e-3:.1f}")
        out["telemetry_every"] = str(self.loop.params.telemetry_every if self.loop else 1)
        if self.ring is not None:
            out["telemetry_lost"] = str(self.ring.lost)
        if self.trajectories is not None:
            out.update(self.trajectories.status())
        return out

    # -- per sample -------------------------------------------------------------------------
    def _on_wrench(self, raw: bytes) -> None:
        try:
            t_ns, wrench = cdr.wrench_of(raw)
        except ValueError as err:
            self.intake.refuse(f"wrench: {err}; no command sent")
            return
        waiting = self.wrench.wrench(t_ns, wrench)
        if waiting is not None and self.active and self.wrench_for(waiting):
            self.responder.answer(waiting, now_ns())

    def wrench_for(self, raw: bytes) -> bool:
        """The wrench of the state's stamp into the step (True), or the state waits for it
        (:class:`~robotctl_ros.control.protocol.WrenchPairing`)."""
        wrench, refusals = self.wrench.for_state(cdr.stamp_ns(raw), raw)
        for problem in refusals:
            self.intake.refuse(problem)
        if wrench is None:
            return False
        self.loop.stepper.s["wrench"][:] = wrench
        return True

    def unmatched(self) -> None:
        """A state that arrived while nothing is matched to the command topic: unanswered
        (and the law unstepped) until a re-send of it finds the plant listening."""
        if self.throttle.due("unmatched"):
            topic, law = self.pub_command.topic_name, self.loop.law
            self.get_logger().warning(
                f"{topic}: no subscriber matched yet; sample not answered (law '{law.kind}' "
                f"commands {law.output}: does the plant or driver take {topic}?)")

    def stop_at_limit(self, why: str) -> None:
        """A measured state beyond a soft limit: the safe command once (the deactivation's),
        deactivated, one line naming the joint, the value and the limit."""
        self.limit_stop = why
        self.get_logger().error(f"{why}: stopping (safe command, then inactive; activate "
                                f"again once the arm is back within its limits)")
        self.trigger_deactivate()
