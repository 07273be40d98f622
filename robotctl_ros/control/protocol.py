"""The controller's side of the topic protocol that stays in Python: the pairing of a state with
the wrench of its stamp, for the laws that read the contact force (two topics have no common
order). The rest of the protocol (each sample answered once, re-sends, freshness, the time
origin, the period check, the telemetry decimation) is the compiled step's
(:mod:`robotctl_ros.kernels.steps`). Stamps are integers in nanoseconds, passed in by the
caller: nothing here reads a clock or a topic.
"""
from __future__ import annotations

from typing import Any

import numpy as np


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
