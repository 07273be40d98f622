"""The plant node's realtime mode: ticks on absolute deadlines
(:class:`robotctl_ros.realtime.DeadlineLoop`), each advancing with the command held
(:class:`plant_sim.protocol.RealtimeCommands`) and publishing the next sample; the watchdog,
the overload stop (:class:`robotctl_ros.realtime.OverloadGuard`) and the wall-clock stamps of
a hardware driver. Started by ``main`` (``ros2 run``) the node's own loop waits for each
deadline (``deadline_driven``); hosted in another executor an rclpy timer wakes it and the
same deadline accounting applies. The lockstep mode is the plant node's own (one command per
outstanding sample, :class:`plant_sim.protocol.LockstepPairing`).
"""
from __future__ import annotations

import gc
import time

import numpy as np
from rclpy.clock import Clock, ClockType

from plant_sim.simulator import PlantDiverged
from robotctl_ros.kernels.steps import TRUTH
from robotctl_ros.nodes.diagnostics import now_ns
from robotctl_ros.realtime import DeadlineLoop, OverloadGuard, Settling

SETTLE_S = 0.5  # wait_for_subscribers: how long the readers must have been matched
GRAPH_S = 0.01  # how often a plant waiting for its readers asks the graph (not every tick)
SAY_WAITING_S = 5.0  # when a plant still waiting says what for
FIRST_ANSWER_S = 2.0  # how long the deadlines wait for sample 0's command (wait_for_first_command)
GUARD_S = 0.5   # how often the command topic's publishers are checked besides the matched
#                 events


class RealtimeMode:
    """The realtime ticks of one plant node (``node``: its simulator, publishing, protocol
    parts and diagnostics)."""

    def __init__(self, node, deadline_driven: bool):
        self.node = node
        p = node.params
        self.deadline = DeadlineLoop(node.sim.period_ns, round(p.realtime.spin_us * 1000))
        self.guard = OverloadGuard(f"{node.get_name()}: realtime loop", node.sim.period_ns,
                                   p.realtime)
        self.deadline_driven = deadline_driven
        self._settling = Settling(SETTLE_S)
        self._waiting_since = self._asked_at = None
        self._said = False
        #: wall-clock stamps (no /clock): sample 0 is stamped with the wall clock at the
        #: first tick, as a hardware driver stamps its samples
        self.wall_stamps = not p.telemetry.sim_clock
        self._epoch_ns = 0
        self._skipped_seen = 0          # deadlines skipped up to the last tick (integrated)
        self._integrated = 0            # the periods of skipped deadlines integrated
        #: while sample 0 awaits its command: when the deadlines start anyway (monotonic [s])
        self._first_answer_by: float | None = None
        self.latency_ns: int | None = None  # the last sample -> its command round trip
        #: the sample time [s] of the watchdog's first trip (None: it never tripped)
        self.watchdog_first_s: float | None = None
        self.held = node.commands.realtime(node.message_faults)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        node.create_timer(GUARD_S, node.commands.check_publishers, clock=steady)
        if not deadline_driven:
            node.create_timer(p.period_s, lambda: self.tick(self.deadline.tick()),
                              clock=steady)

    def stamp(self, t_ns: int) -> int:
        """The stamp of the sample at simulated time t_ns: on wall stamps, the deadline's wall
        time (the simulated time runs through skipped deadlines: :meth:`_catch_up`)."""
        return self._epoch_ns + t_ns if self.wall_stamps else t_ns

    def command(self, u: np.ndarray, start_ns: int) -> None:
        """A valid command: held for the next ticks, or refused, lost, or two senders."""
        node = self.node
        verdict = self.held.receive(u, time.monotonic())
        if verdict is None or verdict[0] == "resumed":
            self.latency_ns = start_ns - node.sent_at_ns
            if verdict is not None:
                node.get_logger().info(verdict[1])
        elif verdict[0] == "two_senders":
            node.commands.verdict("stop", verdict[1])
        elif verdict[0] == "refused":
            if node.throttle.due("refused"):
                node.get_logger().error(verdict[1])
        else:
            node.say_fault(node.message_faults.lost, "lost", verdict[1])

    @property
    def periods_skipped(self) -> int:
        """The periods of deadlines skipped since the run's clock started that were integrated
        with the command held, no sample published for them (a deadline skipped as the run
        stops, never integrated, is not one)."""
        return self._integrated

    def answered(self) -> bool:
        """As many valid commands have arrived as states were published (commands carry no
        stamp, so this count is how a command is matched to its sample; a missing answer keeps
        it False, and the deadline loop then services I/O up to its busy-wait)."""
        return self.node.started and self.node.commands.count.answered

    def tick(self, lateness_ns: int | None = None) -> None:
        """One sample: advance with the held command, publish; ``lateness_ns``: how late this
        tick is behind its absolute deadline (the periods of skipped deadlines are integrated
        first, and counted). Sustained misses stop the run with the safe command applied."""
        node = self.node
        start = now_ns()
        if node.done or (lateness_ns is not None and node.started
                         and self._first_answer_by is None and self._overloaded(lateness_ns)):
            return
        self._watchdog()
        if not node.started:
            published = self._start()
        elif self._first_answer_by is not None:
            published = self._first_answered()
        else:
            published = self._next_sample()
        stats = node.diagnostics.stats
        stats.deadlines_skipped = self.periods_skipped   # (the last tick's catch-up included)
        if published:
            stats.sample(start, now_ns(), self.latency_ns, lateness_ns)
            self.latency_ns = None

    def _watchdog(self) -> None:
        line = self.held.check(time.monotonic())     # the watchdog, said once
        if line is not None:
            self.node.get_logger().error(line)
            if self.watchdog_first_s is None:
                self.watchdog_first_s = self.node.sim.k * self.node.sim.period_ns * 1e-9

    def _start(self) -> bool:
        """Sample 0, once the readers are there (``wait_for_subscribers``); the deadlines then
        wait for its command, where asked (``wait_for_first_command``, :meth:`_first_answered`)."""
        node = self.node
        if not node.params.autostart or not self._readers_settled():
            return False
        node.started = True
        if self.wall_stamps:
            self._epoch_ns = time.time_ns()
        gc.freeze()          # what exists now is never collected: short gen-2 pauses
        if node.params.wait_for_first_command:
            self._first_answer_by = time.monotonic() + FIRST_ANSWER_S
        self._skipped_seen = self.deadline.skipped
        return node.publish_sample()

    def _first_answered(self) -> bool:
        """Whether sample 0's command has come (or FIRST_ANSWER_S passed): then the deadlines
        start afresh from now, so the first period is integrated with the first command, as
        offline (the first message on each topic costs milliseconds: a clock started before
        it would hold zero effort over the first periods while the arm falls). Nothing is
        published here; the periods waited are not the run's."""
        if not self.node.commands.count.answered and time.monotonic() < self._first_answer_by:
            return False
        self._first_answer_by = None
        self.deadline.restart()
        self._skipped_seen = self.deadline.skipped
        return False

    def _next_sample(self) -> bool:
        """The period ending now (after those of skipped deadlines) with the command held,
        then the next sample published (the last period: integrated only)."""
        node = self.node
        if not self._catch_up():
            return False
        if node.last_sample():
            self.node.last_period(self.held.u_hold)
            return False
        return node.publish_sample(self.held.u_hold)

    def _catch_up(self) -> bool:
        """The periods of the deadlines skipped since the last tick, integrated with the held
        command: the simulated arm moves on while the loop stalls, as a real one does, so the
        sample published next is the one its stamp names (its reference time the controller's
        too). False if the state diverged (the run then stops)."""
        node = self.node
        passed, self._skipped_seen = self.deadline.skipped - self._skipped_seen, \
            self.deadline.skipped
        try:
            for _ in range(passed):
                if node.last_sample():
                    break
                node.sim.advance(self.held.u_hold)
                self._integrated += 1
        except PlantDiverged as err:
            node.stop(str(err))
            return False
        return True

    def _readers_settled(self) -> bool:
        """``wait_for_subscribers``: the command publisher and the readers (of joint_states
        and the ground truth: the controller reads one of them) are matched, and the recorder
        listens on the ring, where there is one, and have been for SETTLE_S (the readers' side
        of discovery completes later than ours; a sample sent before that is lost to them).
        The graph is asked every GRAPH_S; what is missing is said once after SAY_WAITING_S."""
        wanted = self.node.params.wait_for_subscribers
        if not wanted:
            return True
        now = time.monotonic()
        if self._asked_at is not None and now - self._asked_at < GRAPH_S:
            return False
        self._asked_at = now
        missing = self._missing(wanted)
        if self._waiting_since is None:
            self._waiting_since = now
        elif missing and not self._said and now - self._waiting_since >= SAY_WAITING_S:
            self.node.get_logger().warning(f"not started after {SAY_WAITING_S:g} s: waiting "
                                           f"for {missing}")
            self._said = True
        return self._settling.update(not missing)

    def _missing(self, wanted: int) -> str:
        """What the start still waits for ("" once everything is matched)."""
        node = self.node
        readers = [node.pub_state] + [p for m, p in node.telemetry.items() if m == TRUTH]
        count = sum(p.get_subscription_count() for p in readers)
        missing = []
        if node.count_publishers(node.commands.topic_name) == 0:
            missing.append(f"a publisher of {node.commands.topic_name}")
        if count < wanted:
            missing.append(f"{wanted} subscribers of {' or '.join(p.topic_name for p in readers)}"
                           f" ({count} matched)")
        if node.ring is not None and not node.ring.ready:
            missing.append(f"the recorder on the telemetry ring {node.ring.name}")
        if node.ring is not None and node.diagnostics.pub.get_subscription_count() == 0:
            # (the recorder's, over DDS: the run's statistics, its watchdog trips, are there)
            missing.append(f"a subscriber of {node.diagnostics.pub.topic_name}")
        return ", ".join(missing)

    def _overloaded(self, lateness_ns: int) -> bool:
        """The guard's verdict on this tick; tripped: the safe command, the failure said."""
        why = self.guard.update(lateness_ns)
        if not why:
            return False
        node = self.node
        self.held.apply_safe()
        node.stop(f"{why}; the safe command '{node.params.safe_command}' "
                  f"{self.held.u_hold.tolist()} applied and the run stopped at sample "
                  f"{node.sim.k} (a failed run: lower the rate, or give the loop a core and "
                  f"SCHED_FIFO, docs/realtime.md)")
        return True
