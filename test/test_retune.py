"""Values that change while a run runs, without DDS (issue: tune while it runs): which keys may,
scheduled changes in a scenario (validated, applied at their sample offline and in the
in-process cycles alike), the report marking them and splitting the metrics."""
from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import CONFIG
from plant_sim.simulator import Simulator
from robotctl_ros.hardware.cycle import CompiledCycle, ControlCycle
from robotctl_ros.hardware.simulated import SimulatedArm
from robotctl_ros.params import ParameterError
from robotctl_ros.retune import Schedule, check_live, is_live, split_schedule
from robotctl_ros.runner import simulate
from robotctl_ros.sampling import period_ns
from robotctl_ros.scenario import load_scenario, with_values

SMC = load_scenario(CONFIG / "scara_smc.yaml")
#: a payload picked up at 0.5 s (the true plant only), a gain step at 0.8 s
EVENTS = {"robotctl.events.payload.t_s": 0.5, "robotctl.events.payload.node": "plant_sim",
          "robotctl.events.payload.set.plant.model.m": [1.0, 1.0, 3.0],
          "robotctl.events.gain.t_s": 0.8, "robotctl.events.gain.node": "controller",
          "robotctl.events.gain.set.law.k": [30.0, 20.0, 50.0]}


def test_live_keys_are_the_laws_references_limits_and_the_plants_values():
    for node, key in (("controller", "law.k"), ("controller", "reference.offset"),
                      ("controller", "limits.effort"), ("plant_sim", "plant.model.m"),
                      ("plant_sim", "plant.friction.viscous"), ("observer", "K01")):
        assert is_live(node, key), (node, key)
    for node, key in (("controller", "law.kind"), ("controller", "period_s"),
                      ("controller", "joint_names"), ("plant_sim", "plant.joint_names"),
                      ("plant_sim", "period_s"), ("plant_sim", "plant.kind"),
                      ("observer", "joint_names")):
        assert not is_live(node, key), (node, key)
    with pytest.raises(ParameterError, match=r"'period_s': cannot change while the node runs"):
        check_live("controller", ["law.k", "period_s"])


def test_a_nodes_schedule_is_read_from_its_events_keys_and_comes_due_in_order():
    flat = {"period_s": 0.001, "events.b.t_s": 0.002, "events.b.set.law.k": [1.0],
            "events.a.t_s": 0.001, "events.a.set.law.lam": [2.0]}
    rest, events = split_schedule(flat, "controller")
    assert rest == {"period_s": 0.001} and [e.name for e in events] == ["a", "b"]
    schedule = Schedule(events, 0.001)
    assert schedule.due(0) == [] and [e.name for e in schedule.due(1)] == ["a"]
    assert [e.name for e in schedule.due(5)] == ["b"] and schedule.due(6) == []


@pytest.mark.parametrize("values, key, problem", [
    ({"robotctl.events.x.t_s": 0.5, "robotctl.events.x.node": "plant_sim",
      "robotctl.events.x.set.plant.kind": "planar3"}, "robotctl.events.x.set.plant.kind",
     "cannot change while the node runs"),
    ({"robotctl.events.x.t_s": 0.5, "robotctl.events.x.node": "recorder",
      "robotctl.events.x.set.law.k": [1.0]}, "robotctl.events.x.node",
     "one of plant_sim, controller"),
    ({"robotctl.events.x.t_s": 0.0005, "robotctl.events.x.node": "controller",
      "robotctl.events.x.set.law.k": [1.0, 1.0, 1.0]}, "robotctl.events.x.t_s",
     "not a sample time"),
    ({"robotctl.events.x.t_s": 0.5, "robotctl.events.x.node": "controller",
      "robotctl.events.x.set.law.k": [1.0, -1.0, 1.0]}, "robotctl.events.x.set",
     r"controller.law.k\[1\]': must be >= 0.0"),
    ({"robotctl.events.x.node": "controller", "robotctl.events.x.set.law.k": [1.0] * 3},
     "robotctl.events.x.t_s", "required"),
    ({"robotctl.events.x.t_s": 10.0, "robotctl.events.x.node": "controller",
      "robotctl.events.x.set.law.k": [1.0] * 3}, "robotctl.events.x.t_s",
     r"at or past the run's end \(10.0 s\)"),
])
def test_a_bad_scheduled_change_is_refused_naming_its_key(values, key, problem):
    with pytest.raises(ParameterError, match=problem) as err:
        with_values(SMC, values)
    assert err.value.key == key


def test_a_shorter_run_than_an_event_is_refused_naming_the_event():
    scenario = with_values(SMC, {"robotctl.events.x.t_s": 2.0, "robotctl.events.x.node":
                                 "controller", "robotctl.events.x.set.law.k": [1.0] * 3})
    assert scenario.samples(3.0) == 3000
    with pytest.raises(ParameterError, match="2.0 s is at or past the run's end") as err:
        scenario.samples(1.0)
    assert err.value.key == "robotctl.events.x.t_s"


def test_a_scheduled_gain_step_and_payload_take_effect_at_their_samples():
    """The sign-SMC's |u| = K makes the gain step visible from its sample on; the payload
    changes the true plant only (the controller's law is not told)."""
    base = simulate(SMC, 1.0)
    stepped = simulate(with_values(SMC, EVENTS), 1.0)
    np.testing.assert_array_equal(stepped.u[:500], base.u[:500])      # the same until 0.5 s
    assert not np.array_equal(stepped.q[501:], base.q[501:])          # the heavier joint 3
    assert (np.abs(stepped.u[800:]) == [30.0, 20.0, 50.0]).all()       # the new K from 0.8 s
    assert (np.abs(stepped.u[600:800]).max(0) == [60.0, 40.0, 100.0]).all()


def test_the_in_process_cycles_apply_prepared_changes_as_the_offline_run(monkeypatch):
    """The in-process loop swaps prepared values in at a sample: the Python cycle and the
    compiled one (live changes) give the offline run's numbers bit for bit."""
    scenario = with_values(SMC, EVENTS)
    offline = simulate(scenario, 1.0)
    sim_params, plant = scenario.plant()
    cycle = ControlCycle(SimulatedArm(Simulator(plant, sim_params)), scenario.controller(),
                         None, "joint_states", period_ns(sim_params.period_s))
    compiled = CompiledCycle(SMC)          # (events make a scenario run per sample)
    prepared, applied = {}, []
    for node, change in scenario.events:
        applied.append((node, change))
        variant = scenario.changed(applied)
        prepared[change.sample(0.001)] = (cycle.prepare(variant), compiled.prepare(variant))
    for k in range(1000):
        if k in prepared:
            cycle.adopt(prepared[k][0])
            compiled.adopt(prepared[k][1])
        sample = cycle.step(k, k * 1_000_000)
        compiled.step(k, 0)
        assert np.array_equal(sample.u, offline.u[k]), k
        assert np.array_equal(compiled.sample().u, offline.u[k]), k


def test_the_report_marks_the_changes_and_splits_the_metrics(tmp_path):
    from robotctl_ros.analysis.report import write_report
    from robotctl_ros.rundir import record_run
    scenario = tmp_path / "events.yaml"
    scenario.write_text(SMC.path.read_text() + "\n" + "\n".join([
        "    events:", "      payload: {t_s: 0.5, node: plant_sim, set: {plant.model.m: "
        "[1.0, 1.0, 3.0]}}", "      gain: {t_s: 0.8, node: controller, set: {law.k: [30.0, "
        "20.0, 50.0]}}", ""]))
    record_run(scenario, tmp_path / "run", 1.0)
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert [(c["t_s"], c["node"]) for c in metrics["changes"]] == [(0.5, "/plant_sim"),
                                                                   (0.8, "/controller")]
    assert [(s["from_s"], s["to_s"]) for s in metrics["segments"]] == [
        (0.0, 0.5), (0.5, 0.8), (0.8, 1.0)]
    assert metrics["segments"][2]["max_abs_u"] == [30.0, 20.0, 50.0]
    report = (tmp_path / "run" / "report.md").read_text()
    assert "## values changed while running" in report and "0.800000 s, /controller" in report
    write_report(tmp_path / "run")                          # (rewritten from the bag alone)


def test_an_observer_given_new_gains_goes_on_from_its_estimate():
    scenario = load_scenario(CONFIG / "flexible_absmc_qf_observer.yaml")
    observer = scenario.observer()
    q = np.zeros(len(observer.joint_names))
    for k in range(5):
        observer.step(k * 100_000, q + 0.01 * k, 0.1)
    x_hat = observer.x_hat.copy()
    k01 = [2 * g for g in observer.params.K01]
    observer.adopt(with_values(scenario, {"observer.K01": k01}).observer())
    assert observer.params.K01 == tuple(k01) and np.array_equal(observer.x_hat, x_hat)
    observer.step(5 * 100_000, q + 0.05, 0.1)       # on from the estimate reached
    assert not np.array_equal(observer.x_hat, x_hat)
