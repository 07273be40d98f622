"""Loop statistics of a node's per-sample work (pure: times in, numbers out).

Per sample a node reports when its work started and ended (monotonic ns) and, where it has one,
the input-to-output latency (e.g. the plant: from publishing sample k to receiving its command).
``period`` is the time between consecutive starts, ``jitter`` its deviation from the nominal
period, ``compute`` the work's duration; an **overrun** is a sample whose compute time exceeds
the nominal period (it cannot keep the rate). Deadline-driven loops also report each tick's
``lateness`` behind its absolute deadline; a **deadline miss** is a tick more than half a period
late, ``deadlines_skipped`` the deadlines the loop let pass (set by the loop). Percentiles and
maxima are over the whole run: each quantity is a histogram of 1 µs bins; a sample only stores
its four durations in a buffer (about a microsecond, so that a 10 kHz loop can afford it),
folded into the histograms in bulk when the buffer is full or a summary is asked for;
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

    def add_many(self, values_ns: np.ndarray) -> None:
        """Add the finite values of ``values_ns`` (NaN: no value)."""
        v = values_ns[~np.isnan(values_ns)]
        if not v.size:
            return
        bins = np.clip(v // 1000, 0, self.counts.size - 1).astype(np.int64)
        self.counts += np.bincount(bins, minlength=self.counts.size)
        self.n += v.size
        self.max_ns = max(self.max_ns, float(v.max()))

    def percentile_us(self, q: float) -> float:
        if not self.n:
            return float("nan")
        return float(np.searchsorted(np.cumsum(self.counts), q / 100.0 * self.n))


#: the buffered durations of each sample, in column order
_COLUMNS = ("period", "jitter", "compute", "latency", "lateness")


class LoopStats:
    BUFFER = 1 << 15    # samples buffered before they are folded into the histograms

    def __init__(self, nominal_period_ns: int):
        self.nominal_ns = nominal_period_ns
        span = 4 * nominal_period_ns + 10_000_000
        self._h = {name: _Histogram(span) for name in _COLUMNS}
        self.samples = self.overruns = self.deadline_misses = self.deadlines_skipped = 0
        self._last_start: int | None = None
        self._buf = np.full((self.BUFFER, len(_COLUMNS)), np.nan)
        self._n = 0

    def sample(self, start_ns: int, end_ns: int, latency_ns: int | None = None,
               lateness_ns: int | None = None) -> None:
        last, self._last_start = self._last_start, start_ns
        row = (np.nan if last is None else start_ns - last, np.nan, end_ns - start_ns,
               np.nan if latency_ns is None else latency_ns,
               np.nan if lateness_ns is None else lateness_ns)
        self._buf[self._n] = row
        self._n += 1
        self.samples += 1
        if self._n == self.BUFFER:
            self._fold()

    def _fold(self) -> None:
        """The buffered samples into the histograms and counters."""
        b = self._buf[:self._n]
        b[:, 1] = np.abs(b[:, 0] - self.nominal_ns)
        for j, name in enumerate(_COLUMNS):
            self._h[name].add_many(b[:, j])
        self.overruns += int(np.count_nonzero(b[:, 2] > self.nominal_ns))
        self.deadline_misses += int(np.count_nonzero(b[:, 4] > self.nominal_ns // 2))
        self._buf[:self._n] = np.nan
        self._n = 0

    def summary(self) -> dict[str, float]:
        """The :data:`KEYS` (percentiles and maxima NaN until there are samples)."""
        self._fold()
        out = {"samples": float(self.samples), "overruns": float(self.overruns)}
        for name in _COLUMNS:
            h = self._h[name]
            out[f"{name}_p50_us"] = h.percentile_us(50)
            out[f"{name}_p99_us"] = h.percentile_us(99)
            out[f"{name}_max_us"] = h.max_ns * 1e-3 if h.n else float("nan")
        out["deadline_misses"] = float(self.deadline_misses)
        out["deadlines_skipped"] = float(self.deadlines_skipped)
        return out
