"""robotctl warm: a scenario's kernels compiled into the kernel cache once per kernel version
(a marker says so, the next call returns at once), optional plants skipped with the reason,
bad input refused naming it; and the log throttle the per-sample paths use."""
from __future__ import annotations

import time

from conftest import CONFIG
from robotctl_ros.cli import main
from robotctl_ros.nodes.throttle import Throttle
from robotctl_ros.warm import marker, warm


def test_warm_compiles_a_scenario_once_and_then_returns_at_once(tmp_path):
    scenario = tmp_path / "scara_smc.yaml"
    # (a fresh copy: its own marker; the kernels themselves are the suite's, already cached)
    scenario.write_text((CONFIG / "scara_smc.yaml").read_text() + f"# {time.time_ns()}\n")
    said: list[str] = []
    results = warm([scenario], jobs=1, say=said.append)
    assert [(name, what) for name, _, what in results] == [
        ("scara_smc", "per-sample kernels and the compiled loop")]
    assert marker([scenario]).is_file()
    assert warm([scenario], jobs=1, say=said.append) == []
    assert "already compiled" in said[-1]


def test_warm_refuses_a_missing_scenario_file(tmp_path, capsys):
    assert main(["warm", str(tmp_path / "nope.yaml")]) == 2
    assert "nope.yaml" in capsys.readouterr().err


def test_a_throttle_lets_one_line_of_a_kind_through_per_period(monkeypatch):
    now = [0]
    monkeypatch.setattr(time, "monotonic_ns", lambda: now[0])
    throttle = Throttle(1.0)
    assert throttle.due("gap") and not throttle.due("gap") and throttle.due("refused")
    now[0] = 999_999_999
    assert not throttle.due("gap")
    now[0] = 1_000_000_000
    assert throttle.due("gap")
