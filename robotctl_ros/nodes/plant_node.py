"""The generic plant node: any registered plant, lockstep or realtime (the protocol:
docs/protocol.md; its pure parts :mod:`plant_sim.protocol`; the modes
:class:`~robotctl_ros.nodes.plant_lockstep.LockstepMode` and
:class:`~robotctl_ros.nodes.plant_realtime.RealtimeMode`).

Each sample is one compiled call (:meth:`plant_sim.simulator.Simulator.tick`: the period with
the command held, then the sensors and every message): ``joint_states`` (effort: the command
applied over the period that ended at the stamp) onto DDS, the control path; ``wrench``,
``ground_truth/joint_states``, ``plant/outputs``, ``/clock`` and ``robot_markers`` while a
subscription is matched, and with ``telemetry.ring`` to the recorder's ring in the same call.
The command's bytes are read by compiled code (a labelled other joint order refused). A state
leaving the finite numbers stops the run; message faults (``faults.*``) are counted.
"""
from __future__ import annotations

import time
from functools import partial

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState

from plant_sim.protocol import MessageFaults
from plant_sim.simulator import PlantDiverged, Simulator, parse_plant_node
from robotctl_ros.kernels.steps import CLOCK, JOINT_STATES, OUTPUTS, TRUTH, WRENCH
from robotctl_ros.nodes.command_intake import CommandIntake
from robotctl_ros.nodes.conversions import QOS_DEPTH
from robotctl_ros.nodes.diagnostics import LoopDiagnostics, now_ns, set_up_realtime
from robotctl_ros.nodes.handover import Handover, publisher
from robotctl_ros.nodes.marker_output import MarkerOutput
from robotctl_ros.nodes.outlets import open_ring, telemetry_publisher
from robotctl_ros.nodes.plant_lockstep import LockstepMode
from robotctl_ros.nodes.plant_realtime import RealtimeMode
from robotctl_ros.nodes.ros_params import (
    LiveParameters,
    declare_section,
    declare_validated,
    override_values,
)
from robotctl_ros.nodes.spin import run_node
from robotctl_ros.nodes.throttle import Throttle
from robotctl_ros.params import ParameterError
from robotctl_ros.retune import is_live, split_schedule
from robotctl_ros.sampling import n_samples
from robotctl_ros.scenario import PLANT_NODE, ROS_BUILTIN


class PlantNode(Node):
    def __init__(self, deadline_driven: bool = False, handover: Handover | None = None,
                 **node_kwargs):
        """``deadline_driven``: realtime ticks come from the caller's :meth:`realtime_tick`
        after ``self.deadline.wait`` (``main``), not from an rclpy timer. ``handover``: the
        in-process graph the samples are published into (:mod:`robotctl_ros.nodes.handover`)."""
        node_kwargs.setdefault("node_name", PLANT_NODE)
        super().__init__(**node_kwargs)
        if handover is not None:
            handover.join(self)
        flat, events = split_schedule(override_values(self), PLANT_NODE)
        self.params, plant = parse_plant_node(flat, self.get_name(), ROS_BUILTIN)
        declare_validated(self, self.params)
        declare_section(self, "plant", plant.kind, plant.params, partial(is_live, PLANT_NODE))
        self.sim = Simulator(plant, self.params)
        self.n_total = (n_samples(self.params.duration_s, self.params.period_s)
                        if self.params.duration_s > 0 else 0)  # 0: run until stopped
        realtime = self.params.mode == "realtime"
        self._advertise(handover, realtime)
        self.commands = CommandIntake(self, plant)
        self.markers = MarkerOutput(self, plant, self.params.markers, self.sim.period_ns,
                                    handover, draw=self.ring is None)
        self.live = LiveParameters(self, PLANT_NODE, flat, self._retuned, self.params.period_s,
                                   events, self.params.duration_s)
        self.started = self.done = False
        self.failure = ""   # why the run stopped early (a diverging state), if it did
        self.throttle = Throttle()      # (per-sample log lines: once a second per kind)
        self.message_faults = MessageFaults(self.sim.faults)
        self.sent_at_ns = 0   # monotonic time the current sample was published
        self.diagnostics = LoopDiagnostics(self, "sample", self.params.period_s,
                                           status=self.status)
        set_up_realtime(self, self.params.realtime)
        #: the mode: realtime (and what ``run_node`` drives it by), else lockstep
        self.realtime = RealtimeMode(self, deadline_driven) if realtime else None
        self.lockstep = None if realtime else LockstepMode(self)
        self.deadline_driven = realtime and deadline_driven
        if realtime:
            self.deadline, self.answered = self.realtime.deadline, self.realtime.answered
            self.realtime_tick = self.realtime.tick
        self.get_logger().info(
            f"plant '{plant.kind}' ({self.params.mode}, {1 / self.params.period_s:.0f} Hz, "
            f"{self.params.substeps} RK4 substeps), input {self.commands.topic}; "
            f"{self.sim.actuators()}")

    def _advertise(self, handover: Handover | None, realtime: bool) -> None:
        """joint_states (the control path) and the telemetry, each at its rate (realtime; in
        lockstep every sample), handed to the recorder's ring where there is one."""
        plant, tele = self.sim.plant, self.params.telemetry
        self.pub_state = publisher(self, handover, JointState, "joint_states", QOS_DEPTH)
        out = partial(telemetry_publisher, self, handover)
        clock = not realtime or tele.sim_clock
        pubs = {WRENCH: out(WrenchStamped, "wrench", QOS_DEPTH),
                TRUTH: out(JointState, "ground_truth/joint_states", QOS_DEPTH),
                OUTPUTS: plant.output_labels and out(JointState, "plant/outputs", QOS_DEPTH),
                CLOCK: out(ClockMsg, "/clock", QOS_DEPTH) if clock else None}
        self.telemetry = {m: p for m, p in pubs.items() if p}
        every = {WRENCH: tele.wrench_every, TRUTH: tele.truth_every,
                 OUTPUTS: tele.truth_every, CLOCK: 1} if realtime else {}
        self._every = {m: every.get(m, 1) for m in self.telemetry}
        self._due = np.zeros(5, np.bool_)
        self._due[[JOINT_STATES, *self.telemetry]] = True
        self.ring = open_ring(self, tele.ring, [self.pub_state, *self.telemetry.values()])
        if self.ring is not None:
            topics = [self.pub_state.topic_name] + [pubs[m].topic_name if pubs[m] else None
                                                    for m in (WRENCH, TRUTH, OUTPUTS, CLOCK)]
            self.sim.step.hand_off(self.ring, topics)

    def _retuned(self, flat: dict):
        """The plant of changed values (a step in the true plant), checked to fit the state
        reached, or a ParameterError."""
        plant = parse_plant_node(flat, self.get_name(), ROS_BUILTIN)[1]
        if plant.initial_state().size != self.sim.x.size:
            raise ParameterError("plant", "these values change the plant state's size: they "
                                 "cannot change while it runs")
        return plant

    # -- publishing -----------------------------------------------------------------------
    def publish_sample(self, u: np.ndarray | None = None) -> bool:
        """The next sample (after the period ending at it with ``u`` held; None: sample 0):
        one compiled call, then joint_states (message faults applied) and the telemetry due,
        each at its rate. False if the state diverged (the run then stops)."""
        sim = self.sim
        k = sim.k + (u is not None)
        stamp = self.realtime.stamp(k * sim.period_ns) if self.realtime is not None else \
            k * sim.period_ns
        live = self.live
        changes = live.due(k) if live.pending or live.schedule.pending else ()
        try:
            if changes and u is not None:       # (the period before k on the values before)
                sim.advance(u)
                u = None
            for values, new in changes:      # changed values, from sample k on
                sim.adopt(new)
                self.markers.adopt(new)
                self.live.took_effect(stamp, values)
            if self.realtime is not None:       # (lockstep: everything every sample)
                self._due[:] = False
                for m, every in self._every.items():
                    self._due[m] = bool(every) and k % every == 0
            fault = self.message_faults.state() if self.realtime is not None else None
            self._due[JOINT_STATES] = fault is None
            sim.tick(stamp, u, self._due, time.time_ns())
        except PlantDiverged as err:
            self.stop(str(err))
            return False
        self._publish_state(fault)
        box, inputs, resent = sim.step.outbox, [], self.lockstep is not None
        for m, pub in self.telemetry.items():
            matched = getattr(pub, "subscribers", True)
            if not self._due[m] or not (matched or (resent and m == WRENCH)):
                continue
            data = box.message(m)
            if matched:
                pub.publish(data)
            if resent and m == WRENCH:      # (a lockstep re-send carries it, matched or not)
                inputs.append((pub, data))
        if resent:
            self.lockstep.inputs = inputs
        if self.markers.due(k):
            self.markers.sample(k, stamp, sim.x[:sim.plant.n].copy(),
                                sim.step.s["wrench"].copy())
        return True

    def _publish_state(self, fault: str | None) -> None:
        """joint_states of the sample (or of a delayed one), message faults applied."""
        sim, faults = self.sim, self.message_faults
        state = sim.step.outbox.message(JOINT_STATES)
        if fault == "dropped":
            self.say_fault(faults.dropped, "dropped", "a joint_states sample dropped")
        elif fault == "delayed":
            faults.hold(sim.k, state)
            self.say_fault(faults.delayed, "delayed", f"joint_states published "
                           f"{faults.faults.p.delay_samples} samples late")
        else:
            self._send(state)
        for late in faults.due(sim.k):
            self._send(late)
            if self.ring is not None:
                self.ring.put(self.pub_state.topic_name, time.time_ns(), late)
        self.sent_at_ns = now_ns()
        if self.lockstep is not None:
            self.lockstep.pairing.sent(self.sent_at_ns)

    def _send(self, state: bytes) -> None:
        self.pub_state.publish(state)
        self.last_state = state
        self.commands.count.state_published()

    def status(self) -> dict[str, str]:
        """Refusals and faults for /diagnostics, beside the loop statistics."""
        unsolicited = self.lockstep.pairing.unsolicited if self.lockstep is not None else 0
        out = {**self.commands.status(), "unsolicited": str(unsolicited),
               "saturated": str(self.sim.saturated), "failure": self.failure or "none"}
        if self.ring is not None:
            out["telemetry_lost"] = str(self.ring.lost)
        first = self.realtime.watchdog_first_s if self.realtime is not None else None
        out["watchdog_first_s"] = "none" if first is None else f"{first:.3f}"
        return out

    def say_fault(self, count: int, counter: str, what: str) -> None:
        if count == 1:
            self.get_logger().warning(f"fault injection: {what} (counted in '{counter}')")

    def finished(self) -> bool:
        return self.n_total > 0 and self.sim.k >= self.n_total

    def last_sample(self) -> bool:
        """Whether the sample outstanding is the run's last (its period ends the run)."""
        return self.n_total > 0 and self.sim.k + 1 >= self.n_total

    @property
    def plant(self):
        """The plant simulated now (values changed while running included)."""
        return self.sim.plant

    def last_period(self, u: np.ndarray) -> None:
        """The run's last period integrated with ``u``, nothing more published (either mode)."""
        try:
            self.sim.advance(u)
        except PlantDiverged as err:
            return self.stop(str(err))
        self.done = True

    def stop(self, failure: str) -> None:
        """The run ends with the error (logged; the node's process exits 1)."""
        self.failure = failure
        self.done = True
        self.get_logger().error(failure)

    def start(self) -> None:
        """Publish sample 0 (lockstep) or begin ticking (realtime)."""
        if self.started:
            return
        self.started = True
        if self.params.mode == "lockstep":
            self.publish_sample()


def main(args=None) -> None:
    run_node(partial(PlantNode, deadline_driven=True), args)

