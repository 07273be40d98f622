"""The generic plant node: any registered plant, lockstep or realtime.

Publishes ``joint_states`` (what sensors measure; effort = the command applied over the period
that ended at the stamp; no velocity if the plant has no rate sensors),
``ground_truth/joint_states``, ``wrench``, ``/clock``, ``robot_markers`` (the arm drawn,
:mod:`robotctl_ros.visual.markers`: a frame per ``markers.rate_hz`` of sample time, completed by
the controller's ``reference`` of that sample) and, for plants with extra outputs,
``plant/outputs`` (JointState: names = output labels, position = values); subscribes to
``commands/<effort|voltage>`` (std_msgs/Float64MultiArray in the plant's ``joint_names`` order,
the ros2_control forward-command convention; a command whose ``layout.dim[0].label`` lists the
joints in another order is refused, naming both orders).

The protocol (docs/protocol.md: lockstep pairing, one command per published state in
realtime, the watchdog, one commander) is the pure parts of :mod:`plant_sim.protocol`; this
node wires them to topics and clocks.

Loop statistics (``/diagnostics``, :mod:`robotctl_ros.nodes.diagnostics`): per sample the
work of the command callback (lockstep) or the tick (realtime), and the latency from publishing
a sample to receiving its command.

Realtime: :class:`robotctl_ros.nodes.plant_realtime.RealtimeMode` (deadlines, the held
command, the watchdog, the overload stop, wall-clock stamps); ``realtime.priority`` /
``realtime.lock_memory`` request SCHED_FIFO and mlockall, and the log says what was granted.

A state that leaves the finite numbers stops the run with an error.

Faults (``faults.*``, :mod:`plant_sim.faults`): measurement noise and quantisation and actuator
saturation in the simulator; dropped and delayed ``joint_states`` and lost commands here
(realtime only), each counted (``dropped``, ``delayed``, ``lost``) and said once in the log.
"""
from __future__ import annotations

import time
from functools import partial

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from plant_sim.protocol import (
    CommandCount,
    CommanderLock,
    LockstepPairing,
    MessageFaults,
    RealtimeCommands,
    Watchdog,
)
from plant_sim.simulator import (
    CommandError,
    PlantDiverged,
    Simulator,
    check_command,
    command_label,
    parse_plant_node,
)
from robotctl_ros.bag import cdr
from robotctl_ros.bag.sample import plant_messages
from robotctl_ros.nodes.conversions import QOS_DEPTH, command_publishers
from robotctl_ros.nodes.diagnostics import LoopDiagnostics, now_ns, set_up_realtime
from robotctl_ros.nodes.handover import Handover, publisher
from robotctl_ros.nodes.marker_output import MarkerOutput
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
from robotctl_ros.sampling import n_samples, seconds
from robotctl_ros.scenario import PLANT_NODE, ROS_BUILTIN

RESEND_S = 0.25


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

        def advertise(msg_type, topic):
            return publisher(self, handover, msg_type, topic, QOS_DEPTH)
        flat, events = split_schedule(override_values(self), PLANT_NODE)
        self.params, plant = parse_plant_node(flat, self.get_name(), ROS_BUILTIN)
        declare_validated(self, self.params)
        declare_section(self, "plant", plant.kind, plant.params, partial(is_live, PLANT_NODE))
        self.plant = plant
        self.sim = Simulator(plant, self.params)
        self.n_total = (n_samples(self.params.duration_s, self.params.period_s)
                        if self.params.duration_s > 0 else 0)  # 0: run until stopped
        self.command_topic = f"commands/{plant.input_kind}"
        self.pub_state = advertise(JointState, "joint_states")
        self.pub_truth = advertise(JointState, "ground_truth/joint_states")
        self.pub_wrench = advertise(WrenchStamped, "wrench")
        realtime = self.params.mode == "realtime"
        tele = self.params.telemetry
        self._truth_every = tele.truth_every if realtime else 1
        self._wrench_every = tele.wrench_every if realtime else 1
        self.pub_clock = (None if realtime and not tele.sim_clock else
                          advertise(ClockMsg, "/clock"))
        self.pub_outputs = (advertise(JointState, "plant/outputs")
                            if plant.output_labels else None)
        self._telemetry_pubs = {"wrench": self.pub_wrench, "ground_truth/joint_states":
                            self.pub_truth, "plant/outputs": self.pub_outputs,
                            "/clock": self.pub_clock}
        self.commander = CommanderLock()
        self._sub_command = self.create_subscription(
            Float64MultiArray, self.command_topic, self._on_command, QOS_DEPTH,
            event_callbacks=SubscriptionEventCallbacks(
                matched=lambda _info: self.check_publishers()))
        self.markers = MarkerOutput(self, plant, self.params.markers, self.sim.period_ns,
                                    handover)
        self.live = LiveParameters(self, PLANT_NODE, flat, self._retuned, self.params.period_s,
                                   events)
        self.started = False
        self.done = False
        self.failure = ""   # why the run stopped early (a diverging state), if it did
        self.rejected = 0
        self.throttle = Throttle()      # (per-sample log lines: once a second per kind)
        self.command_publishers = 0
        self.last_rejection = ""
        # the protocol's pure parts (plant_sim.protocol)
        self.pairing = LockstepPairing(round(RESEND_S * 1e9))
        self.commands = CommandCount()           # realtime: one command per published state
        self.watchdog = Watchdog(self.params.command_timeout_s, self.params.safe_command)
        self.message_faults = MessageFaults(self.sim.faults)
        self.held = RealtimeCommands(plant.n, self.commands, self.watchdog,
                                     self.message_faults, self.command_topic)
        self._out = cdr.Templates()      # the messages, serialized from templates
        self.sent_at_ns = 0   # monotonic time the current sample was published
        self.diagnostics = LoopDiagnostics(self, "sample", self.params.period_s,
                                           status=self.status)
        set_up_realtime(self, self.params.realtime)
        #: the realtime mode (None in lockstep), and what ``run_node`` drives it by
        self.realtime = RealtimeMode(self, deadline_driven) if realtime else None
        self.deadline_driven = realtime and deadline_driven
        if realtime:
            self.deadline, self.answered = self.realtime.deadline, self.realtime.answered
            self.realtime_tick = self.realtime.tick
        else:
            steady = Clock(clock_type=ClockType.STEADY_TIME)  # the plant: the sim-time source
            self.create_timer(RESEND_S / 5, self._lockstep_watch, clock=steady)
        self.get_logger().info(
            f"plant '{plant.kind}' ({self.params.mode}, {1 / self.params.period_s:.0f} Hz, "
            f"{self.params.substeps} RK4 substeps), input {self.command_topic}; actuator "
            f"limits: " + (f"{self.sim.limit.tolist()} (saturated samples counted)"
                           if self.sim.saturates else "none (limits.effort not set)"))

    def _retuned(self, flat: dict):
        """The plant of changed values (a step in the true plant), checked to fit the state
        reached, or a ParameterError."""
        plant = parse_plant_node(flat, self.get_name(), ROS_BUILTIN)[1]
        if plant.initial_state().size != self.sim.x.size:
            raise ParameterError("plant", "these values change the plant state's size: they "
                                 "cannot change while it runs")
        return plant

    # -- publishing -----------------------------------------------------------------------
    def publish_sample(self) -> None:
        """Sample k: the controller's inputs first (joint_states, then the wrench), then the
        telemetry (ground truth, outputs, /clock), each at its rate in realtime."""
        sim = self.sim
        t_ns, k = sim.t_ns, sim.k
        stamp = self.realtime.stamp(t_ns) if self.realtime is not None else t_ns
        for values, new in self.live.due(k):      # changed values, from sample k on
            sim.adopt(new)
            self.plant = new
            self.markers.adopt(new)
            self.live.took_effect(stamp, values)
        plant = self.plant
        for topic, data in plant_messages(
                self._out, plant, t_ns, stamp, sim.x, sim.u_applied, *sim.measure(),
                wrench=bool(self._wrench_every) and k % self._wrench_every == 0,
                truth=bool(self._truth_every) and k % self._truth_every == 0,
                clock=self.pub_clock is not None, work=sim.work):
            if topic == "joint_states":
                self._publish_state(data)
            else:
                self._telemetry_pubs[topic].publish(data)
        if self.markers.due(k):
            self.markers.sample(k, stamp, sim.x[:plant.n].copy(),
                                plant.wrench(seconds(t_ns), sim.x, sim.work))

    def _publish_state(self, state: bytes) -> None:
        """joint_states of the sample (or of a delayed one), message faults applied."""
        sim, faults = self.sim, self.message_faults
        fault = faults.state()
        if fault == "dropped":
            self.say_fault(faults.dropped, "dropped", "a joint_states sample dropped")
        elif fault == "delayed":
            faults.hold(sim.k, state)
            self.say_fault(faults.delayed, "delayed", f"joint_states published "
                            f"{faults.faults.p.delay_samples} samples late")
        else:
            self.pub_state.publish(state)
            self.commands.state_published()
        for late in faults.due(sim.k):
            self.pub_state.publish(late)
            self.commands.state_published()
        self.sent_at_ns = now_ns()
        self.pairing.sent(self.sent_at_ns)

    def status(self) -> dict[str, str]:
        """Refusals and faults for /diagnostics, beside the loop statistics."""
        return {"rejected": str(self.rejected), "unsolicited": str(self.pairing.unsolicited),
                "flooded": str(self.commands.flooded),
                "command_publishers": str(self.command_publishers),
                "watchdog_trips": str(self.watchdog.trips),
                "saturated": str(self.sim.saturated), "failure": self.failure or "none"}

    def say_fault(self, count: int, counter: str, what: str) -> None:
        if count == 1:
            self.get_logger().warning(f"fault injection: {what} (counted in '{counter}')")

    def finished(self) -> bool:
        return self.n_total > 0 and self.sim.k >= self.n_total

    # -- lockstep ---------------------------------------------------------------------------
    def start(self) -> None:
        """Publish sample 0 (lockstep) or begin ticking (realtime)."""
        if self.started:
            return
        self.started = True
        if self.params.mode == "lockstep":
            self.publish_sample()

    def controller_connected(self) -> bool:
        """A command publisher and a joint_states reader (controller or observer) exist."""
        return self.count_publishers(self._sub_command.topic_name) > 0 and \
            self.pub_state.get_subscription_count() > 0

    @property
    def command_topic_name(self) -> str:
        """The command topic's resolved name."""
        return self._sub_command.topic_name

    def check_publishers(self) -> int:
        """One commander (:class:`plant_sim.protocol.CommanderLock`), checked whenever a
        publisher is matched or unmatched (and in realtime every GUARD_S): a second publisher
        on the command topic stops the run (the safe command applied), said once naming its
        node."""
        publishers = command_publishers(self, self._sub_command.topic_name)
        self.command_publishers = len(publishers)
        verdict = self.commander.update(publishers, time.monotonic(), self.watchdog.tripped)
        if verdict is not None:
            self.commander_verdict(*verdict)
        return self.command_publishers

    def commander_verdict(self, what: str, line: str) -> None:
        """A handover said; a second commander stops the run with the safe command."""
        if what == "handover":
            self.get_logger().warning(f"{self.command_topic}: {line}")
        elif not self.done:
            self.held.apply_safe()
            self.stop(f"{self.command_topic}: {line}; the safe command "
                       f"'{self.params.safe_command}' {self.held.u_hold.tolist()} applied and the "
                       f"run stopped at sample {self.sim.k} (commands carry no sender here: "
                       f"with two senders none can be trusted)")

    def stop(self, failure: str) -> None:
        """The run ends with the error (logged; the node's process exits 1)."""
        self.failure = failure
        self.done = True
        self.get_logger().error(failure)

    def _lockstep_watch(self) -> None:
        self.check_publishers()
        if not self.started:
            if self.params.autostart and self.controller_connected():
                self.start()
        elif self.pairing.resend_due(now_ns()):
            self.publish_sample()

    def _on_command(self, msg: Float64MultiArray) -> None:
        start = now_ns()
        if self.failure:    # stopped on an error: nothing more reaches the arm
            return
        try:
            u = check_command(msg.data, self.plant.joint_names, self.command_topic,
                              self.plant.actuated, command_label(msg.layout))
        except CommandError as err:
            self.rejected += 1
            self.last_rejection = str(err)
            if self.throttle.due("rejected"):
                self.get_logger().error(str(err))
            return
        self.commander.command()
        if self.realtime is not None:
            self.realtime.command(u, start)
        else:
            self._lockstep_command(u, start)

    def _lockstep_command(self, u: np.ndarray, start: int) -> None:
        """Lockstep: the command answers the outstanding sample; the next one is published."""
        if not self.pairing.answer():
            if self.throttle.due("unsolicited"):
                self.get_logger().warning(f"{self.command_topic}: command with no outstanding "
                                          f"sample refused")
            return
        latency = start - self.sent_at_ns  # sample k published -> its command back
        if not self.advance(u):
            return
        if self.finished():
            self.done = True
        else:
            self.publish_sample()
        self.diagnostics.stats.sample(start, now_ns(), latency)

    def advance(self, u: np.ndarray) -> bool:
        """Integrate one period; a diverging state ends the run with the error (``failure``,
        logged; the node's process exits 1) instead of publishing non-finite states."""
        try:
            self.sim.advance(u)
        except PlantDiverged as err:
            self.failure = str(err)
            self.done = True
            self.get_logger().error(self.failure)
            return False
        return True


def main(args=None) -> None:
    run_node(partial(PlantNode, deadline_driven=True), args)
