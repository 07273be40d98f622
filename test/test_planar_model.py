"""3-DOF planar arm (seed 001): kinematics, dynamics, against the docs/models/scara_and_planar.md
(B.1, B.5)."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import CONFIG
from plant_sim.integrators import rk4_zoh
from robotctl_ros.models.planar3 import KinematicsError
from robotctl_ros.scenario import load_scenario, with_overrides

SCENARIO = load_scenario(CONFIG / "planar_ismc.yaml")
PLANT = SCENARIO.plant()[1]
MODEL = SCENARIO.controller().model
RNG = np.random.default_rng(7)


def test_nominal_and_plant_models_are_separate():
    perturbed = load_scenario(CONFIG / "planar_ismc_perturbed.yaml")
    assert perturbed.plant()[1].model.p.m == (1.2, 1.2, 1.2)
    assert perturbed.controller().model.p.m == (1.0, 1.0, 1.0)
    assert MODEL.p == PLANT.model.p


def test_unit_vector_of_models_file():
    th, dth = np.array([np.pi / 4, np.pi / 3, -np.pi / 4]), np.array([0.2, -0.1, 0.3])
    np.testing.assert_allclose(MODEL.mass_matrix(th), [[1.776921, 1.137603, 0.543461],
                                                       [1.137603, 1.088284, 0.524142],
                                                       [0.543461, 0.524142, 0.51]], atol=1e-6)
    np.testing.assert_allclose(MODEL.coriolis_matrix(th, dth) @ dth,
                               [0.003059, 0.004407, 0.000066], atol=1e-6)
    np.testing.assert_allclose(MODEL.gravity(th), [3.193895, -0.270928, 0.49], atol=1e-6)
    np.testing.assert_allclose(MODEL.forward_kinematics(th), [0.189658, 0.507812, 1.047198],
                               atol=1e-6)
    assert MODEL.det_jacobian(th) == pytest.approx(0.034641, abs=1e-6)
    np.testing.assert_allclose(MODEL.inverse_kinematics(MODEL.forward_kinematics(th), -1),
                               [1.832596, -1.047198, 0.261799], atol=1e-6)


def random_configurations(n=500):
    th = RNG.uniform(-np.pi, np.pi, (n, 3))
    return th[np.abs(np.sin(th[:, 1])) > 1e-3]


@pytest.mark.parametrize("elbow", [1, -1])
def test_fk_ik_round_trip(elbow):
    """FK∘IK ≤ 1e-12 m (and rad) on random reachable poses, on both elbow branches."""
    for th in random_configurations():
        pose = MODEL.forward_kinematics(th)
        back = MODEL.forward_kinematics(MODEL.inverse_kinematics(pose, elbow))
        d = back - pose
        d[2] = np.angle(np.exp(1j * d[2]))
        assert np.abs(d).max() <= 1e-12
        if np.sign(np.sin(th[1])) == elbow:  # the matching branch returns θ itself
            diff = np.angle(np.exp(1j * (MODEL.inverse_kinematics(pose, elbow) - th)))
            assert np.abs(diff).max() <= 1e-9


def test_dh_chain_equals_closed_form_and_jacobians_equal_finite_differences():
    h = 1e-6
    for th in random_configurations(100):
        T = MODEL.dh_chain(th)
        fk = MODEL.forward_kinematics(th)
        np.testing.assert_allclose(T[:2, 3], fk[:2], atol=1e-15)
        assert np.arctan2(T[1, 0], T[0, 0]) == pytest.approx(np.angle(np.exp(1j * fk[2])))
        J = np.column_stack([(MODEL.forward_kinematics(th + h * e) -
                              MODEL.forward_kinematics(th - h * e)) / (2 * h) for e in np.eye(3)])
        np.testing.assert_allclose(MODEL.jacobian(th), J, atol=1e-8)
        dth = RNG.normal(size=3)
        Jd = (MODEL.jacobian(th + h * dth) - MODEL.jacobian(th - h * dth)) / (2 * h)
        np.testing.assert_allclose(MODEL.jacobian_dot(th, dth), Jd, atol=1e-7)
        assert np.linalg.det(MODEL.jacobian(th)) == pytest.approx(MODEL.det_jacobian(th),
                                                                 abs=1e-15)


@pytest.mark.parametrize("theta2", [0.0, np.pi, -np.pi, 1e-9])
def test_singular_configurations_raise(theta2):
    th = np.array([0.3, theta2, -0.2])
    assert np.linalg.matrix_rank(MODEL.jacobian(th), tol=1e-6) == 2
    with pytest.raises(KinematicsError, match=r"θ = \[0\.3, .*\] rad is singular \(elbow θ2"):
        MODEL.check_regular(th)
    MODEL.check_regular(np.array([0.3, 0.7, 0.0]))  # θ3 = 0 is not singular


@pytest.mark.parametrize("pose", [(0.7, 0.0, 0.0), (0.0, -0.61, 1.0), (0.2, 0.0, 0.0)])
def test_unreachable_pose_raises_naming_it(pose):
    if pose == (0.2, 0.0, 0.0):  # wrist at the base: reachable (|L1 - L2| = 0)
        MODEL.inverse_kinematics(np.array(pose))
        return
    with pytest.raises(KinematicsError, match=rf"pose \(X, Y, φ\) = \({pose[0]:.6g} m, "
                                              rf"{pose[1]:.6g} m, .*unreachable"):
        MODEL.inverse_kinematics(np.array(pose))


def test_mass_matrix_spd_and_skew_symmetry():
    h = 1e-6
    for th in RNG.uniform(-np.pi, np.pi, (300, 3)):
        M = MODEL.mass_matrix(th)
        assert np.array_equal(M, M.T) and np.linalg.eigvalsh(M).min() > 0.15  # B.5: 0.1555
        dth = RNG.normal(size=3)
        Md = (MODEL.mass_matrix(th + h * dth) - MODEL.mass_matrix(th - h * dth)) / (2 * h)
        N = Md - 2 * MODEL.coriolis_matrix(th, dth)
        assert abs(dth @ N @ dth) < 1e-8 and np.abs(N + N.T).max() < 1e-8  # FD error ~1e-10


def test_energy_conserved_without_damping():
    """τ = 0, free swing from θ = (0.2, 0.5, -0.3) at rest, RK4 1 ms, 10 s: drift < 1e-9 J
    (reconstruction: E0 = 3.249110 J, drift 2.9e-12 J)."""
    x = np.array([0.2, 0.5, -0.3, 0.0, 0.0, 0.0])
    E0 = PLANT.model.energy(x[:3], x[3:])
    assert E0 == pytest.approx(3.249110, abs=1e-6)
    drift = 0.0
    for k in range(10_000):
        x = rk4_zoh(PLANT.derivative, k * 1e-3, x, np.zeros(3), 1e-3, 1)
        drift = max(drift, abs(PLANT.model.energy(x[:3], x[3:]) - E0))
    assert drift < 1e-9


def test_circle_reference_is_consistent():
    """θ_d tracks the circle through FK; θ̇_d, θ̈_d equal finite differences of θ_d."""
    ref = SCENARIO.controller().reference
    h = 1e-5
    for t in np.linspace(0, 6.3, 20):
        d = ref.sample(t)
        x = MODEL.forward_kinematics(d.q)
        np.testing.assert_allclose(x, [0.35 + 0.1 * np.cos(t), 0.2 + 0.1 * np.sin(t), 0.0],
                                   atol=1e-12)
        np.testing.assert_allclose(d.dq, (ref.sample(t + h).q - ref.sample(t - h).q) / (2 * h),
                                   atol=1e-8)
        np.testing.assert_allclose(d.ddq, (ref.sample(t + h).dq - ref.sample(t - h).dq) /
                                   (2 * h), atol=1e-7)
    q0 = np.array(SCENARIO.nodes["plant_sim"]["plant.q0"])
    np.testing.assert_allclose(q0, ref.sample(0.0).q, atol=1e-15)


def test_unreachable_circle_rejected():
    with pytest.raises(Exception, match=r"controller\.reference.*circle not trackable.*"
                                        r"unreachable"):
        with_overrides(SCENARIO, "controller", {"reference.radius": 0.3})
