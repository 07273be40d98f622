"""A lockstep ROS run (nodes in-process, EventsExecutor) equals the offline run."""
from __future__ import annotations

import numpy as np
import pytest

from robotctl_ros.bag.reader import record_from_bag
from robotctl_ros.nodes.inprocess import run_lockstep
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario, with_overrides

FIELDS = ("q", "dq", "u", "signals", "outputs")


RUNS = [
    ("scara_rbfnn_fsmc", 2.0, 2000),     # (the quick inner loop's one; the rest are slow)
    pytest.param("scara_smc", 2.0, 2000, marks=pytest.mark.slow),
    pytest.param("planar_ismc_perturbed", 2.0, 2000, marks=pytest.mark.slow),
    pytest.param("planar_afismc_perturbed", 2.0, 2000, marks=pytest.mark.slow),
    # plant -> observer node -> controller (remapped to observer/joint_states) -> plant
    pytest.param("flexible_absmc_blf_observer", 0.3, 3000, marks=pytest.mark.slow),
    pytest.param("flexible_absmc_qf_observer", 0.1, 1000, marks=pytest.mark.slow),
    # controller remapped to ground_truth/joint_states
    pytest.param("flexible_pd", 0.3, 3000, marks=pytest.mark.slow),
    # voltage commands; the laws read the wrench topic (and the baseline the currents)
    pytest.param("puma_fs_impedance", 0.1, 1000, marks=pytest.mark.slow),
    pytest.param("puma_voltage_impedance", 0.1, 1000, marks=pytest.mark.slow),
    # URDF arms: the 7-joint Panda under computed torque, the UR5e under PD + gravity
    pytest.param("panda_computed_torque", 1.0, 1000, marks=pytest.mark.slow),
    pytest.param("ur5e_pd_gravity", 0.5, 500, marks=pytest.mark.slow),
    # the impedance law at the Panda's tool frame, the table's force on the wrench topic from
    # 1.34 s
    pytest.param("panda_fs_impedance_table", 1.6, 1600, marks=pytest.mark.slow),
]
WRENCH_RUNS = ["two_link_flexible_impedance", "two_link_rigid_impedance"]
#: every scenario a test below runs in lockstep against the offline run (test_plugins: each
#: law has one)
LOCKSTEP_SCENARIOS = {getattr(run, "values", run)[0] for run in RUNS} | \
    set(WRENCH_RUNS)


@pytest.mark.parametrize("name, duration, samples", RUNS)
def test_lockstep_equals_offline(scenario_file, tmp_path, name, duration, samples):
    """max |Δ| ≤ 1e-9 over every recorded array (in practice the runs are bit-identical)."""
    assert_lockstep_equals_offline(load_scenario(scenario_file(name)), tmp_path, duration,
                                   samples)


@pytest.mark.slow
@pytest.mark.parametrize("name", WRENCH_RUNS)
def test_lockstep_equals_offline_with_the_wrench_in_the_loop(scenario_file, tmp_path, name):
    """The two-link arm's laws read the wrench: the force is switched on from the start so the
    wrench topic carries it during the whole comparison."""
    scen = with_overrides(load_scenario(scenario_file(name)), "plant_sim",
                          {"plant.external.on_s": 0.0})
    assert_lockstep_equals_offline(scen, tmp_path, 0.3, 300)


def test_lockstep_equals_offline_with_seeded_sensor_and_actuator_faults(scenario_file, tmp_path):
    """Noise, quantised encoders and saturation come from one seeded generator drawn in the
    same order by the plant node and the offline runner: still bit-identical."""
    scen = with_overrides(load_scenario(scenario_file("scara_smc")), "plant_sim", {
        "faults.seed": 7, "faults.sensor_noise_std": [0.001], "faults.velocity_noise_std": [0.01],
        "faults.encoder_resolution": [0.0005], "faults.saturation": [30.0, 30.0, 60.0]})
    assert_lockstep_equals_offline(scen, tmp_path, 0.5, 500)


def assert_lockstep_equals_offline(scen, tmp_path, duration, samples):
    offline = simulate(scen, duration)
    ros = record_from_bag(run_lockstep(scen, tmp_path / "bag", duration, timeout_s=60.0))
    assert ros.t.size == offline.t.size == samples
    np.testing.assert_array_equal(ros.t, offline.t)
    for field in FIELDS:
        a, b = getattr(ros, field), getattr(offline, field)
        assert a.shape == b.shape and (a.size == 0 or np.abs(a - b).max() <= 1e-9), field
    assert (ros.dq_est is None) == (offline.dq_est is None)
    if offline.dq_est is not None:
        assert np.abs(ros.dq_est - offline.dq_est).max() <= 1e-9
    np.testing.assert_array_equal(ros.qd, offline.qd)
