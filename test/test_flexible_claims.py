"""Seed 002's claims (docs/models/flexible_arms.md A.4) on the flexible link, offline, 10 s at
10 kHz, rates from the observer as in the paper (eq. 42), and the comparisons the issue asks for.

Thresholds are the reconstruction's criteria (C1-C14); the reference figures its continuous-time
simulation reached (A.5.3) are met or beaten where they are targets, and the claims our
reconstruction does not support (C11 for QF, C5 for long runs, the BLF guarantee for a
small gain) are asserted as they come out, not tuned away. `pytest -s` prints the table the
README quotes.
"""
from __future__ import annotations

import numpy as np
import pytest

from parallel import simulate_all
from robotctl_ros.analysis.metrics import compute_metrics
from robotctl_ros.control.base import ControlLawError
from robotctl_ros.params import ParameterError
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario, with_overrides

pytestmark = pytest.mark.claims

LAWS = ("pd", "absmc_qf", "absmc_blf")
KB = np.array([0.25, 0.05, 0.05])
SIGMAS = (0.0, 0.01)  # the paper's law, and σ-modification (leak Γσ = 0.1 1/s)


def _load(name):
    from conftest import CONFIG
    return load_scenario(CONFIG / f"{name}.yaml")


@pytest.fixture(scope="module")
def all_runs():
    """Every offline run of this module in one 2-worker pool, the two 60 s drift runs first:
    {(law, 'observer' | 'true' | 'L=1.0'): (scenario, record)} and {('drift', σ): ...}."""
    scenarios = {(law, rates): _load(f"flexible_{law}{suffix}") for law in LAWS
                 for rates, suffix in (("observer", "_observer"), ("true", ""))}
    for law in LAWS:  # the reconstruction's reference length, L = 1.0 m, in plant and observer
        scen = with_overrides(scenarios[law, "observer"], "plant_sim", {"plant.model.L": 1.0})
        scenarios[law, "L=1.0"] = with_overrides(scen, "observer", {"model.L": 1.0})
    base = scenarios["absmc_qf", "observer"]
    jobs = {("drift", sigma): (with_overrides(base, "controller", {"law.sigma": sigma}), 60.0)
            for sigma in SIGMAS}
    jobs.update({key: (scen, None) for key, scen in scenarios.items()})
    records = simulate_all(jobs)
    return {key: (jobs[key][0], rec) for key, rec in records.items()}


@pytest.fixture(scope="module")
def runs(all_runs):
    """{(law, rates): (record, metrics)} of the 10 s runs."""
    out = {key: (rec, compute_metrics(rec, scen.run.reach_band, scen.run.window_start_s))
           for key, (scen, rec) in all_runs.items() if key[0] != "drift"}
    print("\n| law | rates | RMS e [rad] | max|e| t≥2 s | |e(10)| | max|w(L)| [m] | RMS w(L) "
          "| RMS w(L) t≥2 s | τ(0) [N·m] | TV τ [N·m] | observer 1 % [s] |")
    print("|" + " --- |" * 11)
    for (law, rates), (rec, m) in out.items():
        if rates == "L=1.0":
            continue
        w = m["outputs"]["tip_deflection"]
        obs = m.get("observer", {}).get("settle_1pct_s")
        print(f"| {law} | {rates} | {m['per_joint']['rms_error'][0]:.5f} | "
              f"{m['window']['max_abs_error'][0]:.5f} | {m['per_joint']['final_abs_error'][0]:.2e}"
              f" | {w['max_abs']:.5f} | {w['rms']:.5f} | {w['rms_window']:.5f} | "
              f"{rec.u[0, 0]:.2f} | {m['control']['total_variation'][0]:.1f} | "
              f"{'-' if obs is None else f'{obs:.3f}'} |")
    return out


#: docs/models/flexible_arms.md A.5.3 (continuous time, L = 1.0 m): RMS e, max|e| t >= 2 s,
#|e(10)|, max|w(L)|,
#: RMS w(L), RMS w(L) t >= 2 s, τ(0), TV τ, observer 1 % time
REFERENCE = {
    "pd": (0.02234, 0.00635, 2.57e-3, 0.02226, 0.00823, 0.00674, 18.0, 20.9, 0.876),
    "absmc_qf": (0.02028, 0.00380, 1.5e-4, 0.02759, 0.00868, 0.00675, 9.30, 13.1, 0.876),
    "absmc_blf": (0.02123, 0.00419, 1.6e-4, 0.02104, 0.00826, 0.00675, 11.28, 14.3, 0.875),
}


def figures(rec, m):
    w = m["outputs"]["tip_deflection"]
    return (m["per_joint"]["rms_error"][0], m["window"]["max_abs_error"][0],
            m["per_joint"]["final_abs_error"][0], w["max_abs"], w["rms"], w["rms_window"],
            rec.u[0, 0], m["control"]["total_variation"][0], m["observer"]["settle_1pct_s"])


@pytest.mark.parametrize("law", LAWS)
def test_sampled_runs_reproduce_the_continuous_reference(runs, law):
    """At the reference's L = 1.0 m, the 10 kHz sampled loop matches every figure of the
    reconstruction (A.5.3) within 1 % (|e(10)| within 6 %: it is printed to two digits)."""
    got = figures(*runs[law, "L=1.0"])
    print(f"\n{law} at L = 1.0: {np.round(got, 5).tolist()}\n   reference: {REFERENCE[law]}")
    for i, (g, r) in enumerate(zip(got, REFERENCE[law], strict=True)):
        assert abs(g / r - 1) < (0.06 if i == 2 else 0.01), (i, g, r)


def hub_error(rec):
    return rec.q[:, 0] - rec.qd[:, 0]


@pytest.mark.parametrize("law", LAWS)
def test_c1_observer_converges_within_one_second(runs, law):
    obs = runs[law, "observer"][1]["observer"]
    assert obs["settle_1pct_s"] < 1.0            # reference 0.875-0.876 s
    assert obs["error_norm_at_1s"] < 1e-3


@pytest.mark.parametrize("law", ["absmc_qf", "absmc_blf"])
def test_c5_parameter_norm_bounded_over_ten_seconds(runs, law):
    rec, _ = runs[law, "observer"]
    norm = rec.signal("theta_hat_norm")
    at = [norm[rec.t.searchsorted(t)] for t in (2.0, 5.0, 8.0)] + [norm[-1]]
    print(f"\n{law}: ‖ϑ̂‖ at 2/5/8/10 s = {np.round(at, 3).tolist()}")
    assert norm.max() < 1.0


@pytest.mark.parametrize("law", LAWS)
def test_c6_modes_stay_small(runs, law):
    rec, _ = runs[law, "observer"]
    assert np.abs(rec.q[:, 1]).max() < KB[1] / 2 and np.abs(rec.q[:, 2]).max() < KB[2] / 50


@pytest.mark.parametrize("law", ["absmc_qf", "absmc_blf"])
def test_c7_c14_tracking_and_asymptotic_error(runs, law):
    _, m = runs[law, "observer"]
    assert m["window"]["max_abs_error"][0] < 0.0045     # reference QF 0.0038, BLF 0.0042
    assert m["per_joint"]["final_abs_error"][0] < 2e-4  # reference 1.5e-4 / 1.6e-4
    assert runs["pd", "observer"][1]["per_joint"]["final_abs_error"][0] > 1e-3  # PD: 2.6e-3


def test_c8_c11_tip_vibration_blf_best_qf_worse_than_pd(runs):
    """C8: BLF vibrates less than QF. C11 ('better than PD'): holds for BLF (peak |w(L)|), fails
    for QF, as in the reconstruction's reconstruction; the RMS after 2 s is the quasi-static
    deflection θ̈d forces, the same for all three (±2 %)."""
    peak = {law: runs[law, "observer"][1]["outputs"]["tip_deflection"]["max_abs"]
            for law in LAWS}
    late = {law: runs[law, "observer"][1]["outputs"]["tip_deflection"]["rms_window"]
            for law in LAWS}
    assert peak["absmc_blf"] < peak["absmc_qf"]
    assert peak["absmc_blf"] < peak["pd"] < peak["absmc_qf"]
    assert max(late.values()) / min(late.values()) < 1.02


def test_c9_c10_start_torque_and_smoothness(runs):
    tau0 = {law: abs(runs[law, "observer"][0].u[0, 0]) for law in LAWS}
    tv = {law: runs[law, "observer"][1]["control"]["total_variation"][0] for law in LAWS}
    assert tau0["absmc_blf"] > tau0["absmc_qf"]                      # 11.28 vs 9.30 N·m
    assert tv["absmc_qf"] < 2 * tv["pd"] and tv["absmc_blf"] < 2 * tv["pd"]


@pytest.mark.parametrize("law", ["absmc_qf", "absmc_blf"])
def test_c12_output_constraint_holds(runs, law):
    """|z1_i| / kb_i < 1 at every sample (BLF: the barrier; QF: not designed for it)."""
    rec, _ = runs[law, "observer"]
    ratio = np.abs(rec.q - rec.qd).max(axis=0) / KB
    print(f"\n{law}: max |z1| / kb = {ratio.round(3).tolist()}")
    assert ratio.max() < 1.0


def test_c13_blf_error_does_not_cross_zero_in_the_transient(runs):
    def first_crossing(rec):
        e = hub_error(rec)
        return rec.t[np.flatnonzero(np.sign(e[1:]) != np.sign(e[:-1]))[0] + 1]
    blf, qf = (first_crossing(runs[law, "observer"][0]) for law in ("absmc_blf", "absmc_qf"))
    print(f"\nfirst zero crossing of e: BLF {blf:.3f} s, QF {qf:.3f} s")
    assert blf > 2.0 and qf < 1.0


def test_absmc_vs_pd_with_true_rates_as_measured(runs):
    """The same three laws on true rates (no observer), figures in the table above. All three
    vibrate more than with the observer: x̂(0) = 0 hides the initial rate error, so the first
    torques are gentler. Both ABSMC laws still beat the PD in peak |w(L)| and in tracking after
    2 s; between themselves the order flips (QF below BLF), so C8 holds only with the observer."""
    m = {law: runs[law, "true"][1] for law in LAWS}
    peak = {law: m[law]["outputs"]["tip_deflection"]["max_abs"] for law in LAWS}
    late = {law: m[law]["window"]["max_abs_error"][0] for law in LAWS}
    assert max(peak["absmc_qf"], peak["absmc_blf"]) < peak["pd"]
    assert max(late["absmc_qf"], late["absmc_blf"]) < 0.6 * late["pd"]
    for law in LAWS:
        assert peak[law] > runs[law, "observer"][1]["outputs"]["tip_deflection"]["max_abs"]


def test_blf_holds_the_bound_where_qf_breaks_it():
    """A case where the constraint matters: θ̇(0) = 3 rad/s (z1 grows towards kb = 0.25) and a
    soft hub gain k11 = 0.5. QF leaves the bound; the paper's BLF (as reconstructed) cannot
    prevent it either and stops at the barrier (its Q_B > 0 condition fails near kb); BLF with
    the coupling-cancellation option keeps |z1| < kb. The modal bounds are relaxed to 1 here,
    the case is about the hub."""
    def case(name, **law):
        scen = with_overrides(_load(name), "plant_sim", {"plant.dq0": [3.0, 0.0, 0.0]})
        return with_overrides(scen, "controller", {"law.k": [0.5, 60.0, 60.0], **law})
    blf = {"law.kb": [0.25, 1.0, 1.0], "law.c1": [16.0, 1.0, 1.0]}
    qf = np.abs(hub_error(simulate(case("flexible_absmc_qf"), 3.0))).max()
    with pytest.raises(ControlLawError, match=r"barrier violated: \|z1\| = 0\.25.* for hub"):
        simulate(case("flexible_absmc_blf", **blf), 3.0)
    guarded = np.abs(hub_error(simulate(case("flexible_absmc_blf", **blf,
                                             **{"law.cancel_coupling": True}), 3.0))).max()
    print(f"\nmax |z1| hub: QF {qf:.4f}, BLF + coupling cancellation {guarded:.4f} (kb 0.25)")
    assert qf > 0.25 > guarded


def test_kb_not_above_the_initial_error_is_refused_at_load():
    with pytest.raises(ParameterError, match=r"controller\.law\.kb.*kb\[0\] = 0\.2 must exceed "
                                             r"\|z1\(0\)\| = 0\.2 for hub"):
        with_overrides(_load("flexible_absmc_blf_observer"), "controller",
                       {"law.kb": [0.2, 0.05, 0.05]})


def test_parameter_drift_over_60_s_and_the_sigma_option(all_runs):
    """The paper's law (σ = 0): ĥ1 keeps drifting (driven by the unactuated modal rows) while
    tracking stays fine; σ-modification (an explicit option, off in the paper's scenario)
    bounds ϑ̂ and here even keeps ĥ1 near its true value, at the price of a larger periodic
    tracking error (ϑ̂ no longer carries the full feed-forward). 60 s each with the observer,
    as in the paper."""
    out = {}
    for sigma in SIGMAS:
        rec = all_runs["drift", sigma][1]
        norm, h1 = rec.signal("theta_hat_norm"), rec.signal("theta_hat.h1")
        at = [rec.t.searchsorted(t) for t in (10.0, 20.0, 30.0, 40.0, 50.0)] + [-1]
        late = np.abs(hub_error(rec)[rec.t >= 50.0]).max()
        out[sigma] = norm[at], h1[at], late
        print(f"\nσ = {sigma}: ‖ϑ̂‖ at 10..60 s {norm[at].round(3).tolist()}, ĥ1 "
              f"{h1[at].round(3).tolist()} (true 0.451), max|e| on [50, 60] s {late:.2e}")
    norm, h1, late = out[0.0]
    assert np.all(np.diff(h1) > 0) and h1[-1] > 2 * h1[0]    # drifts, does not settle
    assert late < 1e-3                                        # tracking unaffected
    norm_s, h1_s, late_s = out[0.01]
    assert norm_s.max() < 0.6 and norm_s[-1] < 0.25 * norm[-1] and norm_s[-1] <= norm_s[3]
    assert abs(h1_s[-1] / 0.4508 - 1) < 0.2
    assert late_s < 5e-3
