"""Loop statistics of a node's per-sample work (pure: times in, numbers out).

Per sample a node reports when its work started and ended (monotonic ns) and, where it has one,
the input-to-output latency (e.g. the plant: from publishing sample k to receiving its command).
``period`` is the time between consecutive starts, ``jitter`` its deviation from the nominal
period, ``compute`` the work's duration; an **overrun** is a sample whose compute time exceeds
the nominal period (it cannot keep the rate). Percentiles are over the last ``window`` samples,
counts and maxima over the whole run.
"""
from __future__ import annotations

import numpy as np

#: keys of :meth:`LoopStats.summary` (and of the /diagnostics values), all times in µs
KEYS = ("samples", "overruns", "period_p50_us", "period_p99_us", "period_max_us",
        "jitter_p50_us", "jitter_p99_us", "jitter_max_us", "compute_p50_us", "compute_p99_us",
        "compute_max_us", "latency_p50_us", "latency_p99_us", "latency_max_us")


class LoopStats:
    def __init__(self, nominal_period_ns: int, window: int = 10000):
        self.nominal_ns = nominal_period_ns
        self.window = window
        self._period = np.zeros(window)
        self._compute = np.zeros(window)
        self._latency = np.zeros(window)
        self.samples = self.overruns = self._n_period = self._n_latency = 0
        self._max = {"period": 0.0, "jitter": 0.0, "compute": 0.0, "latency": 0.0}
        self._last_start: int | None = None

    def sample(self, start_ns: int, end_ns: int, latency_ns: int | None = None) -> None:
        compute = end_ns - start_ns
        self._compute[self.samples % self.window] = compute
        self._max["compute"] = max(self._max["compute"], compute)
        if compute > self.nominal_ns:
            self.overruns += 1
        if self._last_start is not None:
            period = start_ns - self._last_start
            self._period[self._n_period % self.window] = period
            self._n_period += 1
            self._max["period"] = max(self._max["period"], period)
            self._max["jitter"] = max(self._max["jitter"], abs(period - self.nominal_ns))
        if latency_ns is not None:
            self._latency[self._n_latency % self.window] = latency_ns
            self._n_latency += 1
            self._max["latency"] = max(self._max["latency"], latency_ns)
        self._last_start = start_ns
        self.samples += 1

    def summary(self) -> dict[str, float]:
        """The :data:`KEYS` (percentiles NaN until there are samples)."""
        def pct(buf, n, q):
            return float(np.percentile(buf[:min(n, self.window)], q)) * 1e-3 if n else float("nan")
        period, n_p = self._period, self._n_period
        jitter = np.abs(period[:min(n_p, self.window)] - self.nominal_ns)
        out = {"samples": float(self.samples), "overruns": float(self.overruns)}
        for name, buf, n in (("period", period, n_p), ("jitter", jitter, n_p),
                             ("compute", self._compute, self.samples),
                             ("latency", self._latency, self._n_latency)):
            out[f"{name}_p50_us"] = pct(buf, n, 50)
            out[f"{name}_p99_us"] = pct(buf, n, 99)
            out[f"{name}_max_us"] = self._max[name] * 1e-3 if n else float("nan")
        return out
