"""The controller's side of the topic protocol, as small pure parts the controller node composes
(beside the plant's, :mod:`plant_sim.protocol`; their tests exercise them without DDS): which
sample to answer and which re-send to answer again, the pairing of a state with its wrench, the
period check, the time origin and the telemetry decimation. Stamps are integers in nanoseconds,
passed in by the caller: nothing here reads a clock or a topic.
"""
from __future__ import annotations

from enum import Enum
from typing import Any

import numpy as np


class Verdict(Enum):
    """What to do with a state whose stamp arrived (:meth:`Answering.verdict`)."""

    ANSWER = "answer"         # a new sample: step the law, publish its command
    REPUBLISH = "republish"   # a re-send of the sample answered last that a new subscriber may
    #                           have missed: publish the same command again, the law unstepped
    IGNORE = "ignore"         # answered already, out of order, or a re-send nobody missed


class Answering:
    """Each sample stamp is answered once. A re-send of the sample answered last (lockstep
    discovery races) is answered again with the same command only if more subscribers are
    matched to the command topic than when it was answered (one of them, the plant, may have
    missed it); otherwise the plant has it, and a second copy would be paired with its next
    sample. Reliable delivery reaches every subscriber matched at publishing."""

    def __init__(self):
        self.last_ns = -1            # the stamp answered last (-1: none since activation)
        self._matched_at_answer = 0

    def verdict(self, t_ns: int, matched: int) -> Verdict:
        """For a state stamped ``t_ns`` with ``matched`` command subscribers now."""
        if t_ns > self.last_ns:
            return Verdict.ANSWER
        if t_ns == self.last_ns and matched > self._matched_at_answer:
            self._matched_at_answer = matched
            return Verdict.REPUBLISH
        return Verdict.IGNORE

    def answered(self, t_ns: int, matched: int) -> None:
        """The sample stamped ``t_ns`` was answered with ``matched`` subscribers."""
        self.last_ns = t_ns
        self._matched_at_answer = matched


class WrenchPairing:
    """A law that reads the contact wrench takes the one with the state's stamp. Published
    first, it may still arrive second (two topics have no common order): the state then waits
    for it, until the next state comes (the waiting one is then refused)."""

    def __init__(self):
        self.latest: tuple[int, np.ndarray] | None = None   # (stamp, wrench (6,) [N, N·m])
        self.waiting: Any = None                             # a state waiting for its wrench
        self.waiting_ns = -1

    def wrench(self, t_ns: int, wrench: np.ndarray) -> Any:
        """A wrench stamped ``t_ns`` arrived: the waiting state it completes (to answer now),
        or None."""
        self.latest = (t_ns, wrench)
        if self.waiting is not None and self.waiting_ns == t_ns:
            state, self.waiting = self.waiting, None
            return state
        return None

    def for_state(self, t_ns: int, state: Any) -> tuple[np.ndarray | None, list[str]]:
        """(the wrench of the state stamped ``t_ns``, or None: no answer now; the refusals to
        say). Without its wrench yet the state waits (a state waiting before it is refused);
        a later wrench than the state means its own never comes (refused)."""
        refusals = []
        if self.latest is not None and self.latest[0] == t_ns:
            self.waiting = None
            wrench = self.latest[1]
            if not np.isfinite(wrench).all():
                return None, [f"wrench: non-finite {wrench.tolist()}; no command sent"]
            return wrench, []
        if self.waiting is not None:
            refusals.append(f"wrench: no sample stamped {self.waiting_ns * 1e-9:.6f} s "
                            f"arrived before the next state; no command sent for it")
            self.waiting = None
        if self.latest is not None and self.latest[0] > t_ns:
            refusals.append(f"wrench: no sample stamped {t_ns * 1e-9:.6f} s (the latest is "
                            f"later: {self.latest[0] * 1e-9:.6f} s); no command sent")
        else:
            self.waiting, self.waiting_ns = state, t_ns    # answered when its wrench arrives
        return None, refusals

    def reset(self) -> None:
        self.latest = self.waiting = None
        self.waiting_ns = -1


class PeriodCheck:
    """States should come every period (the law is discretised with it): a gap between two
    answered states off by more than half a period is counted (``mismatches``: a dropped
    sample, or a driver at another rate)."""

    def __init__(self, period_ns: int):
        self.period_ns = period_ns
        self.mismatches = 0

    def gap(self, last_ns: int, t_ns: int) -> int | None:
        """The gap [ns] since the last answered stamp if it is not the period (counted), else
        None (also for the first sample)."""
        if last_ns < 0:
            return None
        gap = t_ns - last_ns
        if abs(gap - self.period_ns) * 2 <= self.period_ns:
            return None
        self.mismatches += 1
        return gap


class TimeOrigin:
    """The laws' t = 0: the stamp of the first sample answered since activation (in simulation
    sample 0 at 0 s, so t is the simulated time; on hardware, wall-clock stamps of any epoch
    give the same trajectory)."""

    def __init__(self):
        self.origin_ns: int | None = None

    def t(self, t_ns: int) -> float:
        """The laws' time [s] of the stamp ``t_ns`` (the first one is 0)."""
        origin = t_ns if self.origin_ns is None else self.origin_ns
        return (t_ns - origin) * 1e-9

    def set(self, t_ns: int) -> bool:
        """The sample stamped ``t_ns`` was answered: True if it is the first (the origin)."""
        if self.origin_ns is not None:
            return False
        self.origin_ns = t_ns
        return True


class Decimation:
    """Telemetry (reference, controller/state) every ``every`` answered samples; the command
    goes out for every one."""

    def __init__(self, every: int):
        self.every = every
        self.answered = 0

    def due(self) -> bool:
        """Whether the sample being answered publishes its telemetry (counts it)."""
        due = self.answered % self.every == 0
        self.answered += 1
        return due
