"""The two-link flexible arm (seed 000 b; docs/models/flexible_arms.md B.1.2, B.5): clamped-mass
modes, kinematics, the point-mass Lagrangian (M, C), energy, and the plant's force and outputs."""
from __future__ import annotations

import numpy as np
import pytest

from plant_sim.plants.two_link_flexible import TwoLinkFlexiblePlant
from robotctl_ros.models.two_link_flexible import TwoLinkFlexibleModel, TwoLinkFlexibleParams
from robotctl_ros.params import ParameterError, build
from robotctl_ros.scenario import load_scenario

PUBLIC = dict(rho=(0.2, 0.2), l=(0.5, 0.5), EI=(1.0, 1.0), m_h2=1.0, m_p=0.1, J_h=(0.1, 0.1),
              J_p=0.0005, modes=2, zeta=0.0)
MODEL = TwoLinkFlexibleModel(TwoLinkFlexibleParams(**PUBLIC))
RNG = np.random.default_rng(7)


def random_state(model=MODEL):
    phi = RNG.normal(size=model.n) * np.r_[1.0, 1.0, [0.05] * model.n_modes]
    return phi, RNG.normal(size=model.n)


def test_clamped_mass_modes_match_the_models_file():
    """B.5: f = 0.480, 1.797, 2.178, 15.915 Hz and the mode constants to the 3-4 decimals
    listed (generalised mass = link mass)."""
    f = MODEL.omega / (2 * np.pi)
    print(f"\nclamped-mass frequencies [Hz]: link 1 {f[:2].round(3)}, link 2 {f[2:].round(3)}")
    np.testing.assert_allclose(f, [0.480, 1.797, 2.178, 15.915], atol=6e-4)
    l1, l2 = MODEL.link1, MODEL.link2
    np.testing.assert_allclose(np.r_[l1.phi_tip, l2.phi_tip], [0.1859, 0.2151, 0.8833, -0.0693],
                               atol=6e-5)
    np.testing.assert_allclose(np.r_[l1.dphi_tip, l2.dphi_tip],
                               [0.6571, -0.5604, 2.6413, -10.8526], atol=6e-5)
    np.testing.assert_allclose(np.r_[l1.v, l2.v], [0.0066, 0.0131, 0.0333, 0.0544], atol=6e-5)
    np.testing.assert_allclose(np.r_[l1.w, l2.w], [0.0024, 0.0045, 0.0122, 0.0156], atol=6e-5)


def test_tip_boundary_conditions_and_normalisation():
    for beam in (MODEL.link1, MODEL.link2):
        L, w2 = beam.L, beam.omega**2
        moment = beam.EI * beam.shapes([L], 2)[:, 0] - beam.J_L * w2 * beam.dphi_tip
        shear = beam.EI * beam.shapes([L], 3)[:, 0] + beam.M_L * w2 * beam.phi_tip
        np.testing.assert_allclose(moment, 0.0, atol=1e-9)
        np.testing.assert_allclose(shear, 0.0, atol=1e-8)
        phi = beam.shapes(beam.x_quad)
        mass = (beam.rho * (phi * beam.w_quad) @ phi.T + beam.M_L * np.outer(beam.phi_tip,
                beam.phi_tip) + beam.J_L * np.outer(beam.dphi_tip, beam.dphi_tip))
        np.testing.assert_allclose(mass, beam.m_norm * np.eye(2), atol=1e-12)
        phi2 = beam.shapes(beam.x_quad, 2)
        np.testing.assert_allclose(beam.EI * (phi2 * beam.w_quad) @ phi2.T,
                                   np.diag(beam.stiffness), rtol=1e-8, atol=1e-8)


def test_kinematics_at_the_start_pose_and_the_compensability_identity():
    """B.5: x = (0.5, 0.5) m, det J_θ = l1 l2 sin θ2 = 0.25, J T⁻¹ = [I 0]."""
    phi = np.array([0.0, np.pi / 2, 0, 0, 0, 0])
    x, J, _ = MODEL.end_effector(phi, np.zeros(6))
    np.testing.assert_allclose(x, [0.5, 0.5], atol=1e-15)
    assert np.linalg.det(J[:, :2]) == pytest.approx(0.25, abs=1e-12)
    phi = np.array([0.3, 1.2, 0.01, -0.02, 0.03, 0.005])
    _, J, _ = MODEL.end_effector(phi, np.zeros(6))
    T = np.block([[J[:, :2], J[:, 2:]], [np.zeros((4, 2)), np.eye(4)]])
    np.testing.assert_allclose(J @ np.linalg.inv(T), np.c_[np.eye(2), np.zeros((2, 4))],
                               atol=1e-12)


def test_jacobians_match_finite_differences():
    h = 1e-6
    for _ in range(20):
        phi, dphi = random_state()
        x, J, Jdot = MODEL.end_effector(phi, dphi)
        Jn = np.column_stack([(MODEL.end_effector(phi + h * e, dphi)[0]
                               - MODEL.end_effector(phi - h * e, dphi)[0]) / (2 * h)
                              for e in np.eye(6)])
        Jdn = (MODEL.end_effector(phi + h * dphi, dphi)[1]
               - MODEL.end_effector(phi - h * dphi, dphi)[1]) / (2 * h)
        np.testing.assert_allclose(J, Jn, atol=1e-8)
        np.testing.assert_allclose(Jdot, Jdn, atol=1e-7)


def test_mass_matrix_positive_definite_and_mdot_minus_2c_skew():
    h = 1e-6
    for _ in range(50):
        phi, dphi = random_state()
        M = MODEL.mass_matrix(phi)
        np.testing.assert_allclose(M, M.T, atol=1e-15)
        assert np.linalg.eigvalsh(M).min() > 5e-5
        Mdot = (MODEL.mass_matrix(phi + h * dphi) - MODEL.mass_matrix(phi - h * dphi)) / (2 * h)
        N = Mdot - 2 * MODEL.coriolis_matrix(phi, dphi)
        np.testing.assert_allclose(N, -N.T, atol=1e-7)


def _rk4(model, x, h, steps, tau=(0.0, 0.0), force=(0.0, 0.0)):
    n, tau, force = model.n, np.array(tau), np.array(force)

    def f(z):
        return np.concatenate([z[n:], model.forward_dynamics(z[:n], z[n:], tau, force)])
    for _ in range(steps):
        k1 = f(x)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h / 2 * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def test_energy_is_conserved_without_damping_and_power_balance_with_inputs():
    x0 = np.r_[0.1, 1.2, 0.01, -0.005, 0.02, 0.001, 1.0, -2.0, 0.3, 0.1, -0.2, 0.5]
    E0 = MODEL.energy(x0[:6], x0[6:])
    x = _rk4(MODEL, x0, 1e-4, 5000)
    drift = abs(MODEL.energy(x[:6], x[6:]) - E0)
    print(f"\nenergy drift over 0.5 s (RK4, h = 0.1 ms): {drift:.2e} J of {E0:.3f} J")
    assert drift < 1e-8 * E0
    # constant τ, F: E(t) - E(0) = τᵀ(θ(t) - θ(0)) + Fᵀ(x(t) - x(0)) (conservative inputs)
    tau, force = np.array([0.05, -0.02]), np.array([0.3, -0.2])
    x = _rk4(MODEL, x0, 1e-4, 2000, tau, force)
    work = tau @ (x[:2] - x0[:2]) + force @ (MODEL.end_effector(x[:6], x[6:])[0]
                                            - MODEL.end_effector(x0[:6], x0[6:])[0])
    assert MODEL.energy(x[:6], x[6:]) - E0 == pytest.approx(work, abs=1e-8)


def test_motor_inertia_adds_to_the_joints_only():
    geared = TwoLinkFlexibleModel(TwoLinkFlexibleParams(**{**PUBLIC, "J_m": (0.01, 0.02)}))
    phi, _ = random_state()
    np.testing.assert_allclose(geared.mass_matrix(phi) - MODEL.mass_matrix(phi),
                               np.diag([0.01, 0.02, 0, 0, 0, 0]), atol=1e-15)
    np.testing.assert_array_equal(geared.omega, MODEL.omega)


def test_the_end_effector_output_is_non_minimum_phase_but_its_zeros_are_fast(scenario_file):
    """Zero dynamics of x = f(θ, e) under joint torques, linearised at the start pose: with the
    end effector held, the link rows (no torque) give (M_ee - M_eθ J_θ⁻¹ J_e) ë + D_ee ė +
    K_ee e = 0. Some zeros lie in the right half plane (exact inversion, w → 0 with e free,
    is unstable), but all are above 50 rad/s, 5x the impedance's ω_n = 10 rad/s: a regulator
    can track x_d far below them (the law's τ2 = lqr)."""
    model = load_scenario(scenario_file("two_link_flexible_impedance")).plant()[1].model
    phi = np.array([0.0, np.pi / 2, 0, 0, 0, 0])
    M, _, k = model.dynamics(phi, np.zeros(6))
    J_th, J_e = k.J[-1][:, :2], k.J[-1][:, 2:]
    M_s = M[2:, 2:] - M[2:, :2] @ np.linalg.solve(J_th, J_e)
    K_ee, D_ee = model.K[2:, 2:], model.D[2:, 2:]
    Z = np.block([[np.zeros((4, 4)), np.eye(4)],
                  [-np.linalg.solve(M_s, K_ee), -np.linalg.solve(M_s, D_ee)]])
    zeros = np.linalg.eigvals(Z)
    print("\nzeros of the end-effector output [rad/s]:", np.round(np.sort_complex(zeros), 1))
    assert zeros.real.max() > 50.0
    assert np.abs(zeros).min() > 50.0


def test_plant_force_wrench_sign_outputs_and_ground_truth(scenario_file):
    plant = load_scenario(scenario_file("two_link_flexible_impedance")).plant()[1]
    ext = plant.params.external
    x = plant.initial_state()
    np.testing.assert_array_equal(plant.force(ext.on_s - 1e-9), 0.0)
    np.testing.assert_array_equal(plant.force(ext.on_s), ext.force)
    np.testing.assert_array_equal(plant.force(ext.off_s), 0.0)
    np.testing.assert_array_equal(plant.wrench(ext.on_s, x)[:2], -np.array(ext.force))
    names, q, dq = plant.ground_truth(x)
    assert names[-2:] == ("tip_x", "tip_y")
    np.testing.assert_allclose(q[-2:], [0.5, 0.5], atol=1e-15)
    out = plant.outputs(ext.on_s, x)
    np.testing.assert_array_equal(out, np.r_[0.0, 0.0, ext.force])
    assert plant.actuated == (True, True, False, False, False, False)


def test_plant_refuses_bad_sizes_and_force_windows():
    base = {"joint_names": ["a", "b", "c", "d", "e", "f"], "q0": [0.0] * 6, "dq0": [0.0] * 6,
            "external.force": [0.0, -0.5], "external.on_s": 2.0, "external.off_s": 1.0,
            **{f"model.{k}": list(v) if isinstance(v, tuple) else v for k, v in PUBLIC.items()}}
    base = {f"plant.{k}": v for k, v in base.items()}
    params = build(TwoLinkFlexiblePlant.Params, base, "plant.")
    with pytest.raises(ParameterError, match="plant.external.off_s"):
        TwoLinkFlexiblePlant(params)
    params = build(TwoLinkFlexiblePlant.Params, {**base, "plant.external.off_s": 3.0,
                                                  "plant.q0": [0.0] * 5}, "plant.")
    with pytest.raises(ParameterError, match="plant.q0"):
        TwoLinkFlexiblePlant(params)
