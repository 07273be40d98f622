"""Realtime execution: the deadline loop on a fake clock, the OS real-time setup's reporting,
the fault injector, and the fault table: every injected fault run in realtime over ROS (plant,
controller and recorder nodes), with what the system did, no crash, no non-finite value reaching
the plant and a complete bag (``pytest -s`` prints the table the README quotes)."""
from __future__ import annotations

import math
import os

import numpy as np
import pytest

from plant_sim.faults import FaultInjector, FaultParams
from robotctl_ros.params import ParameterError
from robotctl_ros.realtime import DeadlineLoop, RealtimeParams, setup_realtime
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario, validate, with_overrides

MS = 1_000_000


class FakeClock:
    def __init__(self):
        self.t = 0

    def __call__(self) -> int:
        self.t += 1_000          # every reading costs 1 µs (a busy-wait makes progress)
        return self.t


def test_deadlines_are_absolute_a_late_tick_does_not_shift_the_next():
    clock = FakeClock()
    loop = DeadlineLoop(MS, spin_ns=200_000, clock=clock)
    slept = []

    def service(timeout_s):
        slept.append(timeout_s)
        clock.t += round(timeout_s * 1e9)
    starts = []
    for k in range(5):
        loop.wait(service)
        starts.append(clock.t)
        clock.t += 300_000 if k != 2 else 1_300_000   # work; tick 2 overruns by 0.3 ms
    assert starts[0] < 10_000             # the first deadline is the first wait
    # deadlines at t0 + k ms regardless of the overrun: tick 3 is late, tick 4 on time again
    assert abs(starts[4] - starts[0] - 4 * MS) <= 3_000
    assert starts[3] - starts[0] > 3 * MS + 250_000 and loop.skipped == 0
    assert all(s > 0 for s in slept)       # it slept, then busy-waited only the last 0.2 ms
    assert max(slept) <= 1e-3 - 200e-6 + 1e-9


def test_deadlines_wholly_past_are_skipped_and_counted_not_burst():
    clock = FakeClock()
    loop = DeadlineLoop(MS, spin_ns=0, clock=clock)
    loop.tick()                            # deadline 0
    clock.t += 3_500_000                   # a 3.5 ms stall
    late = loop.tick()
    assert late > 2 * MS and loop.skipped == 2
    assert loop.next_ns > clock.t          # the next deadline is ahead, not behind


def test_setup_realtime_reports_what_it_got(monkeypatch):
    assert setup_realtime(RealtimeParams()) == []

    def refuse(*_):
        raise PermissionError(1, "Operation not permitted")
    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    said = setup_realtime(RealtimeParams(priority=50))
    assert said == [said[0]] and said[0].startswith("SCHED_FIFO priority 50: refused "
                                                    "(Operation not permitted)")


def test_fault_injector_is_seeded_quantises_and_saturates():
    p = FaultParams(seed=3, sensor_noise_std=(0.01,), encoder_resolution=(0.001,),
                    saturation=(1.0, 2.0))
    a, b = FaultInjector(p, 2, True), FaultInjector(p, 2, True)
    qa, _ = a.measure(np.array([0.1234, -0.5]), None)
    qb, _ = b.measure(np.array([0.1234, -0.5]), None)
    np.testing.assert_array_equal(qa, qb)                      # same seed, same draws
    np.testing.assert_allclose(qa / 0.001, np.round(qa / 0.001), atol=1e-9)
    np.testing.assert_array_equal(a.limit, [1.0, 2.0])
    with pytest.raises(ParameterError, match="faults.saturation"):
        FaultInjector(FaultParams(saturation=(1.0, 2.0, 3.0)), 2, True)


@pytest.mark.parametrize("key, value", [("drop_probability", 0.1), ("delay_samples", 2),
                                        ("command_loss_probability", 0.1)])
def test_message_faults_are_refused_in_lockstep_and_offline(scenario_file, key, value):
    scen = load_scenario(scenario_file("scara_smc"))
    with pytest.raises(ParameterError, match=f"'plant_sim.faults.{key}'.*realtime"):
        with_overrides(scen, "plant_sim", {f"faults.{key}": value})
    rt = with_overrides(scen, "plant_sim", {"mode": "realtime", f"faults.{key}": value})
    with pytest.raises(ParameterError, match=f"'plant_sim.faults.{key}'.*offline"):
        simulate(rt, 0.01)


FAULTS = {  # name: (plant_sim overrides, what it models)
    "none": ({}, "no fault"),
    "sensor noise": ({"faults.sensor_noise_std": [0.002]}, "σ = 2 mrad on q"),
    "quantised encoders": ({"faults.encoder_resolution": [0.001]}, "1 mrad per count"),
    "dropped states": ({"faults.drop_probability": 0.2}, "20 % of joint_states lost"),
    "delayed states": ({"faults.delay_samples": 3}, "joint_states 3 samples (15 ms) late"),
    "stale states": ({"faults.delay_samples": 200}, "joint_states 1 s late (> state_timeout)"),
    "lost commands": ({"faults.command_loss_probability": 0.3}, "30 % of commands lost"),
    "actuator saturation": ({"faults.saturation": [20.0, 15.0, 30.0]}, "|u| ≤ 20, 15, 30"),
}


def run_realtime(scen, bag, seconds: float):
    """Plant (realtime, timer-driven, wall-clock stamps), controller and recorder nodes (on
    the wall clock) in one process for ``seconds`` of wall time; returns (plant, controller,
    recorded topics)."""
    from robotctl_ros.bag.reader import read_topics
    from robotctl_ros.nodes.controller_node import ControllerNode
    from robotctl_ros.nodes.plant_node import PlantNode
    from robotctl_ros.nodes.recorder_node import RecorderNode
    from ros_helpers import NO_OVERLOAD_GUARD, RosHarness
    params = scen.write_params_file(bag.parent / "params.yaml")
    h = RosHarness(["--ros-args", "--params-file", str(params), "-p", "use_sim_time:=false",
                    "-p", f"recorder:output:={bag}", "-p",
                    f"recorder:topics:={scen.topics('realtime')!r}", *NO_OVERLOAD_GUARD])
    try:
        recorder = h.add(RecorderNode(context=h.context))
        ctrl = h.add(ControllerNode(scen.controller().law.kind, context=h.context))
        plant = h.add(PlantNode(context=h.context))
        assert h.spin_until(lambda: plant.started, 10.0)
        h.spin_for(seconds)
        plant.done = True                  # stop ticking; let the last messages arrive
        h.spin_for(0.3)
        recorder.close()
    finally:
        h.close()
    return plant, ctrl, read_topics(bag)


@pytest.fixture(scope="module")
def fault_runs(tmp_path_factory):
    from conftest import CONFIG
    base = load_scenario(CONFIG / "scara_smc.yaml")
    rt = {"mode": "realtime", "period_s": 0.005, "wait_for_subscribers": 2,
          "command_timeout_s": 0.1}
    out = {}
    for name, (faults, _) in FAULTS.items():
        scen = validate(base.path, {**base.nodes,
                                    "plant_sim": {**base.nodes["plant_sim"], **rt, **faults},
                                    "controller": {**base.nodes["controller"],
                                                   "period_s": 0.005}})
        bag = tmp_path_factory.mktemp(name.replace(" ", "_")) / "bag"
        out[name] = run_realtime(scen, bag, 1.5)
    print("\n| fault | injected | what the system did | non-finite at the plant | bag |\n"
          "| --- | --- | --- | --- | --- |")
    for name, (plant, ctrl, topics) in out.items():
        truth = topics["/ground_truth/joint_states"]
        u = np.array([m.effort for m in truth])
        q = np.array([m.position for m in truth])
        ref = np.array([m.position for m in topics["/reference"]])
        n = min(len(q), len(ref))
        rms = math.sqrt(np.mean((q[:n] - ref[:n]) ** 2)) if n else float("nan")
        mf = plant.message_faults
        did = (f"{plant.sim.k} samples; dropped {mf.dropped}, delayed {mf.delayed}, lost "
               f"{mf.lost}; controller refused {ctrl.rejected}; watchdog trips "
               f"{plant.commands.watchdog.trips}; max abs(u) {np.abs(u).max():.1f}; "
               f"RMS e {rms:.4f} rad")
        print(f"| {name} | {FAULTS[name][1]} | {did} | {int((~np.isfinite(u)).sum())} | "
              f"{len(truth)} truth, {len(topics['/joint_states'])} states, "
              f"{len(topics['/commands/effort'])} commands |")
    return out


@pytest.mark.wallclock       # (realtime runs judged by their timing: the watchdog's trips)
def test_fault_table_no_crash_no_non_finite_complete_bag(fault_runs):
    for name, (plant, _, topics) in fault_runs.items():
        truth = topics["/ground_truth/joint_states"]
        assert plant.sim.k > 100, name                               # it ran (1.5 s at 200 Hz)
        published = plant.sim.k + 1 - plant.realtime.periods_skipped  # (a stall's periods are
        assert len(truth) == published, name     # integrated, unpublished): every one recorded
        assert all(np.isfinite(m.effort).all() for m in truth), name
        assert plant.commands.rejected == 0, name           # no bad command arrived
        states = len(topics["/joint_states"])
        faults = plant.message_faults
        assert states == published - faults.dropped - faults.pending, name


@pytest.mark.wallclock
def test_each_fault_did_what_it_models(fault_runs):
    runs = {name: r[0] for name, r in fault_runs.items()}
    faults = {name: plant.message_faults for name, plant in runs.items()}
    assert faults["dropped states"].dropped > 0.1 * runs["dropped states"].sim.k
    sent = len(fault_runs["lost commands"][2]["/commands/effort"])   # (30 % of what arrived:
    assert faults["lost commands"].lost > 0.2 * sent     # a loaded controller answers fewer)
    assert faults["delayed states"].delayed > 0 and runs["none"].commands.watchdog.trips == 0
    _, stale_ctrl, stale = fault_runs["stale states"]
    assert stale_ctrl.rejected > 0                       # refused every stale state, said so
    assert not np.any([m.effort for m in stale["/ground_truth/joint_states"]])  # never acted
    sat = fault_runs["actuator saturation"][2]["/ground_truth/joint_states"]
    assert np.all(np.abs([m.effort for m in sat]) <= [20.0, 15.0, 30.0])
    enc = fault_runs["quantised encoders"][2]["/joint_states"]
    q = np.array([m.position for m in enc]) / 0.001
    np.testing.assert_allclose(q, np.round(q), atol=1e-6)
