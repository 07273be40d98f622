"""Loop statistics on synthetic timings."""
from __future__ import annotations

import math

import numpy as np

from robotctl_ros.loopstats import KEYS, LoopStats

MS = 1_000_000


def test_period_jitter_compute_latency_and_overruns():
    stats = LoopStats(MS)
    starts = np.arange(1000) * MS
    starts[500] += 300_000             # one sample 0.3 ms late: two periods off by 0.3 ms
    for k, t in enumerate(starts):
        compute = 2 * MS if k == 700 else 100_000   # one overrun
        stats.sample(int(t), int(t) + compute, latency_ns=250_000)
    s = stats.summary()
    assert set(s) == set(KEYS)
    assert s["samples"] == 1000 and s["overruns"] == 1
    assert s["period_p50_us"] == 1000.0 and s["period_max_us"] == 1300.0
    assert s["jitter_max_us"] == 300.0 and s["jitter_p50_us"] == 0.0
    assert s["compute_p50_us"] == 100.0 and s["compute_max_us"] == 2000.0
    assert s["latency_p99_us"] == 250.0


def test_percentiles_cover_the_whole_run_and_one_outlier_sets_only_the_maximum():
    stats = LoopStats(MS)
    for k in range(100_000):
        stats.sample(k * MS, k * MS + (5 * MS if k == 3 else 1000))
    s = stats.summary()
    assert s["compute_max_us"] == 5000.0 and s["compute_p99_us"] == 1.0
    assert s["samples"] == 100_000 and s["overruns"] == 1
    assert math.isnan(LoopStats(MS).summary()["latency_p50_us"])


def test_lateness_counts_deadline_misses_beyond_half_a_period():
    stats = LoopStats(MS)
    for k, late in enumerate([0, 10_000, 400_000, 600_000, 2_500_000] + [20_000] * 95):
        stats.sample(k * MS + late, k * MS + late + 1000, lateness_ns=late)
    s = stats.summary()
    assert s["deadline_misses"] == 2 and s["lateness_max_us"] == 2500.0
    assert s["lateness_p50_us"] == 20.0
