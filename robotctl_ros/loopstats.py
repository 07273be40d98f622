"""Loop statistics of a node's per-sample work (pure: times in, numbers out).

Per sample a node reports when its work started and ended (monotonic ns) and, where it has one,
the input-to-output latency (e.g. the plant: from publishing sample k to receiving its command).
``period`` is the time between consecutive starts, ``jitter`` its deviation from the nominal
period, ``compute`` the work's duration; an **overrun** is a sample whose compute time exceeds
the nominal period (it cannot keep the rate). Deadline-driven loops also report each tick's
``lateness`` behind its absolute deadline; a **deadline miss** is a tick more than half a period
late, ``deadlines_skipped`` the deadlines the loop let pass (set by the loop). Percentiles and
maxima are over the whole run: each quantity is a histogram of 1 µs bins (O(1) per sample, a
summary costs one cumulative sum, so publishing statistics does not stall a 1 kHz loop);
percentiles are bin edges [µs].
"""
from __future__ import annotations

import numpy as np

#: keys of :meth:`LoopStats.summary` (and of the /diagnostics values), all times in µs
KEYS = ("samples", "overruns", "period_p50_us", "period_p99_us", "period_max_us",
        "jitter_p50_us", "jitter_p99_us", "jitter_max_us", "compute_p50_us", "compute_p99_us",
        "compute_max_us", "latency_p50_us", "latency_p99_us", "latency_max_us",
        "lateness_p50_us", "lateness_p99_us", "lateness_max_us", "deadline_misses",
        "deadlines_skipped")


class _Histogram:
    """Counts of values in 1 µs bins from 0 to ``span_ns`` (beyond: the last bin), the maximum
    kept exactly."""

    def __init__(self, span_ns: int):
        self.counts = np.zeros(span_ns // 1000 + 1, dtype=np.int64)
        self.n = 0
        self.max_ns = 0.0

    def add(self, value_ns: float) -> None:
        self.counts[min(max(int(value_ns) // 1000, 0), self.counts.size - 1)] += 1
        self.n += 1
        self.max_ns = max(self.max_ns, value_ns)

    def percentile_us(self, q: float) -> float:
        if not self.n:
            return float("nan")
        return float(np.searchsorted(np.cumsum(self.counts), q / 100.0 * self.n))


class LoopStats:
    def __init__(self, nominal_period_ns: int):
        self.nominal_ns = nominal_period_ns
        span = 4 * nominal_period_ns + 10_000_000
        self._h = {name: _Histogram(span) for name in
                   ("period", "jitter", "compute", "latency", "lateness")}
        self.samples = self.overruns = self.deadline_misses = self.deadlines_skipped = 0
        self._last_start: int | None = None

    def sample(self, start_ns: int, end_ns: int, latency_ns: int | None = None,
               lateness_ns: int | None = None) -> None:
        h = self._h
        compute = end_ns - start_ns
        h["compute"].add(compute)
        if compute > self.nominal_ns:
            self.overruns += 1
        if self._last_start is not None:
            period = start_ns - self._last_start
            h["period"].add(period)
            h["jitter"].add(abs(period - self.nominal_ns))
        if latency_ns is not None:
            h["latency"].add(latency_ns)
        if lateness_ns is not None:
            h["lateness"].add(lateness_ns)
            if lateness_ns > self.nominal_ns // 2:
                self.deadline_misses += 1
        self._last_start = start_ns
        self.samples += 1

    def summary(self) -> dict[str, float]:
        """The :data:`KEYS` (percentiles and maxima NaN until there are samples)."""
        out = {"samples": float(self.samples), "overruns": float(self.overruns)}
        for name, h in self._h.items():
            out[f"{name}_p50_us"] = h.percentile_us(50)
            out[f"{name}_p99_us"] = h.percentile_us(99)
            out[f"{name}_max_us"] = h.max_ns * 1e-3 if h.n else float("nan")
        out["deadline_misses"] = float(self.deadline_misses)
        out["deadlines_skipped"] = float(self.deadlines_skipped)
        return out
