"""Impedance control of the two-link flexible arm by tracking an impedance trajectory (seed 000 b;
docs/models/flexible_arms.md B.2-B.4): the impedance block, bad input, and the claims I1-I5 for
the chapter's law against the rigid-model baseline, offline at 1 kHz over the 10 s scenario.

Three runs: the law with τ2 = lqr (the scenario), the same law with the literal scalar τ2 of
eq. (33), and the rigid-model baseline. Measured levels, asserted with a margin and printed by
``pytest -s`` (the README quotes them): I1 RMS ‖x - x_d‖ < 1 mm and < 0.1 mm over the last 1 s
(the reconstruction's thresholds). I2: steady yield within 10 % of |F|/K_d = 5 mm. I3: link
vibration after the release ≤ 50 % of the baseline's. The apparent impedance (output-error fit
of M ε̈ + D ε̇ + K ε = F on the y axis, ε = x - x_c): K within 5 %, D within 10 %, M within 35 %;
the M tolerance is justified by how little M shapes the response (a test below). I5: |det J_θ|
> 0.05 m².
"""
from __future__ import annotations

import numpy as np
import pytest

from parallel import simulate_all
from robotctl_ros.blocks.impedance import ImpedanceTrajectory, expm, spd_matrix
from robotctl_ros.params import ParameterError
from robotctl_ros.scenario import load_scenario, with_overrides

pytestmark = pytest.mark.claims


def test_expm_matches_the_closed_form_of_a_rotation_and_a_jordan_block():
    w = 3.0
    R = expm(np.array([[0.0, -w], [w, 0.0]]))
    np.testing.assert_allclose(R, [[np.cos(w), -np.sin(w)], [np.sin(w), np.cos(w)]], atol=1e-14)
    np.testing.assert_allclose(expm(np.array([[-2.0, 1.0], [0.0, -2.0]])),
                               np.exp(-2.0) * np.array([[1.0, 1.0], [0.0, 1.0]]), atol=1e-15)


def test_impedance_trajectory_is_the_exact_step_response():
    """Critically damped (M 1, D 20, K 100): ε(t) = F/K [1 - (1 + ω t) e^{-ω t}], ω = 10."""
    traj = ImpedanceTrajectory(np.eye(2), 20 * np.eye(2), 100 * np.eye(2), 1e-3)
    eps, deps, F = np.zeros(2), np.zeros(2), np.array([0.0, -0.5])
    for _ in range(500):
        eps, deps = traj.advance(eps, deps, F)
    t = 0.5
    assert eps[1] == pytest.approx(-0.005 * (1 - (1 + 10 * t) * np.exp(-10 * t)), abs=1e-15)
    assert eps[0] == 0.0
    np.testing.assert_allclose(traj.acceleration(np.zeros(2), np.zeros(2), F), [0.0, -0.5])


@pytest.mark.parametrize("values, problem", [
    ((1.0, -1.0), "positive definite"), ((1.0, 0.5, 0.4, 1.0), "symmetric"),
    ((1.0, 2.0, 2.0, 1.0), "positive definite"), ((1.0, 2.0, 3.0), "expected 2")])
def test_spd_matrix_refuses_by_name(values, problem):
    with pytest.raises(ParameterError, match=f"'law.K_d'.*{problem}"):
        spd_matrix("law.K_d", values, 2)


@pytest.mark.parametrize("key", ["law.M_d", "law.D_d", "law.K_d"])
def test_a_non_positive_definite_desired_impedance_is_refused_at_load(scenario_file, key):
    scen = load_scenario(scenario_file("two_link_flexible_impedance"))
    with pytest.raises(ParameterError, match=f"'controller.{key}'.*positive definite"):
        with_overrides(scen, "controller", {key: [1.0, 0.0, 0.0, -1.0]})


def _responses(t, F, W, Z):
    """Unit-stiffness responses g of g̈ + 2ζω ġ + ω² g = ω² F for each (ω, ζ) column, each
    discretised exactly for F held over a sample (as recorded, and as x_d is generated)."""
    h = t[1] - t[0]
    P = np.empty((W.size, 2, 3))
    for i, (w, z) in enumerate(zip(W, Z, strict=True)):
        P[i] = expm(h * np.array([[0.0, 1.0, 0.0], [-w * w, -2 * z * w, w * w],
                                  [0.0, 0.0, 0.0]]))[:2]
    g, dg, G = np.zeros(W.size), np.zeros(W.size), np.empty((t.size, W.size))
    for k in range(t.size):
        G[k] = g
        g, dg = (P[:, 0, 0] * g + P[:, 0, 1] * dg + P[:, 0, 2] * F[k],
                 P[:, 1, 0] * g + P[:, 1, 1] * dg + P[:, 1, 2] * F[k])
    return G


def identify(t, F, eps):
    """(M, D, K, rms residual) of the 2nd-order system best reproducing ε from F (output
    error): K in closed form for each (ω_n, ζ), found on a coarse grid (ω_n 4-20 rad/s, ζ
    0.3-2) and refined three times on 11 x 11 grids around the best point (final steps 0.004
    rad/s and 0.0004), so the grid's resolution (< 0.1 % in M) is far below the tolerances."""
    w_axis, z_axis = np.linspace(4, 20, 33), np.linspace(0.3, 2, 35)
    for _ in range(4):
        W, Z = (a.ravel() for a in np.meshgrid(w_axis, z_axis))
        G = _responses(t, F, W, Z)
        K = (G * G).sum(0) / (G * eps[:, None]).sum(0)
        res = ((G / K - eps[:, None]) ** 2).sum(0)
        i = res.argmin()
        dw, dz = (w_axis[1] - w_axis[0]), (z_axis[1] - z_axis[0])
        w_axis = np.linspace(W[i] - dw, W[i] + dw, 11)
        z_axis = np.linspace(Z[i] - dz, Z[i] + dz, 11)
    M = K[i] / W[i] ** 2
    return M, 2 * Z[i] * W[i] * M, K[i], np.sqrt(res[i] / t.size)


@pytest.fixture(scope="module")
def runs():
    from conftest import CONFIG
    scen = {k: load_scenario(CONFIG / f"two_link_{k}_impedance.yaml")
            for k in ("flexible", "rigid")}
    scen["scalar"] = with_overrides(scen["flexible"], "controller", {
        "law.tau2": "scalar", "law.kp": [5.0, 5.0], "law.K_v": [0.5] * 4, "law.epsilon": 0.1})
    records = simulate_all({k: (s, None) for k, s in scen.items()})
    out = {}
    for key, rec in records.items():
        t, lab = rec.t, rec.output_labels
        x_d = np.column_stack([rec.signal("x_d.tip_x"), rec.signal("x_d.tip_y")])
        err = np.linalg.norm(rec.q - x_d, axis=1)
        F = rec.outputs[:, lab.index("force_y")]
        eps = rec.q[:, 1] - rec.qd[:, 1]
        law = scen[key].nodes["controller"]
        steady = (t >= 4.5) & (t < 6.0)
        free = t >= 6.5
        out[key] = dict(
            rms_mm=1e3 * np.sqrt(np.mean(err**2)), max_mm=1e3 * err.max(),
            last_mm=1e3 * np.sqrt(np.mean(err[t >= t[-1] - 1.0] ** 2)),
            yield_mm=1e3 * eps[steady].mean(),
            target_mm=1e3 * scen[key].plant()[1].params.external.force[1] / law["law.K_d"][1],
            vib_mm=1e3 * np.sqrt(np.mean(rec.outputs[free, :2] ** 2, axis=0)),
            ident=identify(t, F, eps),
            ident_x_d=identify(t, F, rec.signal("x_d.tip_y") - rec.qd[:, 1]),
            det_min=np.abs(rec.signal("det_J_theta")).min(),
            saturated=rec.signal("tau_saturated").mean())
    print("\n| law | RMS ‖x − x_d‖ [mm] | last 1 s | max | steady yield [mm] (target) | link "
          "deflection RMS after release [mm] | identified M, D, K | min det J_θ [m²] |\n|"
          + " --- |" * 8)
    for key, m in out.items():
        M, D, K, _ = m["ident"]
        print(f"| {key} | {m['rms_mm']:.3f} | {m['last_mm']:.4f} | {m['max_mm']:.2f} | "
              f"{m['yield_mm']:.3f} "
              f"({m['target_mm']:.1f}) | {m['vib_mm'][0]:.2f}, {m['vib_mm'][1]:.2f} | "
              f"{M:.3f} kg, {D:.2f} N·s/m, {K:.2f} N/m | {m['det_min']:.4f} |")
    return out


def test_i1_the_end_effector_follows_the_impedance_trajectory(runs):
    flex, rigid, scalar = runs["flexible"], runs["rigid"], runs["scalar"]
    assert flex["rms_mm"] < 1.0 and flex["last_mm"] < 0.1
    assert flex["rms_mm"] < rigid["rms_mm"] / 20
    assert flex["saturated"] == 0.0
    # the literal eq. (33) adds no linear damping: it stays far from both thresholds
    assert scalar["rms_mm"] > 5 * flex["rms_mm"] and scalar["last_mm"] > 0.5


def test_i2_the_steady_yield_is_the_designed_one(runs):
    flex, rigid = runs["flexible"], runs["rigid"]
    assert abs(flex["yield_mm"] / flex["target_mm"] - 1) < 0.10
    assert abs(rigid["yield_mm"] / rigid["target_mm"] - 1) > 1.0   # the baseline is far softer


def test_the_identification_recovers_the_designed_impedance_from_x_d(runs):
    """The fit is sound: on the impedance trajectory itself it returns M_d, D_d, K_d, so what
    it reports for the arm is the arm (its tracking error), not the method."""
    M, D, K, _ = runs["flexible"]["ident_x_d"]
    assert (M, D, K) == (pytest.approx(1.0, rel=1e-6), pytest.approx(20.0, rel=1e-6),
                         pytest.approx(100.0, rel=1e-6))


def test_the_apparent_impedance_matches_the_designed_one(runs):
    M, D, K, _ = runs["flexible"]["ident"]
    assert (M, D, K) == (pytest.approx(1.0, rel=0.35), pytest.approx(20.0, rel=0.10),
                         pytest.approx(100.0, rel=0.05))
    assert runs["rigid"]["ident"][2] < 50.0
    assert runs["scalar"]["ident"][1] < 10.0        # the literal τ2: D far below D_d


def test_m_is_the_parameter_the_response_shows_least(runs):
    """Why M's tolerance is 35 % while D's is 10 % and K's 5 %: in the scenario's force
    steps, changing M by 30 % (D, K fixed) moves ε by less RMS than changing D by 10 %, and by
    less than an eighth of the arm's RMS tracking error, so a fit cannot place M closer."""
    t = np.arange(10_000) * 1e-3
    F = np.where((t >= 2.0) & (t < 6.0), -0.5, 0.0)

    def eps(M, D, K):
        w, z = np.sqrt(K / M), D / (2 * np.sqrt(K * M))
        return _responses(t, F, np.array([w]), np.array([z]))[:, 0] / K

    def moved_mm(M, D, K):
        return 1e3 * np.sqrt(np.mean((eps(M, D, K) - eps(1.0, 20.0, 100.0)) ** 2))

    m30, d10 = moved_mm(1.3, 20.0, 100.0), moved_mm(1.0, 22.0, 100.0)
    k5 = moved_mm(1.0, 20.0, 105.0)
    print(f"\nRMS change of ε: M +30 % {m30:.4f} mm, D +10 % {d10:.4f} mm, K +5 % {k5:.4f} mm; "
          f"tracking error {runs['flexible']['rms_mm']:.3f} mm")
    assert m30 < d10 < k5
    assert m30 < runs["flexible"]["rms_mm"] / 8


def test_i3_link_vibration_decays_faster_than_with_the_rigid_baseline(runs):
    flex, rigid = runs["flexible"], runs["rigid"]
    assert np.all(flex["vib_mm"] <= 0.5 * rigid["vib_mm"])


def test_i5_compensability_is_respected(runs):
    assert runs["flexible"]["det_min"] > 0.05 and runs["rigid"]["det_min"] > 0.05
