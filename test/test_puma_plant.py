"""The voltage-driven PUMA plant (seed 003): contact with the wall, what it measures, and the
inputs it refuses."""
from __future__ import annotations

import numpy as np
import pytest

from plant_sim.simulator import CommandError, check_command
from robotctl_ros.params import ParameterError
from robotctl_ros.scenario import load_scenario, with_overrides

Q0 = np.array([2.3358, 1.5480, 0.1431, -1.6952, 0.7725, -0.6125])


@pytest.fixture(scope="module")
def scenario():
    from conftest import CONFIG
    return load_scenario(CONFIG / "puma_fs_impedance.yaml")


def test_contact_torque_is_the_gradient_of_the_wall_spring(scenario):
    """While p_x > x_e, the joint torque of the contact is ∂/∂q ½ k_e (p_x - x_e)² = J_vᵀ F_e;
    outside it is zero, and the wrench carries f_e along +x (the force on the wall)."""
    _, plant = scenario.plant()
    wall = plant.params.wall
    rng = np.random.default_rng(0)
    h = 1e-7
    seen = 0
    for _ in range(400):
        q = Q0 + rng.normal(scale=0.3, size=6)
        q[0] += 0.5  # towards +x: about half of the samples touch the wall
        depth = plant.model.fk(q)[0][0] - wall.x_e
        f, tau = plant.contact(q)
        if depth <= 0:
            assert f == 0.0 and not tau.any()
            continue
        seen += 1

        def energy(qq):
            return 0.5 * wall.k_e * max(plant.model.fk(qq)[0][0] - wall.x_e, 0.0) ** 2
        grad = [(energy(q + h * e) - energy(q - h * e)) / (2 * h) for e in np.eye(6)]
        np.testing.assert_allclose(tau, grad, atol=1e-5)
        assert f == pytest.approx(wall.k_e * depth)
        x = np.concatenate([q, np.zeros(12)])
        np.testing.assert_allclose(plant.wrench(0.0, x), [f, 0, 0, 0, 0, 0])
    assert seen > 20


def test_measures_angles_rates_and_currents_and_reports_the_task_pose(scenario):
    _, plant = scenario.plant()
    x = plant.initial_state()
    q, dq = plant.measure(x)
    assert q.tolist() == list(plant.params.q0) and not dq.any()
    np.testing.assert_array_equal(plant.measured_effort(x, np.zeros(6)), plant.params.I0)
    names, qt, dqt = plant.ground_truth(x)
    assert names[6:] == ("x", "y", "z", "phi_x", "phi_y", "phi_z")
    np.testing.assert_allclose(qt[6:], [0.4, -0.2, 0.4, np.pi / 2, np.pi / 4, 0], atol=1e-4)
    assert plant.input_kind == "voltage" and plant.wrench_frame == "base"


def test_holding_currents_keep_the_arm_still_and_voltages_are_clamped(scenario):
    _, plant = scenario.plant()
    x = plant.initial_state()
    hold = np.array(plant.params.motors.R) * np.array(plant.params.I0)  # R I_a(0): no motion
    assert np.abs(plant.derivative(0.0, x, hold)[6:12]).max() < 0.01     # rad/s² (I0 rounded)
    clamped = plant.derivative(0.0, x, np.full(6, 500.0))[12:]
    at_limit = plant.derivative(0.0, x, np.full(6, 60.0))[12:]
    np.testing.assert_array_equal(clamped, at_limit)


def test_a_start_inside_the_wall_is_refused(scenario):
    with pytest.raises(ParameterError, match=r"plant_sim\.plant\.q0': puts the end effector at "
                                             r"x = 0\.4000 m, inside the wall \(x_e = 0\.3 m\)"):
        with_overrides(scenario, "plant_sim", {"plant.wall.x_e": 0.3})
    with pytest.raises(ParameterError, match=r"plant\.q0.*inside the wall \(x_e = 0\.55 m\)"):
        with_overrides(scenario, "plant_sim", {"plant.q0": [2.949, 3.008, -1.077, -1.963,
                                                           0.333, -0.152]})  # x = 0.85 m


@pytest.mark.parametrize("data, problem", [
    ([1.0] * 5, r"commands/voltage: expected 6 values"),
    ([1.0, 2.0, float("nan"), 0.0, 0.0, 0.0], r"commands/voltage: non-finite value nan for "
                                               r"joint3 \(index 2\)"),
    ([1.0, 2.0, 0.0, float("inf"), 0.0, 0.0], r"non-finite value inf for joint4"),
])
def test_bad_voltage_commands_are_rejected(scenario, data, problem):
    _, plant = scenario.plant()
    with pytest.raises(CommandError, match=problem):
        check_command(data, plant.joint_names, "commands/voltage", plant.actuated)


def test_over_ros_the_plant_takes_voltages_and_publishes_currents_and_the_wall_force(
        scenario, tmp_path):
    """A lockstep ROS run's bag: commands on commands/voltage, armature currents as the
    joint_states effort (I_a(0) at the first sample), the wrench in the base frame."""
    from robotctl_ros.bag.reader import read_topics
    from robotctl_ros.nodes.inprocess import run_lockstep
    run_lockstep(scenario, tmp_path / "bag", 0.02, timeout_s=60.0)
    topics = read_topics(tmp_path / "bag")
    assert len(topics["/commands/voltage"]) == 200 and "/commands/effort" not in topics
    np.testing.assert_array_equal(topics["/joint_states"][0].effort, scenario.plant()[1].params.I0)
    assert {m.header.frame_id for m in topics["/wrench"]} == {"base"}
    assert topics["/reference"][0].name == ["x", "y", "z", "phi_x", "phi_y", "phi_z"]

