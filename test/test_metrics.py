"""Metrics on synthetic signals with known answers."""
from __future__ import annotations

import numpy as np
import pytest

from robotctl_ros.analysis.metrics import compute_metrics, reach_time, rms, total_variation
from robotctl_ros.record import RunRecord

DT = 1e-3
T = np.arange(0, 4000) * DT


def record(e: np.ndarray, u: np.ndarray) -> RunRecord:
    n = e.shape[1]
    z = np.zeros_like(e)
    return RunRecord(tuple(f"j{i}" for i in range(n)), DT, T, e, z, u, z, z, ("s.j0",),
                     e[:, :1].copy())


def test_step_ramp_sine_known_answers():
    step = np.where(T < 1.0, -1.0, 0.0)               # error 1 until 1 s, then 0
    ramp = 1.0 - T / 4.0                              # linear decay to 0.001 at the end
    sine = 0.5 * np.cos(2 * np.pi * T)                # whole periods, ends near 0.5
    e = np.column_stack([step, ramp, sine])
    u = np.column_stack([np.where(T < 2.0, 0.0, 3.0), T, np.sign(np.sin(2 * np.pi * 5 * T))])
    m = compute_metrics(record(e, u), (0.02,), window_start_s=2.0)
    pj = m["per_joint"]
    assert pj["rms_error"][0] == pytest.approx(np.sqrt(1000 / 4000))
    assert pj["rms_error"][2] == pytest.approx(0.5 / np.sqrt(2), rel=1e-6)
    assert pj["max_abs_error"] == pytest.approx([1.0, 1.0, 0.5], abs=1e-6)
    assert pj["final_abs_error"][1] == pytest.approx(1.0 - 3999 * DT / 4.0)
    assert pj["reach_time_s"][0] == pytest.approx(1.0)
    assert pj["reach_time_s"][1] == pytest.approx(3.92, abs=1.01e-3)  # 1 - t/4 <= 0.02
    assert pj["reach_time_s"][2] is None  # the cosine leaves the band up to the end
    c = m["control"]
    assert c["max_abs"] == pytest.approx([3.0, 3999 * DT, 1.0])
    assert c["total_variation"][0] == pytest.approx(3.0)
    assert c["total_variation"][1] == pytest.approx(3999 * DT)
    assert m["window"]["total_variation_per_s"][0] == pytest.approx(0.0)  # step before window
    assert m["window"]["max_abs_error"][0] == 0.0
    assert m["window"]["rms_error"][2] == pytest.approx(0.5 / np.sqrt(2), rel=1e-6)
    assert m["signals"]["s.j0"] == {"max_abs": 1.0, "max_abs_window": 0.0}
    assert m["samples"] == 4000 and m["duration_s"] == pytest.approx(4.0)
    assert m["joints"] == ["j0", "j1", "j2"] and m["dt_s"] == DT


def test_helpers():
    assert reach_time(T, np.zeros_like(T), 0.1) == 0.0
    np.testing.assert_allclose(rms(np.array([[3.0], [4.0]])), [np.sqrt(12.5)])
    np.testing.assert_allclose(total_variation(np.array([[0.0], [1.0], [-1.0]])), [3.0])
