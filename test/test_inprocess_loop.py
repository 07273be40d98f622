"""The in-process control loop over ROS: the control_loop node with its telemetry process, the
recorded run against the offline run, a user's hardware class, the overload stop; and the lean
topic loop's telemetry options."""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from robotctl_ros.bag.reader import read_topics, record_from_bag
from robotctl_ros.launch import ProcessRunError, run_processes
from robotctl_ros.params import ParameterError
from robotctl_ros.rundir import INPROCESS, record_run
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario, validate, with_overrides

TEST_DIR = Path(__file__).resolve().parent


def with_loop(scen, **values):
    """The scenario with a control_loop section."""
    return validate(scen.path, {**scen.nodes, "control_loop": values})


#: the overload guard off: what these runs check holds whatever the machine's load (CI runs
#: two suites side by side on two cores)
NO_GUARD = {"realtime.max_consecutive_misses": 0, "realtime.max_miss_share": 1.0}


@pytest.mark.wallclock
def test_an_inprocess_run_records_the_offline_run_at_the_telemetry_samples(scenario_file,
                                                                            tmp_path):
    scen = with_loop(load_scenario(scenario_file("flexible_absmc_blf_observer")),  # 10 kHz
                     **NO_GUARD)
    run_processes(scen, tmp_path, 1.0, mode=INPROCESS)
    topics = read_topics(tmp_path / "bag")
    assert "/clock" not in topics and "/commands/effort" not in topics    # telemetry only
    rec = record_from_bag(tmp_path / "bag")
    off = simulate(scen, 1.0)
    every = round(rec.period_s / off.period_s)
    assert every == 50 and len(rec.t) == 200                # 200 Hz of a 10 kHz loop
    k = np.rint(rec.t / off.period_s).astype(int)
    assert np.array_equal(k, np.arange(200) * every)
    for field in ("q", "u", "qd", "signals", "dq_est"):
        assert np.array_equal(getattr(rec, field), getattr(off, field)[k]), field
    stamps = [m.header.stamp.sec for m in topics["/joint_states"]]
    assert min(stamps) > 1_700_000_000                      # wall-clock stamps
    log = (tmp_path / "logs" / "control_loop.log").read_text()
    assert "final loop statistics" in log and "rows lost" not in log     # nothing lost


@pytest.mark.slow
def test_sustained_misses_stop_the_loop_with_the_safe_command(scenario_file, tmp_path):
    """The node's own tick, driven with a lateness: more than max_consecutive_misses late
    ticks stop it with the error naming the loop and the figures."""
    from robotctl_ros.nodes.loop_node import ControlLoopNode
    from ros_helpers import RosHarness
    scen = with_loop(load_scenario(scenario_file("scara_smc")), **{
        "realtime.max_consecutive_misses": 5})
    params = scen.write_params_file(tmp_path / "params.yaml")
    h = RosHarness(["--ros-args", "--params-file", str(params), "-p", "use_sim_time:=false",
                    "-p", f"control_loop:scenario:={params}"])
    try:
        node = h.add(ControlLoopNode(context=h.context))
        node.realtime_tick(0)                 # sample 0: the loop starts
        assert node.started and node.k == 0
        for _ in range(3):
            node.realtime_tick(10_000)        # on time
        for _ in range(6):
            node.realtime_tick(700_000)       # 0.7 ms late at 1 kHz
        assert node.done and node.k == 8
        assert node.failure.startswith("control_loop: control loop: 6 ticks in a row more "
                                       "than half a period late (> realtime."
                                       "max_consecutive_misses = 5; period 1 ms")
        assert "the simulated arm stopped; the run stopped at sample 8" in node.failure
    finally:
        h.close()


@pytest.mark.wallclock
def test_a_users_hardware_class_runs_in_the_loop_and_a_slow_one_fails_the_run(
        scenario_file, tmp_path, monkeypatch):
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(TEST_DIR),
                                                      os.environ.get("PYTHONPATH", "")]))
    base = load_scenario(scenario_file("scara_smc"))
    toy = with_loop(base, hardware="robotctl_ros.hardware.toy_arm:ToyArm", **NO_GUARD)
    run_processes(toy, tmp_path / "toy", 1.5, mode=INPROCESS)
    rec = record_from_bag(tmp_path / "toy" / "bag")
    err = np.abs(rec.qd - rec.q)
    assert np.isfinite(rec.u).all() and len(rec.t) >= 250    # 200 Hz for 1.5 s
    assert err[-20:].max() < 0.5 * err[:5].max()              # it tracks: the error shrinks
    topics = read_topics(tmp_path / "toy" / "bag")
    assert "/ground_truth/joint_states" not in topics          # an arm knows no ground truth
    slow_file = tmp_path / "slow.yaml"
    with_loop(base, hardware="slow_arm:SlowArm").write_params_file(slow_file)
    with pytest.raises(ProcessRunError) as err_info:
        record_run(slow_file, tmp_path / "slow", 2.0, INPROCESS)
    said = str(err_info.value)
    assert "control_loop" in said and "ticks in a row more than half a period late" in said
    info = json.loads((tmp_path / "slow" / "run.json").read_text())
    assert info["status"] == "failed" and "ticks in a row" in info["error"]
    report = (tmp_path / "slow" / "report.md").read_text()    # what it did, marked failed
    assert report.startswith("**Failed**") and "ticks in a row" in report


def test_the_loop_refuses_hardware_it_cannot_import(scenario_file, tmp_path):
    from robotctl_ros.nodes.loop_node import ControlLoopNode
    from ros_helpers import RosHarness
    params = load_scenario(scenario_file("scara_smc")).write_params_file(tmp_path / "p.yaml")
    h = RosHarness(["--ros-args", "-p", f"control_loop:scenario:={params}",
                    "-p", "control_loop:hardware:=no_such_module:Arm"])
    try:
        with pytest.raises(ParameterError, match="control_loop.hardware.*no_such_module:Arm.*"
                           "cannot import it"):
            ControlLoopNode(context=h.context)
    finally:
        h.close()


# -- the lean topic loop --------------------------------------------------------------------

def test_realtime_topics_follow_the_telemetry_options(scenario_file):
    scen = load_scenario(scenario_file("scara_smc"))
    assert "/clock" in scen.topics() and "/clock" not in scen.topics("realtime")
    lean = with_overrides(scen, "plant_sim", {"telemetry.truth_every": 0,
                                              "telemetry.wrench_every": 0})
    assert {"ground_truth/joint_states", "wrench"} & set(lean.topics("realtime")) == set()
    assert "ground_truth/joint_states" in lean.topics()           # lockstep: everything
    inproc = scen.topics("inprocess")
    assert "telemetry/commands/effort" in inproc and "commands/effort" not in inproc
    puma = load_scenario(scenario_file("puma_fs_impedance"))
    with pytest.raises(ParameterError, match="plant_sim.telemetry.wrench_every.*law "
                       "'fs_impedance' reads the wrench every sample"):
        with_overrides(puma, "plant_sim", {"telemetry.wrench_every": 10})


def test_a_decimated_controller_telemetry_still_pairs_each_reference_with_its_command(
        scenario_file, tmp_path):
    from robotctl_ros.nodes.inprocess import run_lockstep
    scen = with_overrides(load_scenario(scenario_file("scara_smc")), "controller",
                          {"telemetry_every": 4})
    rec = record_from_bag(run_lockstep(scen, tmp_path / "bag", 0.2, timeout_s=60.0))
    off = simulate(scen, 0.2)
    assert len(rec.t) == 50
    for field in ("t", "q", "u", "qd", "signals"):
        assert np.array_equal(getattr(rec, field), getattr(off, field)[::4]), field


def test_the_example_driver_stops_on_sustained_misses_with_the_safe_command(scenario_file):
    from robotctl_ros.nodes.driver_node import DriverNode
    from ros_helpers import RosHarness
    h = RosHarness(["--ros-args", "-p", f"toy_scenario:={scenario_file('scara_smc')}",
                    "-p", "realtime.max_consecutive_misses:=2"])
    try:
        driver = h.add(DriverNode(context=h.context))
        now = driver.wall.now().nanoseconds
        driver.hw.write(np.array([5.0, 5.0, 5.0]), now)   # (as if commanded just now)
        for _ in range(3):
            driver.realtime_tick(600_000)                  # 0.6 ms late at 1 kHz
        assert driver.done and driver.hw.u.tolist() == [0.0, 0.0, 0.0]
        assert driver.failure.startswith("example_driver: driver loop: 3 ticks in a row more "
                                         "than half a period late")
        assert driver.failure.endswith("the safe command [0.0, 0.0, 0.0] written; the driver "
                                       "stopped")
    finally:
        h.close()


def test_an_arm_read_across_clocks_stops_the_driver_instead_of_hanging(scenario_file):
    """The toy arm refuses to integrate more than 10 s at once (stamps from two clocks would
    have it integrate years): the driver says so and stops, no hang, no traceback."""
    from robotctl_ros.hardware.interface import HardwareError
    from robotctl_ros.hardware.toy_arm import ToyArm
    from robotctl_ros.nodes.driver_node import DriverNode
    from ros_helpers import RosHarness
    arm = ToyArm.from_scenario(str(scenario_file("scara_smc")))
    arm.write(np.zeros(3), 0)
    with pytest.raises(HardwareError, match="toy arm: 1e\\+09 s since its last read or write"):
        arm.read(10**18)
    h = RosHarness(["--ros-args", "-p", f"toy_scenario:={scenario_file('scara_smc')}"])
    try:
        driver = h.add(DriverNode(context=h.context))
        driver.hw.write(np.zeros(3), 0)                # a write stamped on another clock
        driver.realtime_tick(0)
        assert driver.done and "since its last read or write" in driver.failure
        assert driver.failure.endswith("the driver stopped")
    finally:
        h.close()


@pytest.mark.wallclock
def test_a_urdf_arm_runs_the_inprocess_loop_at_1_khz_as_offline(scenario_file, tmp_path):
    """The 7-joint Panda under computed torque in the in-process loop at 1 kHz: its recorded
    telemetry is the offline run at those samples, nothing lost."""
    scen = with_loop(load_scenario(scenario_file("panda_computed_torque")), **NO_GUARD)
    run_processes(scen, tmp_path, 1.0, mode=INPROCESS)
    rec = record_from_bag(tmp_path / "bag")
    off = simulate(scen, 1.0)
    every = round(rec.period_s / off.period_s)
    k = np.rint(rec.t / off.period_s).astype(int)
    assert len(rec.t) >= 0.9 * 1000 / every and np.array_equal(k, np.arange(len(k)) * every)
    for field in ("q", "u", "qd", "signals"):
        assert np.array_equal(getattr(rec, field), getattr(off, field)[k]), field
    log = (tmp_path / "logs" / "control_loop.log").read_text()
    assert "final loop statistics" in log and "rows lost" not in log
