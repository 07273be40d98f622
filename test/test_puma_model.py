"""PUMA 560 kinematics and dynamics on Pinocchio (seed 003; docs/models/puma_pmdc.md 1.1-1.3,
5.1) and the PMDC drives (1.4): the reconstruction's numbers, and the structural properties."""
from __future__ import annotations

import numpy as np
import pytest

from plant_sim.integrators import rk4_zoh
from robotctl_ros.scenario import load_scenario

Q0 = np.array([2.3358, 1.5480, 0.1431, -1.6952, 0.7725, -0.6125])


@pytest.fixture(scope="module")
def plant():
    from conftest import CONFIG
    return load_scenario(CONFIG / "puma_fs_impedance.yaml").plant()[1]


@pytest.fixture(scope="module")
def model(plant):
    from robotctl_ros.models.puma560 import Puma560Model
    return Puma560Model(plant.params.model)  # link-only (no armature), as the reconstruction


def test_forward_kinematics_of_q0_is_the_papers_initial_pose(model):
    """Seed 003: x(0) = [0.4, -0.2, 0.4, π/2, π/4, 0]; q0 is given to 4 decimals, so 1e-4."""
    np.testing.assert_allclose(model.pose(Q0), [0.4, -0.2, 0.4, np.pi / 2, np.pi / 4, 0.0],
                               atol=1e-4)


def test_mass_matrix_gravity_and_jacobian_at_q0_match_the_models_file(model):
    np.testing.assert_allclose(np.diag(model.mass_matrix(Q0)),
                               [1.85964, 2.02088, 0.36089, 0.00174, 0.00064, 0.00004], atol=1e-5)
    assert model.mass_matrix(Q0)[0, 1] == pytest.approx(-0.67710, abs=1e-5)
    np.testing.assert_allclose(model.gravity(Q0), [0, -8.906, -8.731, -0.0194, 0.0049, 0],
                               atol=1e-3)
    _, J_a = model.analytical_jacobian(Q0)
    np.testing.assert_allclose(J_a[:, 1], [0.2770, -0.2886, -0.4213, 1.0201, 0.6926, 0.7213],
                               atol=1e-4)


def test_jacobians_equal_finite_differences(model):
    rng = np.random.default_rng(0)
    h = 1e-6
    for q in [Q0] + list(rng.uniform(-1.2, 1.2, size=(5, 6))):
        x, J_a = model.analytical_jacobian(q)
        J = model.jacobian(q)
        fd = np.empty((6, 6))
        fd_w = np.empty((3, 6))
        for j in range(6):
            dq = np.zeros(6)
            dq[j] = h
            fd[:, j] = (model.pose(q + dq) - model.pose(q - dq)) / (2 * h)
            Rp, Rm = model.fk(q + dq)[1], model.fk(q - dq)[1]
            W = (Rp - Rm) / (2 * h) @ model.fk(q)[1].T                  # [ω]x
            fd_w[:, j] = [W[2, 1], W[0, 2], W[1, 0]]
        np.testing.assert_allclose(J_a, fd, atol=1e-7)
        np.testing.assert_allclose(J[:3], fd[:3], atol=1e-7)
        np.testing.assert_allclose(J[3:], fd_w, atol=1e-7)


def test_mass_matrix_spd_and_the_skew_property(model):
    """D(q) symmetric positive definite; q̇ᵀ(Ḋ - 2C)q̇ = 0 with Ḋ by central differences."""
    rng = np.random.default_rng(1)
    h = 1e-6
    for _ in range(20):
        q, dq = rng.uniform(-np.pi, np.pi, 6), rng.normal(size=6)
        D = model.mass_matrix(q)
        assert np.array_equal(D, D.T) and np.linalg.eigvalsh(D).min() > 0
        Ddot = (model.mass_matrix(q + h * dq) - model.mass_matrix(q - h * dq)) / (2 * h)
        N = Ddot - 2 * model.coriolis_matrix(q, dq)
        assert abs(dq @ N @ dq) < 1e-7 * (1 + np.abs(Ddot).max())
        np.testing.assert_allclose(model.coriolis_matrix(q, dq) @ dq + model.gravity(q),
                                   model.bias(q, dq), atol=1e-10)


def test_gravity_is_the_gradient_of_the_potential_energy(model):
    rng = np.random.default_rng(2)
    h = 1e-6
    for q in rng.uniform(-np.pi, np.pi, size=(10, 6)):
        grad = [(model.potential_energy(q + h * e) - model.potential_energy(q - h * e)) / (2 * h)
                for e in np.eye(6)]
        np.testing.assert_allclose(model.gravity(q), grad, atol=1e-6)


def test_motor_locked_rotor_and_free_running_steady_states(plant):
    """The plant's motor equations (its derivative kernel) against the Pinocchio model with the
    rotor armature. Locked rotor (q̇ = 0): I_a → V/R and the joint torque K_m V/(R r) drives
    the links. Free running (θ̇_m = K_m V / (R B_m + K_m K_b), I_a = B_m θ̇_m / K_m): İ_a = 0
    and the motors give the links no torque. The amplifier clamps at ±v_max."""
    p = plant.params.motors
    V = np.full(6, 12.0)
    R, Km, Kb, Bm, r = (np.array(getattr(p, k)) for k in ("R", "K_m", "K_b", "B_m", "r"))
    q0 = np.array(plant.params.q0)

    def locked(t, I, u):
        return plant.derivative(t, np.concatenate([q0, np.zeros(6), I]), u)[12:]
    I = np.zeros(6)
    for _ in range(200):  # 20 ms = 25 electrical time constants
        I = rk4_zoh(locked, 0.0, I, V, 1e-4, 1)
    np.testing.assert_allclose(I, V / R, rtol=1e-9)
    x = np.concatenate([q0, np.zeros(6), V / R])
    np.testing.assert_allclose(plant.derivative(0.0, x, V)[6:12], plant.model.forward_dynamics(
        q0, np.zeros(6), Km * V / (R * r)), rtol=1e-12, atol=1e-12)

    speed = Km * V / (R * Bm + Km * Kb)
    x = np.concatenate([q0, r * speed, Bm * speed / Km])
    d = plant.derivative(0.0, x, V)
    np.testing.assert_allclose(d[12:], 0.0, atol=1e-12)
    np.testing.assert_allclose(d[6:12], plant.model.forward_dynamics(q0, r * speed, np.zeros(6)),
                               rtol=1e-12, atol=1e-12)
    u = np.array([-80.0, -60, 0, 59, 60, 90])
    np.testing.assert_array_equal(plant.derivative(0.0, x, u),
                                  plant.derivative(0.0, x, np.clip(u, -60, 60)))


@pytest.mark.slow
def test_compiled_dynamics_equal_pinocchio_at_random_states(plant):
    """The kernels' D(q) + J_m r⁻², C q̇ + g, q̈ (composite bodies, Newton-Euler, Cholesky),
    pose and J_a equal Pinocchio's CRBA, RNEA, ABA and frame Jacobian to <= 1e-10 relative."""
    from robotctl_ros.kernels import puma as kernels
    ref = plant.model
    mp, w = ref.pack(), np.zeros(kernels.PLANT_WORK)
    arm = plant.drives.armature
    rng = np.random.default_rng(4)
    for _ in range(200):
        q, dq, tau = rng.uniform(-np.pi, np.pi, 6), rng.normal(scale=3.0, size=6), \
            rng.normal(scale=20.0, size=6)
        D, b = np.empty(36), np.empty(6)
        kernels.mass_and_bias(mp, q, dq, arm, w, D, b)
        D_ref = ref.mass_matrix(q)
        np.testing.assert_allclose(D.reshape(6, 6), D_ref, rtol=0,
                                   atol=1e-10 * np.abs(D_ref).max())
        b_ref = ref.bias(q, dq)
        np.testing.assert_allclose(b, b_ref, rtol=0, atol=1e-10 * np.abs(b_ref).max())
        ddq = tau.copy()
        kernels.frames(mp, q, 0, w, 0)
        kernels.forward_dynamics(mp, dq, 0, arm, 0, w, ddq, 0)
        ddq_ref = ref.forward_dynamics(q, dq, tau)
        np.testing.assert_allclose(ddq, ddq_ref, rtol=0, atol=1e-10 * np.abs(ddq_ref).max())
        pose_ref, J_ref = ref.analytical_jacobian(q)
        x, J = np.empty(6), np.empty(36)
        kernels.pose(w, 0, x, 0)
        kernels.analytical_jacobian(w, 0, x, 0, J, 0)
        np.testing.assert_allclose(x, pose_ref, rtol=0, atol=1e-12)
        np.testing.assert_allclose(J.reshape(6, 6), J_ref, rtol=0,
                                   atol=1e-10 * np.abs(J_ref).max())


def test_euler_rate_matrix_inverse_in_closed_form():
    from robotctl_ros.models.task_space import euler_rate_matrix, euler_rate_matrix_inverse
    for phi in np.random.default_rng(3).uniform(-1.4, 1.4, size=(50, 3)):
        np.testing.assert_allclose(euler_rate_matrix(phi) @ euler_rate_matrix_inverse(phi),
                                   np.eye(3), atol=1e-12)
