"""Joint states into a node that acts on each sample (controller, observer): read by joint name,
refused if unusable, stale, from the future or timed by a clock that is not running; every
refusal counted and logged naming the topic and problem."""
from __future__ import annotations

import time

import numpy as np
from sensor_msgs.msg import JointState

from robotctl_ros.nodes.conversions import JointStateReader, StateError
from robotctl_ros.nodes.managed import ManagedNode
from robotctl_ros.nodes.throttle import Throttle

CLOCK_TOPIC = "/clock"


class Intake:
    def __init__(self, node: ManagedNode, joint_names, timeout_s: float,
                 need_velocity: bool = True, topic: str = "joint_states",
                 ahead_s: float | None = None):
        """``timeout_s``: how old a sample may be on the node clock; ``ahead_s``: how far
        ahead of it (the controller: one period; None: ``timeout_s`` too)."""
        self.node = node
        self.topic = topic
        self.reader = JointStateReader(joint_names, topic, need_velocity)
        self.timeout_ns = round(timeout_s * 1e9)
        self.ahead_ns = self.timeout_ns if ahead_s is None else round(ahead_s * 1e9)
        self.rejected = 0
        self.last_rejection = ""
        #: "wall" (use_sim_time false), "running" (a /clock has been seen), "waiting" (sim
        #: time, clock at 0 with a /clock publisher: sample 0) or "missing" (no /clock at all)
        self.clock_status = "wall"
        self._throttle = Throttle()
        self._sim_time, self._asked_ns = True, -2_000_000_000

    def refuse(self, problem: str) -> None:
        self.rejected += 1
        self.last_rejection = problem
        if self._throttle.due("refused"):
            self.node.get_logger().error(problem)

    def read(self, msg: JointState, consequence: str) -> tuple[int, np.ndarray, np.ndarray] | None:
        """(stamp [ns], q, q̇) of a usable message, else None after refusing it."""
        try:
            return self.reader.read(msg)
        except StateError as err:
            self.refuse(f"{err}; {consequence}")
            return None

    def clock_ns(self, consequence: str) -> int | None:
        """The node clock, or None after a refusal: with use_sim_time a clock that reads 0
        while nobody publishes /clock is not a clock (a hardware driver's stamps need
        use_sim_time:=false). Off sim time it is the system clock, read without building an
        rclpy Time (whether sim time is on is asked again every second)."""
        now_mono = time.monotonic_ns()
        if now_mono - self._asked_ns > 1_000_000_000:
            self._sim_time = self.node.get_clock().ros_time_is_active
            self._asked_ns = now_mono
        if not self._sim_time:
            self.clock_status = "wall"
            return time.time_ns()
        handover = getattr(self.node, "handover", None)   # (the lockstep graph's /clock,
        now = (handover.clock_ns if handover is not None  # what the node clock reads)
               else self.node.get_clock().now().nanoseconds)
        if now > 0:
            self.clock_status = "running"
        elif self.node.count_publishers(CLOCK_TOPIC) == 0:
            self.clock_status = "missing"
            self.refuse(f"{self.topic}: use_sim_time is true but nothing publishes "
                        f"{CLOCK_TOPIC}, so the node clock stands at 0 and no stamp can be "
                        f"checked; run with use_sim_time:=false against a hardware driver "
                        f"(wall-clock stamps); {consequence}")
            return None
        else:
            self.clock_status = "waiting"
        return now

    def fresh(self, t_ns: int, consequence: str) -> bool:
        """Whether the stamp is within ``state_timeout_s`` of the node clock (sim or wall
        time) in the past and ``ahead_s`` in the future; any other is refused."""
        now = self.clock_ns(consequence)
        if now is None:
            return False
        age_ns = now - t_ns
        if age_ns > self.timeout_ns or -age_ns > self.ahead_ns:
            self.refuse(self.age_problem(t_ns, age_ns, consequence))
            return False
        return True

    def age_problem(self, t_ns: int, age_ns: int, consequence: str) -> str:
        """Why a sample ``age_ns`` old (negative: ahead) on the node clock is refused."""
        if age_ns > 0:
            return (f"{self.topic}: stale sample (stamp {t_ns * 1e-9:.6f} s is "
                    f"{age_ns * 1e-9:.3f} s old > state_timeout_s); {consequence}")
        ahead = "one period" if self.ahead_ns != self.timeout_ns else "state_timeout_s"
        return (f"{self.topic}: sample from the future (stamp {t_ns * 1e-9:.6f} s is "
                f"{-age_ns * 1e-9:.6f} s ahead of the node clock, more than {ahead} "
                f"({self.ahead_ns * 1e-9:g} s): is the publisher on another clock, or "
                f"use_sim_time wrong?); {consequence}")


def newest(subscription, msg):
    """(the newest message of ``subscription``, how many older ones were dropped): ``msg`` (just
    taken) and every message still queued behind it, taken now, the newest kept. A loop that
    fell behind (a blocked executor, a burst) answers the present, never the backlog; the
    executor's events for the messages taken here find nothing and are no-ops."""
    dropped = 0
    handle = subscription.handle
    while True:
        with handle:
            taken = handle.take_message(subscription.msg_type, subscription.raw)
        if taken is None:
            return msg, dropped
        msg, dropped = taken[0], dropped + 1


class IntakeNode(ManagedNode):
    """Base of the managed nodes that own an :class:`Intake` (``self.intake``): their refusal
    count and last reason, for tests and diagnostics."""

    intake: Intake

    @property
    def rejected(self) -> int:
        return self.intake.rejected

    @property
    def last_rejection(self) -> str:
        return self.intake.last_rejection

    def status(self) -> dict[str, str]:
        """Node state beyond the loop statistics, for /diagnostics."""
        return {"lifecycle": self.lifecycle_state, "clock": self.intake.clock_status,
                "rejected": str(self.intake.rejected),
                "qos_mismatches": str(self.qos_mismatches)}
