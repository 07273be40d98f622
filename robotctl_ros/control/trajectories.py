"""The ``trajectory`` reference's moving part: the trajectories a controller is sent (over its
topic, or listed in the scenario) checked on arrival, taken behind the next sample it answers
(in effect from the sample after it) and swapped into its compiled step as the reference's
packed spline (:mod:`robotctl_ros.reference.trajectory`). The controller node, the offline
runner and the lockstep graph call the same methods, so a listed trajectory is taken at the
same sample on every path. Pure: no ROS."""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from robotctl_ros.kernels.safety import SAFETY
from robotctl_ros.params import ParameterError
from robotctl_ros.reference.joint_trajectory import TrajectoryMessage, TrajectoryRefused, check
from robotctl_ros.reference.trajectory import Spline, follow
from robotctl_ros.retune import sample_at
from robotctl_ros.sampling import period_ns


class Taken(NamedTuple):
    """What one sample boundary did with the trajectories due: those taken (each stamped with
    the time it starts [ns], the points kept, their times from that start) and the refusals
    (one line each)."""

    taken: list[TrajectoryMessage]
    refused: list[str]


class TrajectoryFollower:
    """The trajectories of one controller (``loop``: its ControlLoop, whose reference is a
    ``trajectory``): pending ones and the scenario's listed ones, the spline followed."""

    def __init__(self, loop):
        self.loop = loop
        self.period_ns = period_ns(loop.params.period_s)
        pc = SAFETY.view(loop.pc)
        self.limits = (pc["lower"], pc["upper"], pc["velocity"])
        #: the listed trajectories as (sample, message, joint index), in time order
        self.listed = sorted((self._listed(t, msg, key) for t, msg, key in
                              loop.reference.listed), key=lambda e: e[0])
        self.received = self.refused = 0
        self.last_refusal = ""
        self.reset()

    def _listed(self, t_s: float, msg: TrajectoryMessage, key: str):
        k = sample_at(t_s, self.period_ns * 1e-9, key.replace("send_files", "send_at_s"))
        if msg.stamp_ns and msg.stamp_ns * 1e-9 + msg.time_from_start[-1] < t_s:
            raise ParameterError(key, f"every point is before its send time {t_s} s (stamp_s "
                                 f"{msg.stamp_ns * 1e-9} s; 0 starts on arrival)")
        try:
            index = check(msg, self.loop.joint_names, *self.limits)
        except TrajectoryRefused as err:
            raise ParameterError(key, str(err)) from None
        return k, msg, index

    def reset(self) -> None:
        """A new run (an activation): no trajectory, the posture held; the listed ones
        pending again."""
        self.spline: Spline | None = None
        self.pending: list[tuple[TrajectoryMessage, np.ndarray]] = []
        self.next_listed = 0
        self.loop.stepper.swap_reference(self.loop.reference.pack())

    def receive(self, msg: TrajectoryMessage) -> None:
        """A trajectory that arrived, checked (a :class:`TrajectoryRefused` naming the field)
        and queued for the next sample boundary."""
        self.received += 1
        try:
            index = check(msg, self.loop.joint_names, *self.limits)
        except TrajectoryRefused as err:
            self._refuse(str(err))
            raise
        self.pending.append((msg, index))

    def _refuse(self, why: str) -> str:
        self.refused += 1
        self.last_refusal = why
        return why

    def due(self, k_next: int) -> bool:
        """Whether a trajectory waits for the boundary before sample ``k_next``."""
        return bool(self.pending) or (self.next_listed < len(self.listed) and
                                      self.listed[self.next_listed][0] <= k_next)

    def take(self, t_next_ns: int, origin_ns: int) -> Taken:
        """The pending trajectories and the listed ones due, taken in order at the sample of
        law time ``t_next_ns`` (stamps are absolute: the law's t = stamp - ``origin_ns``)."""
        queue, k_next = self.pending, t_next_ns // self.period_ns
        self.pending = []
        while self.next_listed < len(self.listed) and self.listed[self.next_listed][0] <= k_next:
            queue.append(self.listed[self.next_listed][1:])
            self.next_listed += 1
        posture = self.loop.stepper.s["q_first"]
        spline = self.spline or Spline.hold(posture.copy())
        t_now, out = t_next_ns * 1e-9, Taken([], [])
        for msg, index in queue:
            t_start = t_now if msg.stamp_ns == 0 else (msg.stamp_ns - origin_ns) * 1e-9
            try:
                spline, kept, t_c = follow(spline, msg, index, t_start, t_now)
            except TrajectoryRefused as err:
                out.refused.append(self._refuse(str(err)))
                continue
            out.taken.append(msg.restamped(origin_ns + round(t_c * 1e9), kept, t_c - t_start))
        self.spline = spline
        self.apply()
        return out

    def apply(self) -> None:
        """The spline followed into the step (again after a retune re-packed the reference)."""
        if self.spline is not None:
            self.loop.stepper.swap_reference(self.spline.pack(self.loop.stepper.s["q_first"]))
