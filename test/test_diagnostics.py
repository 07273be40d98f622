"""Loop statistics on /diagnostics over ROS: documented keys, plausible values, and the run's
metrics.json summary."""
from __future__ import annotations

import math

import pytest

from robotctl_ros.analysis.report import analyse
from robotctl_ros.bag.reader import read_topics
from robotctl_ros.loopstats import KEYS
from robotctl_ros.nodes.inprocess import run_lockstep
from robotctl_ros.scenario import load_scenario


@pytest.mark.slow
def test_every_loop_reports_its_statistics(scenario_file, tmp_path):
    scen = load_scenario(scenario_file("flexible_absmc_blf_observer"))
    run_lockstep(scen, tmp_path / "bag", 0.2, timeout_s=60.0)
    diagnostics = read_topics(tmp_path / "bag")["/diagnostics"]
    last = {}
    for msg in diagnostics:
        for status in msg.status:
            last[status.name] = status
    assert set(last) == {"plant_sim: sample", "observer: estimate", "controller: control"}
    node_status = {"lifecycle": "active", "clock": "running", "rejected": "0",
                   "qos_mismatches": "0"}
    extra = {"plant_sim: sample": {"rejected": "0", "flooded": "0",
                                   "command_publishers": "1", "watchdog_trips": "0",
                                   "unsolicited": "0", "saturated": "0", "failure": "none",
                                   "watchdog_first_s": "none"},
             "observer: estimate": node_status,
             "controller: control": {**node_status, "time_origin_ns": "0",
                                     "period_mismatches": "0", "telemetry_every": "1",
                                     "superseded": "0", "activations": "1",
                                     "limited_samples": "0", "limit_stop": "none",
                                     "law_refused": "0", "last_law_refusal": "none"}}
    for name, status in last.items():
        values = {kv.key: float(kv.value) for kv in status.values[:len(KEYS)]}
        assert list(values) == list(KEYS), name
        rest = {kv.key: kv.value for kv in status.values[len(KEYS):]}
        if name == "controller: control":    # (how old the first state answered was)
            assert float(rest.pop("first_answer_age_us")) >= 0.0
        assert rest == extra[name], name
        assert values["samples"] >= 1999, name              # 2000 samples at 10 kHz
        assert 0 < values["compute_p50_us"] <= values["compute_p99_us"] \
            <= values["compute_max_us"] < 1e6, name
        assert values["period_p50_us"] > 0, name
        assert values["overruns"] <= values["samples"], name
        assert status.level in (0, 1) and status.hardware_id == name.split(":")[0]
    plant = {kv.key: float(kv.value) for kv in last["plant_sim: sample"].values[:len(KEYS)]}
    assert 0 < plant["latency_p50_us"] < 1e6               # sample out -> command back
    ctrl = {kv.key: float(kv.value) for kv in last["controller: control"].values[:len(KEYS)]}
    assert math.isnan(ctrl["latency_p50_us"])
    # lockstep: the period is the wall time between samples as the loop took it (measured:
    # tens of µs here, whatever the nominal 100 µs)
    assert 5.0 < plant["period_p50_us"] <= plant["period_p99_us"] <= plant["period_max_us"]
    metrics = analyse(tmp_path / "bag").metrics
    assert set(metrics["loops"]) == set(last)
    assert metrics["loops"]["controller: control"]["samples"] == ctrl["samples"]
