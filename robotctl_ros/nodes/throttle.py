"""Log lines at most once per period per kind: what the per-sample paths use instead of rclpy's
``throttle_duration_sec``, which inspects the caller's stack frame on every call, suppressed or
not (1.3 ms a call here: longer than a 1 kHz period, so a loop that warns once per late sample
falls further behind with each warning)."""
from __future__ import annotations

import time


class Throttle:
    """``due(kind)``: whether a line of this kind may be logged now (then not again for
    ``period_s`` on the monotonic clock)."""

    def __init__(self, period_s: float = 1.0):
        self.period_ns = round(period_s * 1e9)
        self._last: dict[str, int] = {}

    def due(self, kind: str) -> bool:
        now = time.monotonic_ns()
        last = self._last.get(kind)
        if last is not None and now - last < self.period_ns:
            return False
        self._last[kind] = now
        return True
