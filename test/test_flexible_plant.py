"""The flexible-link plant of the scenarios (seed 002): frequencies, what it measures and
publishes, its integration step (convergence check) and the commands it refuses."""
from __future__ import annotations

import numpy as np
import pytest

from plant_sim.simulator import CommandError, Simulator, check_command
from robotctl_ros.params import ParameterError
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario, validate


@pytest.fixture(scope="module")
def scenario():
    from conftest import CONFIG
    return load_scenario(CONFIG / "flexible_absmc_qf.yaml")


def test_scenario_plant_frequencies_are_the_papers_in_rad_per_s(scenario):
    """10.32 and 77.31 rad/s within 0.5 % (L = 1.00232 m, the least-squares length)."""
    _, plant = scenario.plant()
    np.testing.assert_allclose(plant.model.omega, [10.32, 77.31], rtol=0.005)
    print(f"\nω = {plant.model.omega.round(4).tolist()} rad/s, errors "
          f"{(plant.model.omega / [10.32, 77.31] - 1).round(5).tolist()}")


def test_mass_matrix_positive_definite_over_the_state_space(scenario):
    _, plant = scenario.plant()
    rng = np.random.default_rng(0)
    for x1 in rng.normal(size=(500, 3)) * [3.0, 0.3, 0.3]:
        assert np.linalg.eigvalsh(plant.model.mass_matrix(x1)).min() > 0


def test_energy_conserved_without_damping_through_the_simulator(scenario):
    nodes = {**scenario.nodes, "plant_sim": {
        **scenario.nodes["plant_sim"], "plant.model.gamma0": 0.0, "plant.model.gamma1": 0.0,
        "plant.model.b": 0.0, "plant.dq0": [2.0, 0.0, 0.0], "plant.q0": [0.0, 0.01, 0.001]}}
    sim_params, plant = validate(scenario.path, nodes).plant()
    sim = Simulator(plant, sim_params)
    E0 = plant.model.energy(sim.x[:3], sim.x[3:])
    worst = 0.0
    for _ in range(20000):  # 2 s at 10 kHz, zero torque
        sim.advance(np.zeros(3))
        worst = max(worst, abs(plant.model.energy(sim.x[:3], sim.x[3:]) - E0))
    assert worst / E0 < 1e-9
    print(f"\nrelative energy drift over 2 s: {worst / E0:.2e}")


def test_integration_step_converged_in_closed_loop(scenario):
    """The internal step the scenarios use (1 RK4 step per 0.1 ms sample) against 2 and 16
    substeps in a closed QF loop over 1 s: RK4's fourth order shows (the 1→16 difference is
    ≈ 16x the 2→16 one) and the state differs by < 1e-9, far below any figure reported."""
    runs = {}
    for sub in (1, 2, 16):
        nodes = {**scenario.nodes, "plant_sim": {**scenario.nodes["plant_sim"],
                                                  "substeps": sub}}
        runs[sub] = simulate(validate(scenario.path, nodes), 1.0)
    d1 = np.abs(np.hstack([runs[1].q, runs[1].dq]) - np.hstack([runs[16].q, runs[16].dq]))
    d2 = np.abs(np.hstack([runs[2].q, runs[2].dq]) - np.hstack([runs[16].q, runs[16].dq]))
    print(f"\nmax |x(1 substep) - x(16)| = {d1.max():.2e}, |x(2) - x(16)| = {d2.max():.2e}")
    assert d1.max() < 1e-9
    assert 8 < d1.max() / d2.max() < 32


def test_a_step_too_coarse_for_the_fastest_mode_is_refused(scenario):
    nodes = {**scenario.nodes, "plant_sim": {**scenario.nodes["plant_sim"], "period_s": 0.02}}
    nodes["controller"] = {**nodes["controller"], "period_s": 0.02}
    with pytest.raises(ParameterError, match=r"plant_sim\.substeps.*too coarse"):
        validate(scenario.path, nodes)


def test_measures_positions_only_and_publishes_truth_and_tip(scenario):
    _, plant = scenario.plant()
    x = np.array([0.3, 0.01, -0.002, 0.5, 0.2, -0.1])
    q, dq = plant.measure(x)
    assert dq is None and q.tolist() == x[:3].tolist()
    names, qt, dqt = plant.ground_truth(x)
    assert names == ("hub", "mode1", "mode2") and dqt.tolist() == x[3:].tolist()
    w, dw, tx, ty = plant.outputs(0.0, x)
    assert w == pytest.approx(plant.model.phi_tip @ x[1:3])
    assert dw == pytest.approx(plant.model.phi_tip @ x[4:])
    L = plant.model.p.L
    assert (tx, ty) == pytest.approx((L * np.cos(0.3) - w * np.sin(0.3),
                                      L * np.sin(0.3) + w * np.cos(0.3)))   # eq. (1) at x = L
    assert plant.actuated == (True, False, False)


def test_torque_on_a_mode_is_refused_by_name(scenario):
    _, plant = scenario.plant()
    check_command([1.0, 0.0, -0.0], plant.joint_names, "commands/effort", plant.actuated)
    with pytest.raises(CommandError, match=r"commands/effort: 0.5 for mode1 .*no actuator"):
        check_command([1.0, 0.5, 0.0], plant.joint_names, "commands/effort", plant.actuated)


def test_rates_from_joint_states_are_refused_at_load(scenario):
    """The plant has no rate sensors, so a controller on joint_states would have no rates."""
    nodes = {**scenario.nodes, "robotctl": {**scenario.nodes["robotctl"],
                                            "controller_input": "joint_states"}}
    with pytest.raises(ParameterError, match=r"robotctl\.controller_input.*measures no "
                                             r"velocities"):
        validate(scenario.path, nodes)
