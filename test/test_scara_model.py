"""SCARA model and plant against the docs/models/scara_and_planar.md (A.1, A.5) and mechanics."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import CONFIG
from parallel import simulate_all
from plant_sim.integrators import rk4_zoh
from robotctl_ros.kernels.rigid import SCARA_PLANT, rigid_input
from robotctl_ros.scenario import load_scenario, with_overrides

SCENARIO = load_scenario(CONFIG / "scara_rbfnn_fsmc.yaml")
PLANT = SCENARIO.plant()[1]
MODEL = PLANT.model


def test_unit_vector_of_models_file():
    q, dq = np.array([0.3, -0.5, 0.2]), np.array([1.0, 0.5, -0.3])
    np.testing.assert_allclose(MODEL.mass_matrix(q), [[8.510330, 3.755165, 0],
                                                      [3.755165, 2, 0], [0, 0, 1]], atol=1e-6)
    np.testing.assert_allclose(MODEL.coriolis_matrix(q, dq) @ dq, [1.198564, -0.958851, 0],
                               atol=1e-6)
    np.testing.assert_allclose(MODEL.gravity(q), [0, 0, 9.8])
    # the plant's input τ = u - f(q̇, t) - τ_d(t) at u = 0: friction f and disturbance τ_d
    tau = np.empty(3)
    rigid_input(0.1, np.concatenate([q, dq]), np.zeros(3), PLANT.pack(), SCARA_PLANT.offsets, 3,
                tau, 0)
    np.testing.assert_allclose(-tau, np.array([13.086561, 7.086561, -2.913439]) + 0.993347,
                               atol=1e-6)


def test_mass_matrix_spd_at_random_q():
    rng = np.random.default_rng(0)
    for q in rng.uniform(-np.pi, np.pi, (500, 3)):
        M = MODEL.mass_matrix(q)
        assert np.array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0.18  # reconstruction: min eig 0.1849 at q2 = 0


def test_forward_dynamics_equals_solve():
    rng = np.random.default_rng(1)
    for _ in range(200):
        q, dq, tau = rng.normal(size=(3, 3))
        ref = np.linalg.solve(MODEL.mass_matrix(q),
                              tau - MODEL.coriolis_matrix(q, dq) @ dq - MODEL.gravity(q))
        np.testing.assert_allclose(MODEL.forward_dynamics(q, dq, tau), ref, rtol=1e-12,
                                   atol=1e-12)


def test_mdot_minus_2c_skew_symmetric():
    rng = np.random.default_rng(2)
    h = 1e-6
    for _ in range(100):
        q, dq = rng.normal(size=(2, 3))
        Mdot = (MODEL.mass_matrix(q + h * dq) - MODEL.mass_matrix(q - h * dq)) / (2 * h)
        N = Mdot - 2 * MODEL.coriolis_matrix(q, dq)
        assert np.abs(N + N.T).max() < 1e-8


def frictionless_plant():
    zero = [0.0, 0.0, 0.0]
    return with_overrides(SCENARIO, "plant_sim", {
        "plant.friction.viscous": zero, "plant.friction.coulomb": zero,
        "plant.friction.time_amplitude": zero, "plant.disturbance.amplitude": zero}).plant()[1]


def test_energy_conserved_without_friction_and_disturbance():
    """RK4 at 1 ms over 10 s; stated tolerance 1e-8 J (the reconstruction reached 7.2e-10 J)."""
    plant = frictionless_plant()
    x = np.array([0.3, -0.5, 0.2, 1.0, -2.0, 0.5])
    u = np.array([0.0, 0.0, 0.0])
    E0 = plant.model.energy(x[:3], x[3:])
    assert E0 == pytest.approx(2.829835, abs=1e-6)
    drift = 0.0
    for k in range(10_000):
        x = rk4_zoh(plant.derivative, k * 1e-3, x, u, 1e-3, 1)
        drift = max(drift, abs(plant.model.energy(x[:3], x[3:]) - E0))
    assert drift < 1e-8


@pytest.mark.slow
def test_substep_convergence(scenario_file):
    """Over the 10 s closed loop, 1 RK4 substep per 1 ms sample differs from 16 by < 1e-5
    (rad, m) while 8 and 16 agree to < 1e-6: the solution has converged, and the 1-substep
    error is 0.05 % of the 0.02 reach band. (Coulomb sgn(q̇) limits RK4's order here.)"""
    scen = load_scenario(scenario_file("scara_rbfnn_fsmc"))

    runs = simulate_all({n: (with_overrides(scen, "plant_sim", {"substeps": n}), 10.0)
                         for n in (16, 8, 1)})
    q1, q8, q16 = runs[1].q, runs[8].q, runs[16].q
    assert np.abs(q1 - q16).max() < 1e-5
    assert np.abs(q8 - q16).max() < 1e-6


def test_yaml_parameters_match_models_file(scenario_file):
    """The scenario holds the reconstruction's values (A.1 to A.3)."""
    scen = load_scenario(scenario_file("scara_rbfnn_fsmc"))
    _, plant = scen.plant()
    p = plant.params
    assert p.model.m == (1.0, 1.0, 1.0) and p.model.l == (1.0, 1.0) and p.model.g == 9.8
    assert (p.friction.viscous, p.friction.coulomb, p.friction.time_amplitude,
            p.friction.time_omega) == ((12.0,) * 3, (0.2,) * 3, (3.0,) * 3, 3.0)
    assert (p.disturbance.amplitude, p.disturbance.omega) == ((5.0,) * 3, 2.0)
    law = scen.controller().law.params
    assert law.lam == (2.5, 3.0, 14.0) and law.k_max == (60.0, 40.0, 100.0)
    assert law.sigmoid_slope == 5.0 and law.eta == 1000.0
    assert law.rbf_centres == (-2.0, -1.0, 0.0, 1.0, 2.0)
    assert law.rbf_spreads == (0.1, 0.25, 0.4, 0.55, 0.7)
