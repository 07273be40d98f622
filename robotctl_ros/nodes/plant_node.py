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

Realtime: ticks on absolute deadlines (:class:`robotctl_ros.realtime.DeadlineLoop`). Started by
``main`` (``ros2 run``), the node's own loop sleeps/services I/O until just before each
deadline and busy-waits the rest (``realtime.spin_us``); hosted in another executor (tests, the
in-process runner) an rclpy timer wakes it and the same deadline accounting applies. Lateness,
deadline misses and skipped deadlines go to ``/diagnostics``; ``realtime.priority`` /
``realtime.lock_memory`` request SCHED_FIFO and mlockall, and the log says what was granted.

A state that leaves the finite numbers stops the run with an error.

Faults (``faults.*``, :mod:`plant_sim.faults`): measurement noise and quantisation and actuator
saturation in the simulator; dropped and delayed ``joint_states`` and lost commands here
(realtime only), each counted (``dropped``, ``delayed``, ``lost``) and said once in the log.
"""
from __future__ import annotations

import gc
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
    n_samples,
    parse_plant_node,
    seconds,
)
from robotctl_ros.bag import cdr
from robotctl_ros.bag.sample import plant_messages
from robotctl_ros.nodes.conversions import QOS_DEPTH, command_publishers
from robotctl_ros.nodes.diagnostics import LoopDiagnostics, now_ns, set_up_realtime
from robotctl_ros.nodes.marker_output import MarkerOutput
from robotctl_ros.nodes.ros_params import (
    LiveParameters,
    declare_section,
    declare_validated,
    override_values,
)
from robotctl_ros.nodes.spin import run_node
from robotctl_ros.params import ParameterError
from robotctl_ros.realtime import DeadlineLoop, OverloadGuard, Settling
from robotctl_ros.retune import is_live, split_schedule
from robotctl_ros.scenario import PLANT_NODE, ROS_BUILTIN

RESEND_S = 0.25
SETTLE_S = 0.5
GUARD_S = 0.5   # realtime: how often the command topic's publishers are checked besides the
#                 matched events


class PlantNode(Node):
    def __init__(self, deadline_driven: bool = False, **node_kwargs):
        """``deadline_driven``: realtime ticks come from the caller's :meth:`realtime_tick`
        after ``self.deadline.wait`` (``main``), not from an rclpy timer."""
        node_kwargs.setdefault("node_name", PLANT_NODE)
        super().__init__(**node_kwargs)
        flat, events = split_schedule(override_values(self), PLANT_NODE)
        self.params, plant = parse_plant_node(flat, self.get_name(), ROS_BUILTIN)
        declare_validated(self, self.params)
        declare_section(self, "plant", plant.kind, plant.params, partial(is_live, PLANT_NODE))
        self.plant = plant
        self.sim = Simulator(plant, self.params)
        self.n_total = (n_samples(self.params.duration_s, self.params.period_s)
                        if self.params.duration_s > 0 else 0)  # 0: run until stopped
        self.command_topic = f"commands/{plant.input_kind}"
        self.pub_state = self.create_publisher(JointState, "joint_states", QOS_DEPTH)
        self.pub_truth = self.create_publisher(JointState, "ground_truth/joint_states",
                                               QOS_DEPTH)
        self.pub_wrench = self.create_publisher(WrenchStamped, "wrench", QOS_DEPTH)
        realtime = self.params.mode == "realtime"
        tele = self.params.telemetry
        self._truth_every = tele.truth_every if realtime else 1
        self._wrench_every = tele.wrench_every if realtime else 1
        #: the stamp of sample 0: 0 on the simulated clock (/clock published), else the wall
        #: clock at the first realtime tick, as a hardware driver stamps its samples
        self._epoch_ns = 0
        self._wall_stamps = realtime and not tele.sim_clock
        #: wall-clock stamps: deadlines skipped before sample 0 (they are not the run's)
        self._skipped_at_start = 0
        self.pub_clock = (None if self._wall_stamps else
                          self.create_publisher(ClockMsg, "/clock", QOS_DEPTH))
        self.pub_outputs = (self.create_publisher(JointState, "plant/outputs", QOS_DEPTH)
                            if plant.output_labels else None)
        self._telemetry_pubs = {"wrench": self.pub_wrench, "ground_truth/joint_states":
                            self.pub_truth, "plant/outputs": self.pub_outputs,
                            "/clock": self.pub_clock}
        self.commander = CommanderLock()
        self._sub_command = self.create_subscription(
            Float64MultiArray, self.command_topic, self._on_command, QOS_DEPTH,
            event_callbacks=SubscriptionEventCallbacks(
                matched=lambda _info: self._check_publishers()))
        self.markers = MarkerOutput(self, plant, self.params.markers, self.sim.period_ns)
        self.live = LiveParameters(self, PLANT_NODE, flat, self._retuned, self.params.period_s,
                                   events)
        self.started = False
        self.done = False
        self.failure = ""   # why the run stopped early (a diverging state), if it did
        self.rejected = 0
        self.command_publishers = 0
        self.last_rejection = ""
        # the protocol's pure parts (plant_sim.protocol)
        self.pairing = LockstepPairing(round(RESEND_S * 1e9))
        self.commands = CommandCount()           # realtime: one command per published state
        self.watchdog = Watchdog(self.params.command_timeout_s, self.params.safe_command)
        self.message_faults = MessageFaults(self.sim.faults)
        self.held = RealtimeCommands(plant.n, self.commands, self.watchdog,
                                     self.message_faults, self.command_topic)
        self._settling = Settling(SETTLE_S)
        self._out = cdr.Templates()      # the messages, serialized from templates
        self._sent_at_ns = 0  # monotonic time the current sample was published
        self._latency_ns: int | None = None  # realtime: last sample -> command round trip
        self.diagnostics = LoopDiagnostics(self, "sample", self.params.period_s,
                                           status=self.status)
        rt = self.params.realtime
        self.deadline = DeadlineLoop(self.sim.period_ns, round(rt.spin_us * 1000))
        self.guard = OverloadGuard(f"{self.get_name()}: realtime loop", self.sim.period_ns, rt)
        self.deadline_driven = deadline_driven and self.params.mode == "realtime"
        set_up_realtime(self, rt)
        steady = Clock(clock_type=ClockType.STEADY_TIME)  # the plant is the sim-time source
        if self.params.mode == "lockstep":
            self.create_timer(RESEND_S / 5, self._lockstep_watch, clock=steady)
        else:
            self.create_timer(GUARD_S, self._check_publishers, clock=steady)
            if not self.deadline_driven:
                self.create_timer(self.params.period_s,
                                  lambda: self.realtime_tick(self.deadline.tick()), clock=steady)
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
    def _publish_sample(self) -> None:
        """Sample k: the controller's inputs first (joint_states, then the wrench), then the
        telemetry (ground truth, outputs, /clock), each at its rate in realtime."""
        sim = self.sim
        t_ns, k = sim.t_ns, sim.k
        stamp = self._epoch_ns + t_ns
        if self._wall_stamps:      # the deadline's wall time: skipped deadlines passed too
            stamp += (self.deadline.skipped - self._skipped_at_start) * sim.period_ns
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
                clock=self.pub_clock is not None):
            if topic == "joint_states":
                self._publish_state(data)
            else:
                self._telemetry_pubs[topic].publish(data)
        if self.markers.enabled:
            self.markers.sample(k, stamp, sim.x[:plant.n].copy(),
                                plant.wrench(seconds(t_ns), sim.x))

    def _publish_state(self, state: bytes) -> None:
        """joint_states of the sample (or of a delayed one), message faults applied."""
        sim, faults = self.sim, self.message_faults
        fault = faults.state()
        if fault == "dropped":
            self._say_fault(faults.dropped, "dropped", "a joint_states sample dropped")
        elif fault == "delayed":
            faults.hold(sim.k, state)
            self._say_fault(faults.delayed, "delayed", f"joint_states published "
                            f"{faults.faults.p.delay_samples} samples late")
        else:
            self.pub_state.publish(state)
            self.commands.state_published()
        for late in faults.due(sim.k):
            self.pub_state.publish(late)
            self.commands.state_published()
        self._sent_at_ns = now_ns()
        self.pairing.sent(self._sent_at_ns)

    def status(self) -> dict[str, str]:
        """Refusals and faults for /diagnostics, beside the loop statistics."""
        return {"rejected": str(self.rejected), "unsolicited": str(self.pairing.unsolicited),
                "flooded": str(self.commands.flooded),
                "command_publishers": str(self.command_publishers),
                "watchdog_trips": str(self.watchdog.trips),
                "saturated": str(self.sim.saturated), "failure": self.failure or "none"}

    def _say_fault(self, count: int, counter: str, what: str) -> None:
        if count == 1:
            self.get_logger().warning(f"fault injection: {what} (counted in '{counter}')")

    def _finished(self) -> bool:
        return self.n_total > 0 and self.sim.k >= self.n_total

    # -- lockstep ---------------------------------------------------------------------------
    def start(self) -> None:
        """Publish sample 0 (lockstep) or begin ticking (realtime)."""
        if self.started:
            return
        self.started = True
        if self.params.mode == "lockstep":
            self._publish_sample()

    def controller_connected(self) -> bool:
        """A command publisher and a joint_states reader (controller or observer) exist."""
        return self.count_publishers(self._sub_command.topic_name) > 0 and \
            self.pub_state.get_subscription_count() > 0

    def _check_publishers(self) -> int:
        """One commander (:class:`plant_sim.protocol.CommanderLock`), checked whenever a
        publisher is matched or unmatched and every GUARD_S: a second publisher on the command
        topic stops the run (the safe command applied), said once naming its node."""
        publishers = command_publishers(self, self._sub_command.topic_name)
        self.command_publishers = len(publishers)
        verdict = self.commander.update(publishers, time.monotonic(), self.watchdog.tripped)
        if verdict is not None:
            self._commander_verdict(*verdict)
        return self.command_publishers

    def _commander_verdict(self, what: str, line: str) -> None:
        """A handover said; a second commander stops the run with the safe command."""
        if what == "handover":
            self.get_logger().warning(f"{self.command_topic}: {line}")
        elif not self.done:
            self.held.apply_safe()
            self._stop(f"{self.command_topic}: {line}; the safe command "
                       f"'{self.params.safe_command}' {self.held.u_hold.tolist()} applied and the "
                       f"run stopped at sample {self.sim.k} (commands carry no sender here: "
                       f"with two senders none can be trusted)")

    def _stop(self, failure: str) -> None:
        """The run ends with the error (logged; the node's process exits 1)."""
        self.failure = failure
        self.done = True
        self.get_logger().error(failure)

    def _lockstep_watch(self) -> None:
        self._check_publishers()
        if not self.started:
            if self.params.autostart and self.controller_connected():
                self.start()
        elif self.pairing.resend_due(now_ns()):
            self._publish_sample()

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
            self.get_logger().error(str(err), throttle_duration_sec=1.0)
            return
        self.commander.command()
        if self.params.mode == "realtime":
            self._realtime_command(u, start)
        else:
            self._lockstep_command(u, start)

    def _lockstep_command(self, u: np.ndarray, start: int) -> None:
        """Lockstep: the command answers the outstanding sample; the next one is published."""
        if not self.pairing.answer():
            self.get_logger().warning(f"{self.command_topic}: command with no outstanding "
                                      f"sample refused", throttle_duration_sec=1.0)
            return
        latency = start - self._sent_at_ns  # sample k published -> its command back
        if not self._advance(u):
            return
        if self._finished():
            self.done = True
        else:
            self._publish_sample()
        self.diagnostics.stats.sample(start, now_ns(), latency)

    def _advance(self, u: np.ndarray) -> bool:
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

    # -- realtime ---------------------------------------------------------------------------
    def _realtime_command(self, u: np.ndarray, start: int) -> None:
        """Realtime: the command is held for the next ticks (:class:`RealtimeCommands`)."""
        verdict = self.held.receive(u, time.monotonic())
        if verdict is None or verdict[0] == "resumed":
            self._latency_ns = start - self._sent_at_ns
            if verdict is not None:
                self.get_logger().info(verdict[1])
        elif verdict[0] == "two_senders":
            self._commander_verdict("stop", verdict[1])
        elif verdict[0] == "refused":
            self.get_logger().error(verdict[1], throttle_duration_sec=1.0)
        else:
            self._say_fault(self.message_faults.lost, "lost", verdict[1])

    def _watchdog(self) -> None:
        """Realtime: no valid command for command_timeout_s -> the safe command, once said;
        released by the next valid command. (Before the first command the hold is 0.)"""
        line = self.held.check(time.monotonic())
        if line is not None:
            self.get_logger().error(line)

    def answered(self) -> bool:
        """Realtime: as many valid commands have arrived as states were published (commands
        carry no stamp, so this count is how a command is matched to its sample; a missing
        answer keeps it False, and the deadline loop then services I/O up to its busy-wait)."""
        return self.started and self.commands.answered

    def _readers_settled(self) -> bool:
        """``wait_for_subscribers``: the command publisher and the readers are matched, and
        have been for SETTLE_S (the readers' side of discovery completes later than ours; a
        sample sent before that is lost to them)."""
        wanted = self.params.wait_for_subscribers
        return not wanted or self._settling.update(
            self.count_publishers(self._sub_command.topic_name) > 0
            and self.pub_state.get_subscription_count() >= wanted)

    def realtime_tick(self, lateness_ns: int | None = None) -> None:
        """One realtime sample: advance with the held command, publish; ``lateness_ns``: how
        late this tick is behind its absolute deadline (a skipped deadline delays the simulated
        time, and is counted). Sustained misses (:class:`OverloadGuard`) stop the run with the
        safe command applied."""
        start = now_ns()
        if self.done:
            return
        if lateness_ns is not None and self.started and self._overloaded(lateness_ns):
            return
        self._watchdog()
        if not self.started:
            if not self.params.autostart or not self._readers_settled():
                return
            self.started = True
            if self._wall_stamps:
                self._epoch_ns = time.time_ns()
                self._skipped_at_start = self.deadline.skipped
            gc.freeze()          # what exists now is never collected: short gen-2 pauses
        elif not self._advance(self.held.u_hold):
            return
        if self._finished():
            self.done = True
            return
        self._publish_sample()
        stats = self.diagnostics.stats
        stats.sample(start, now_ns(), self._latency_ns, lateness_ns)
        stats.deadlines_skipped = self.deadline.skipped
        self._latency_ns = None

    def _overloaded(self, lateness_ns: int) -> bool:
        """The guard's verdict on this tick; tripped: the safe command, the failure said."""
        why = self.guard.update(lateness_ns)
        if not why:
            return False
        self.held.apply_safe()
        self._stop(f"{why}; the safe command '{self.params.safe_command}' "
                   f"{self.held.u_hold.tolist()} applied and the run stopped at sample "
                   f"{self.sim.k} (a failed run: lower the rate, or give the loop a core and "
                   f"SCHED_FIFO, docs/realtime.md)")
        return True


def main(args=None) -> None:
    run_node(partial(PlantNode, deadline_driven=True), args)
