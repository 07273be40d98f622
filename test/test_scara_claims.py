"""Paper A's claims (docs/models/scara_and_planar.md A.4) on the SCARA, offline, 10 s at 1 kHz.

Tolerances and why:
- A-C1 reach times: the paper quotes 2 s / 1.5 s / 0.5 s read off plots; bands of ±0.5 s
  (±0.5 s, +0.3/-0.2 s for joint 3) with the stated order t3 < t2 < t1, as in the reconstruction.
- A-C2 "no chattering": TV(u)/s over t ∈ [3, 10] s ≤ 100 and ≤ 5 % of sign-SMC's, and s
  crosses zero at most 10 times per second (a chattering s crosses at the step rate, ~900/s).
- A-C3/A-C4: max |s| ≤ 0.1 and max |e| ≤ 0.02 over the window, with friction and disturbance.
- A-C5: e(0) = -1 and the error never overshoots above 0.4 (the plots' axes).
- A-C6: sign-SMC's TV ≥ 20× on every joint; a small fixed-gain sigmoid SMC (no RBFNN) misses
  a reach time and has ≥ 3× the window error.
"""
from __future__ import annotations

import numpy as np
import pytest

from robotctl_ros.analysis.metrics import compute_metrics
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario, with_overrides

pytestmark = pytest.mark.claims

JOINTS = ("joint1", "joint2", "joint3")


@pytest.fixture(scope="module")
def runs():
    from conftest import CONFIG
    out = {}
    for name in ("scara_rbfnn_fsmc", "scara_smc"):
        scen = load_scenario(CONFIG / f"{name}.yaml")
        rec = simulate(scen)
        out[name] = (rec, compute_metrics(rec, scen.run.reach_band, scen.run.window_start_s))
    base = load_scenario(CONFIG / "scara_rbfnn_fsmc.yaml")
    small = with_overrides(base, "controller", {"law.eta": 0.0,
                                                "law.output_levels": [1.0, 1.0, 1.0, 1.0],
                                                "law.k_max": [20.0, 15.0, 30.0]})
    rec = simulate(small)
    out["sigmoid_small_k"] = (rec, compute_metrics(rec, (0.02,), 3.0))
    return out


def sign_changes_per_s(rec, label, t0=3.0):
    s = rec.signal(label)[rec.t >= t0]
    return np.count_nonzero(np.diff(np.sign(s))) / (rec.t[-1] - t0)


def test_a_c1_reach_times(runs):
    t1, t2, t3 = runs["scara_rbfnn_fsmc"][1]["per_joint"]["reach_time_s"]
    assert 1.5 <= t1 <= 2.5 and 1.0 <= t2 <= 2.0 and 0.3 <= t3 <= 0.8
    assert t3 < t2 < t1


def test_a_c2_no_chattering(runs):
    rec, m = runs["scara_rbfnn_fsmc"]
    _, m_smc = runs["scara_smc"]
    tv = np.array(m["window"]["total_variation_per_s"])
    tv_smc = np.array(m_smc["window"]["total_variation_per_s"])
    assert np.all(tv <= 100.0)
    assert np.all(tv <= 0.05 * tv_smc)
    rates = [sign_changes_per_s(rec, f"s.{j}") for j in JOINTS]
    smc_rates = [sign_changes_per_s(runs["scara_smc"][0], f"s.{j}") for j in JOINTS]
    print(f"\nzero crossings of s per second (t >= 3 s): RBFNN-FSMC {np.round(rates, 2)}, "
          f"sign-SMC {np.round(smc_rates, 1)}; TV/s ratio {np.round(tv / tv_smc * 100, 4)} %")
    assert max(rates) <= 10.0


def test_a_c3_sliding_surfaces_converge(runs):
    m = runs["scara_rbfnn_fsmc"][1]
    assert all(m["signals"][f"s.{j}"]["max_abs_window"] <= 0.1 for j in JOINTS)


def test_a_c4_tracking_under_friction_and_disturbance(runs):
    assert max(runs["scara_rbfnn_fsmc"][1]["window"]["max_abs_error"]) <= 0.02


def test_a_c5_error_range(runs):
    rec, _ = runs["scara_rbfnn_fsmc"]
    np.testing.assert_allclose(rec.error[0], -1.0)
    assert rec.error.max() <= 0.4


def test_a_c6_classical_smc_tradeoff(runs):
    _, m = runs["scara_rbfnn_fsmc"]
    rec_smc, m_smc = runs["scara_smc"]
    ratio = np.array(m_smc["control"]["total_variation"]) / np.array(
        m["control"]["total_variation"])
    assert np.all(ratio >= 20.0)
    for j in JOINTS:  # the sign-SMC's surface chatters at the step rate
        assert sign_changes_per_s(rec_smc, f"s.{j}") >= 500.0
    _, m_small = runs["sigmoid_small_k"]
    reach = m_small["per_joint"]["reach_time_s"]
    assert None in reach or any(t > hi for t, hi in zip(reach, (2.5, 2.0, 0.8), strict=True))
    assert max(m_small["window"]["max_abs_error"]) >= 3 * max(m["window"]["max_abs_error"])
