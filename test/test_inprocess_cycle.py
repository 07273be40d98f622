"""The in-process control loop's pure parts: the overload guard, one sample of the loop on the
simulated arm (Python and compiled) against the offline run bit for bit, the telemetry rows and
their shared-memory ring, the message templates."""
from __future__ import annotations

import math
import multiprocessing

import numpy as np
import pytest

from conftest import unchecked
from plant_sim.simulator import Simulator
from robotctl_ros.bag import cdr
from robotctl_ros.compiled import CompiledLoop, Stepper
from robotctl_ros.hardware.cycle import CompiledCycle, ControlCycle, telemetry_every
from robotctl_ros.hardware.simulated import SimulatedArm
from robotctl_ros.hardware.telemetry import LOST, TELEMETRY, TelemetryFields, TelemetryRing
from robotctl_ros.hardware.toy_arm import ToyArm
from robotctl_ros.params import ParameterError
from robotctl_ros.realtime import OverloadGuard, RealtimeParams
from robotctl_ros.runner import simulate
from robotctl_ros.sampling import period_ns
from robotctl_ros.scenario import load_scenario, with_overrides

MS = 1_000_000


# -- the overload guard ---------------------------------------------------------------------

def test_the_guard_trips_after_more_than_the_allowed_late_ticks_in_a_row():
    guard = OverloadGuard("plant: loop", MS, RealtimeParams(max_consecutive_misses=3))
    for _ in range(5):
        assert guard.update(600_000) == "" or guard.consecutive > 3
        assert guard.update(100_000) == ""          # an on-time tick resets the run
    assert guard.consecutive == 0
    verdicts = [guard.update(700_000) for _ in range(4)]
    assert verdicts[:3] == ["", "", ""]
    assert verdicts[3].startswith("plant: loop: 4 ticks in a row more than half a period late")
    assert "realtime.max_consecutive_misses = 3" in verdicts[3] and "0.700 ms late" in verdicts[3]
    assert guard.update(0) == verdicts[3]           # tripped stays tripped


def test_the_guard_counts_skipped_deadlines_in_the_window_share():
    p = RealtimeParams(max_consecutive_misses=0, max_miss_share=0.05, miss_window=100)
    guard = OverloadGuard("loop", MS, p)
    for k in range(99):
        assert guard.update(10 * MS if k == 50 else 0) == ""   # a 10 ms stall: 10 missed
    why = guard.update(0)             # the window is full: 10 of 100 ticks + 10 skipped > 5 %
    assert "10 of the last 110 deadlines missed (9.1% > realtime.max_miss_share = 0.05" in why
    quiet = OverloadGuard("loop", MS, RealtimeParams(max_consecutive_misses=0,
                                                     max_miss_share=0.05, miss_window=1000))
    for k in range(2100):             # the same stall in a window of 1000 ticks: 1 %
        assert quiet.update(10 * MS if k == 50 else 0) == ""
    assert quiet.window_missed == 0 and quiet.window_seen == 1000   # (the stall has left it)


def test_the_guard_never_trips_when_disabled():
    guard = OverloadGuard("loop", MS, RealtimeParams(max_consecutive_misses=0,
                                                     max_miss_share=1.0, miss_window=10))
    assert all(guard.update(5 * MS) == "" for _ in range(100))


# -- one sample of the loop == the offline run ----------------------------------------------

HEAVY = pytest.mark.compile_heavy
SCENARIOS = ["scara_rbfnn_fsmc", pytest.param("flexible_absmc_blf_observer", marks=HEAVY),
             pytest.param("puma_fs_impedance", marks=HEAVY),
             pytest.param("two_link_flexible_impedance", marks=HEAVY), "planar_afismc_perturbed"]


@pytest.mark.parametrize("name", SCENARIOS)
def test_the_python_cycle_on_the_simulated_arm_equals_the_offline_run(scenario_file, name):
    scen = load_scenario(scenario_file(name))
    off = simulate(scen, 0.05, per_sample=True)
    sim_params, plant = scen.plant()
    cycle = ControlCycle(SimulatedArm(Simulator(plant, sim_params)), scen.controller(),
                         scen.observer(), scen.run.controller_input,
                         period_ns(sim_params.period_s))
    cycle.warm_up()                  # on copies: changes nothing
    n = len(off.t)
    samples = [cycle.step(k, 10**18 + k * cycle.period_ns, telemetry=True) for k in range(n)]
    assert np.array_equal(np.array([s.u for s in samples]), off.u)
    assert np.array_equal(np.array([s.out.desired.q for s in samples]), off.qd)
    names = samples[0].truth[0]
    tracked = [names.index(c) for c in off.joint_names]
    assert np.array_equal(np.array([s.truth[1][tracked] for s in samples]), off.q)


@pytest.mark.parametrize("name", [
    "scara_rbfnn_fsmc", pytest.param("flexible_absmc_blf_observer", marks=pytest.mark.slow),
    pytest.param("puma_fs_impedance", marks=pytest.mark.slow)])
def test_the_compiled_cycle_equals_the_offline_run_and_gathers_the_same_telemetry(
        scenario_file, name):
    scen = load_scenario(scenario_file(name))
    off = simulate(scen, 0.05)
    compiled, python = CompiledCycle(scen), None
    sim_params, plant = scen.plant()
    python = ControlCycle(SimulatedArm(Simulator(plant, sim_params)), scen.controller(),
                          scen.observer(), scen.run.controller_input, compiled.period_ns)
    arm = compiled.arm
    fields = TelemetryFields(plant.n, plant.velocity_sensors, arm.wrench_sensor,
                             len(compiled.compiled.truth_names), len(plant.output_labels),
                             compiled.observer is not None, len(compiled.loop.reference_names),
                             len(compiled.loop.signal_labels))
    index = compiled.telemetry_index(fields)
    assert index.size == fields.width - 2
    for k in range(len(off.t)):
        compiled.step(k, 0, telemetry=True)
        s = compiled.sample()
        assert np.array_equal(s.u, off.u[k])
        gathered = np.concatenate([[k, TELEMETRY], compiled.stepper.row[index]])
        built = fields.row(k, TELEMETRY, python.step(k, 0, telemetry=True))
        assert np.array_equal(gathered, built), k   # both paths give the same telemetry row


def test_the_stepper_draws_sensor_noise_as_the_whole_run_does(scenario_file, monkeypatch):
    scen = with_overrides(load_scenario(scenario_file("scara_smc")), "plant_sim",
                          {"faults.sensor_noise_std": [0.002], "faults.velocity_noise_std":
                           [0.01], "faults.seed": 7})
    loop = CompiledLoop(scen)
    rec, done, status = loop.run_rows(50)
    monkeypatch.setattr(Stepper, "DRAW_BLOCK", 7)            # blocks of 7 samples
    stepper = Stepper(loop)
    for k in range(50):
        assert stepper.step(k) == 0
        assert np.array_equal(stepper.row, rec[k]), k


def test_a_failed_compiled_sample_raises_what_the_offline_run_raises(scenario_file,
                                                                     monkeypatch):
    monkeypatch.setattr("robotctl_ros.params.MAX_MAGNITUDE", math.inf)  # (beyond the schemas)
    scen = unchecked(load_scenario(scenario_file("scara_smc")),
                     {"controller.law.k": [1e308] * 3, "controller.law.lam": [1e308] * 3})
    with pytest.raises(Exception) as offline:
        simulate(scen, 0.01)
    cycle = CompiledCycle(scen)
    with pytest.raises(type(offline.value)) as inprocess:
        for k in range(10):
            cycle.step(k, 0)
    assert str(inprocess.value) == str(offline.value)    # the diverging plant, said the same


def test_the_cycle_refuses_hardware_that_does_not_fit_the_law(scenario_file):
    scen = load_scenario(scenario_file("puma_fs_impedance"))
    toy = ToyArm.from_scenario(str(scenario_file("puma_fs_impedance")))
    with pytest.raises(ParameterError, match="reads the contact wrench; ToyArm has no "
                       "force/torque sensor"):
        ControlCycle(toy, scen.controller(), None, "joint_states", 100_000)
    scara = load_scenario(scenario_file("scara_smc"))
    with pytest.raises(ParameterError, match="ToyArm drives"):
        ControlCycle(toy, scara.controller(), None, "joint_states", MS)


def test_telemetry_every_rounds_the_rate_ratio():
    assert telemetry_every(200.0, 100_000) == 50        # 10 kHz -> 200 Hz
    assert telemetry_every(200.0, MS) == 5
    assert telemetry_every(5000.0, MS) == 1             # never faster than the samples


# -- the telemetry ring and the message templates -------------------------------------------

def test_the_ring_hands_rows_over_in_order_and_counts_what_a_slow_reader_lost():
    lock = multiprocessing.get_context("spawn").Lock()
    ring = TelemetryRing.create(3, 4, MS, lock)
    reader = TelemetryRing.attach(ring.shm.name, 3, 4, lock)
    try:
        ring.start(123)
        for k in range(3):
            ring.put(np.array([k, 1.0, k * 10.0]))
        rows, closed = reader.take()
        assert rows[:, 0].tolist() == [0, 1, 2] and not closed
        assert int(reader.header[1]) == 123 and int(reader.header[2]) == MS
        for k in range(3, 10):                   # 7 rows into 4 slots: 3 overwritten
            ring.put(np.array([k, 1.0, 0.0]))
        ring.close()
        rows, closed = reader.take()
        assert rows[:, 0].tolist() == [6, 7, 8, 9] and closed
        assert int(ring.header[LOST]) == 3       # counted, never silent
        assert len(reader.take()[0]) == 0
    finally:
        reader.release()
        ring.release()


def test_message_templates_encode_what_the_encoders_do():
    rng = np.random.default_rng(3)
    names = ("a", "bb", "ccc")
    layout = cdr.joint_state_layout(names, 3, 0, 3, "base")
    for _ in range(20):
        t = int(rng.integers(0, 2**60))
        p, e = rng.standard_normal(3), rng.standard_normal(3)
        assert layout.encode(t, p, (), e) == cdr.joint_state(t, names, p, (), e, "base")
    w = rng.standard_normal(6)
    assert cdr.wrench_stamped_layout("tool").encode(5, w) == cdr.wrench_stamped(5, w, "tool")
    assert cdr.float64_multi_array_layout(6).encode(0, w) == cdr.float64_multi_array(w)
    with pytest.raises(ValueError, match="2 values for a sequence of 3"):
        layout.encode(0, p[:2], (), e)
