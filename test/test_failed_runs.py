"""A run that failed says so, end to end (``robotctl run`` / ``simulate``): exit 1 with one line
naming what stopped, where and when; the run directory written all the same, ``run.json``
``"status": "failed"`` with every reason, the report's first line the first of them. Each cause
of robotctl_ros.analysis.verdict once: the controller's stop at a soft limit and the plant's
watchdog it causes, a law that refuses samples (realtime and offline), a record shorter than
asked for, a record with nothing to analyse. (A loop stopped on overload:
test_inprocess_loop.py; a full disk: test_hardening.py.)"""
from __future__ import annotations

import json

import pytest

from conftest import CONFIG
from robotctl_ros import rundir
from robotctl_ros.bag.writer import BagError
from robotctl_ros.cli import main
from robotctl_ros.scenario import load_scenario, with_values


def _run(tmp_path, capsys, scenario, *argv) -> tuple[int, str, dict, str]:
    path = scenario.write_params_file(tmp_path / "scenario.yaml")
    out = tmp_path / "run"
    code = main([*argv[:1], str(path), *argv[1:], "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    info = json.loads((out / "run.json").read_text())
    return code, err[-1] if err else "", info, (out / "report.md").read_text()


def _assert_failed(code, line, info, report, first: str) -> None:
    assert code == 1
    assert info["status"] == "failed" and info["problems"][0].startswith(first)
    assert info["error"] == info["problems"][0] and first in line
    assert report.startswith(f"**Failed**: {info['problems'][0]}")


@pytest.mark.wallclock
def test_a_realtime_run_whose_controller_stops_at_a_soft_limit(tmp_path, capsys):
    scenario = with_values(load_scenario(CONFIG / "scara_smc.yaml"), {
        "controller.limits.velocity": [0.05, 0.05, 0.05],
        "plant_sim.command_timeout_s": 0.05})
    code, line, info, report = _run(tmp_path, capsys, scenario, "run", "--mode", "realtime",
                                    "--duration", "1.5")
    _assert_failed(code, line, info, report, "controller stopped itself at a soft limit: "
                   "limits.velocity: ")
    assert " at t = " in info["problems"][0]                 # where and when
    watchdog = [p for p in info["problems"] if "the watchdog applied the safe command" in p]
    assert watchdog and "first at t = " in watchdog[0]      # what the stop caused, after it


@pytest.mark.wallclock
def test_a_realtime_run_whose_law_refuses_samples(tmp_path, capsys):
    # the barrier on the first mode's deflection far inside what the hub's motion excites;
    # the plant's overload guard off (10 kHz over topics on 2 cores misses deadlines, and the
    # guard could stop the run before the law refuses: what this test checks is the refusal)
    scenario = with_values(load_scenario(CONFIG / "flexible_absmc_blf.yaml"),
                           {"controller.law.kb": [0.25, 1e-6, 0.05],
                            "plant_sim.realtime.max_consecutive_misses": 0,
                            "plant_sim.realtime.max_miss_share": 1.0})
    code, line, info, report = _run(tmp_path, capsys, scenario, "run", "--mode", "realtime",
                                    "--duration", "0.5")
    _assert_failed(code, line, info, report, "controller: its law refused ")
    assert "barrier violated" in info["problems"][0] and " at t = " in info["problems"][0]


def test_an_offline_run_whose_law_refuses_a_sample(tmp_path, capsys):
    scenario = with_values(load_scenario(CONFIG / "flexible_absmc_blf.yaml"),
                           {"controller.law.kb": [0.25, 1e-6, 0.05]})
    code, line, info, report = _run(tmp_path, capsys, scenario, "simulate", "--duration", "0.1")
    assert code == 1 and info["status"] == "failed"
    assert "barrier violated" in info["error"] and "mode1" in info["error"]
    assert "barrier violated" in line and report.startswith("**Failed**")


def test_a_record_shorter_than_asked_for(tmp_path, capsys, monkeypatch):
    execute = rundir._execute

    def short(scenario, out, bag, duration, *rest):   # (a run that ended early, silently)
        return execute(scenario, out, bag, duration / 2, *rest)
    monkeypatch.setattr(rundir, "_execute", short)
    code, line, info, report = _run(tmp_path, capsys, load_scenario(CONFIG / "scara_smc.yaml"),
                                    "simulate", "--duration", "0.4")
    _assert_failed(code, line, info, report, "the record covers 0.200 s of the 0.4 s asked for")


def test_a_record_with_nothing_to_analyse(tmp_path, capsys, monkeypatch):
    def nothing(out, title=None, progress=None):
        raise BagError(f"bag {out}: no messages on ['/reference']; not a robotctl run bag")
    monkeypatch.setattr(rundir, "write_report", nothing)
    code, line, info, report = _run(tmp_path, capsys, load_scenario(CONFIG / "scara_smc.yaml"),
                                    "simulate", "--duration", "0.1")
    _assert_failed(code, line, info, report, "the record cannot be analysed: bag ")
