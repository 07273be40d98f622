"""Assumed-modes flexible link (seed 002) against the reconstruction (docs/models/flexible_arms.md
A.1.3-A.1.6, A.5): the shared flexible-link machinery for the single-link and two-link issues."""
from __future__ import annotations

import numpy as np
import pytest

from plant_sim.integrators import rk4_zoh
from robotctl_ros.models.flexible_link import (
    FlexibleLinkModel,
    FlexibleLinkParams,
    check_modes_resolved,
    parameter_names,
    regressor,
)
from robotctl_ros.params import ParameterError

SEED = dict(EI=6.3, rho=0.32, m_tip=0.1, I_h=0.0025, gamma0=0.05, gamma1=0.01, b=0.1, modes=2)
MODEL = FlexibleLinkModel(FlexibleLinkParams(L=1.0, **SEED))


def test_modal_quantities_of_models_file_at_L_1():
    m = MODEL
    np.testing.assert_allclose(m.lam, [1.527408, 4.185226], atol=1e-6)
    np.testing.assert_allclose(m.sigma, [0.768731, 1.011768], atol=1e-6)
    np.testing.assert_allclose(m.omega, [10.351556, 77.720067], atol=1e-6)
    np.testing.assert_allclose(m.C, [1.638443, 1.730870], atol=1e-6)
    np.testing.assert_allclose(m.phi_tip, [2.374540, -1.285431], atol=1e-6)
    np.testing.assert_allclose(m.h, [0.449470, 0.063242], atol=1e-6)
    assert m.J_t == pytest.approx(0.20916667, abs=1e-8)
    np.testing.assert_allclose(m.mode_shapes([0.25, 0.5, 0.75]),
                               [[0.215541, 0.769432, 1.527971], [1.231585, 2.513165, 1.575935]],
                               atol=1e-6)
    np.testing.assert_allclose(m.mode_shapes([0.0], 2)[:, 0], [7.644900, 60.636254], atol=1e-6)
    np.testing.assert_allclose(m.beam_mass, [[0.436156, 0.305231], [0.305231, 0.834767]],
                               atol=1e-6)
    np.testing.assert_allclose(m.D_q, [[1.0933548, 0.0152615], [0.0152615, 60.445827]],
                               atol=1e-6)


def test_frequencies_match_the_paper_within_half_a_percent():
    """10.32 and 77.31 are rad/s (no boundary condition reproduces them as Hz, reconstruction
    A.1.3); with the least-squares length L = 1.00232 m both are within 0.5 %. The round
    L = 1.0 m the reconstruction proposes misses mode 2 by 0.53 %."""
    fit = FlexibleLinkModel(FlexibleLinkParams(L=1.00232, **SEED))
    np.testing.assert_allclose(fit.omega, [10.32, 77.31], rtol=0.005)
    assert abs(MODEL.omega[1] / 77.31 - 1) > 0.005


def test_modes_are_mass_orthonormal_stiffness_diagonal_and_meet_the_boundary_conditions():
    m, p = MODEL, MODEL.p
    x, w = m.modes.x_quad, m.modes.w_quad
    phi = m.mode_shapes(x)
    mass = p.rho * (phi * w) @ phi.T + p.m_tip * np.outer(m.phi_tip, m.phi_tip)
    np.testing.assert_allclose(mass, np.eye(2), atol=1e-12)
    phi2 = m.mode_shapes(x, 2)
    np.testing.assert_allclose(p.EI * (phi2 * w) @ phi2.T, np.diag(m.omega**2), rtol=1e-9,
                               atol=1e-8)
    np.testing.assert_allclose(m.mode_shapes([0.0], 0)[:, 0], 0.0, atol=1e-12)   # w(0) = 0
    np.testing.assert_allclose(m.mode_shapes([0.0], 1)[:, 0], 0.0, atol=1e-12)   # w'(0) = 0
    np.testing.assert_allclose(m.mode_shapes([p.L], 2)[:, 0], 0.0, atol=1e-9)    # w''(L) = 0
    shear = p.EI * m.mode_shapes([p.L], 3)[:, 0]       # EI φ'''(L) = -m ω² φ(L): tip mass
    np.testing.assert_allclose(shear, -p.m_tip * m.omega**2 * m.phi_tip, rtol=1e-8)


def test_mass_matrix_pd_and_christoffel_skew_symmetry():
    rng = np.random.default_rng(3)
    h = 1e-6
    for _ in range(200):
        x1, x2 = rng.normal(size=(2, 3)) * [1.0, 0.05, 0.05]
        M = MODEL.mass_matrix(x1)
        assert np.array_equal(M, M.T) and np.linalg.eigvalsh(M).min() > 0.0025
        Md = (MODEL.mass_matrix(x1 + h * x2) - MODEL.mass_matrix(x1 - h * x2)) / (2 * h)
        N = Md - 2 * MODEL.coriolis_matrix(x1, x2)
        assert np.abs(N + N.T).max() < 1e-8


def test_linearised_open_loop_eigenvalues():
    """Models file A.1.6: 0, -0.4791, -15.402 ± 46.180j, -104.76 ± 84.62j."""
    m = MODEL
    M0 = m.mass_matrix(np.zeros(3))
    K0 = np.diag([0.0, *m.omega**2])
    D0 = np.zeros((3, 3))
    D0[0, 0], D0[1:, 1:] = m.p.b, m.D_q
    A = np.block([[np.zeros((3, 3)), np.eye(3)],
                  [-np.linalg.solve(M0, K0), -np.linalg.solve(M0, D0)]])
    ev = sorted(np.linalg.eigvals(A), key=lambda z: (z.real, z.imag))
    expected = sorted([0, -0.4791, -15.402 + 46.180j, -15.402 - 46.180j,
                       -104.76 + 84.62j, -104.76 - 84.62j], key=lambda z: (z.real, z.imag))
    np.testing.assert_allclose(ev, expected, atol=0.02)


def test_energy_conserved_without_damping():
    """No damping, no torque: RK4 at 0.5 ms over 2 s conserves ½x2ᵀMx2 + ½Σω²q² to 1e-6
    relative (the fast free-hub mode at 135 rad/s bounds the step)."""
    free = FlexibleLinkModel(FlexibleLinkParams(L=1.0, **{**SEED, "gamma0": 0.0,
                                                          "gamma1": 0.0, "b": 0.0}))

    def f(t, x, u):
        return np.concatenate([x[3:], free.forward_dynamics(x[:3], x[3:], 0.0)])

    x = np.array([0.0, 0.01, -0.002, 1.0, 0.0, 0.0])
    E0 = free.energy(x[:3], x[3:])
    drift = 0.0
    for k in range(4000):
        x = rk4_zoh(f, k * 5e-4, x, np.zeros(1), 5e-4, 1)
        drift = max(drift, abs(free.energy(x[:3], x[3:]) - E0))
    assert drift / E0 < 1e-6  # measured 1.1e-7


def test_integration_step_checked_against_the_fastest_mode():
    check_modes_resolved(MODEL, 1e-3, 1)
    with pytest.raises(ParameterError, match=r"substeps.*too coarse.*substeps >= 4"):
        check_modes_resolved(MODEL, 0.05, 1)


def test_forward_dynamics_equals_a_dense_solve():
    """The Schur-complement forward dynamics against np.linalg.solve of eq. (12)."""
    rng = np.random.default_rng(5)
    for _ in range(100):
        x1, x2 = rng.normal(size=(2, 3)) * [1.0, 0.05, 0.05]
        tau = rng.normal() * 10
        rhs = -MODEL.coriolis_matrix(x1, x2) @ x2 - MODEL.damping(x2) - MODEL.stiffness(x1)
        rhs[0] += tau
        np.testing.assert_allclose(MODEL.forward_dynamics(x1, x2, tau),
                                   np.linalg.solve(MODEL.mass_matrix(x1), rhs),
                                   rtol=1e-10, atol=1e-9)


@pytest.mark.parametrize("modes", [1, 2, 3])
def test_regressor_parameterises_the_model_exactly(modes):
    """Eq. (13): M(x1) a + V(x1, x2) v + F(x2) + K(x1) = W(x1, x2, a, v) ϑ for any arguments,
    with ϑ = [J_t, h, μ_q = 1, b, d_ij, k_i] of the model (docs/models/flexible_arms.md A.3.2)."""
    model = FlexibleLinkModel(FlexibleLinkParams(L=1.0, **{**SEED, "modes": modes}))
    theta = model.parameters()
    assert len(theta) == len(parameter_names(modes)) == 3 + 2 * modes + modes * (modes + 1) // 2
    rng = np.random.default_rng(modes)
    for _ in range(50):
        x1, x2, a, v = rng.normal(size=(4, 1 + modes))
        lhs = (model.mass_matrix(x1) @ a + model.coriolis_matrix(x1, x2) @ v
               + model.damping(x2) + model.stiffness(x1))
        np.testing.assert_allclose(regressor(x1, x2, a, v) @ theta, lhs, rtol=1e-12,
                                   atol=1e-9)
