"""docs/extending.md's example, run as a user would: a package of its own (a pendulum plant, a
PID law, a minimum-jerk reference, declared in robotctl_ros's entry-point groups) installed
beside robotctl_ros, then its scenario simulated offline and run over ROS in lockstep, equal."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO

EXAMPLE = REPO / "docs" / "extending" / "robotctl_pendulum"
ROBOTCTL = Path(sys.executable).parent / "robotctl"

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The example package installed into a directory of its own, and the environment that
    puts it on the path (as a venv or a colcon workspace would)."""
    target, source = tmp_path_factory.mktemp("site"), tmp_path_factory.mktemp("src") / "pkg"
    shutil.copytree(EXAMPLE, source)      # (the build leaves its files beside the sources)
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps",
                    "--no-build-isolation", "--target", str(target), str(source)],
                   check=True, capture_output=True, timeout=300)
    env = dict(os.environ, PYTHONPATH=str(target))
    return target / "robotctl_pendulum" / "pendulum_pid.yaml", env


def robotctl(env, *args):
    return subprocess.run([str(ROBOTCTL), *args], env=env, capture_output=True, text=True,
                          timeout=300)


def test_a_plugin_package_adds_a_plant_a_law_and_a_reference(installed, tmp_path):
    scenario, env = installed
    out = robotctl(env, "params", "pendulum", "pid", "min_jerk")
    assert out.returncode == 0, out.stderr
    for heading in ("`plant.kind: pendulum`", "`law.kind: pid`", "`reference.kind: min_jerk`"):
        assert heading in out.stdout
    assert "robotctl_pendulum.pid:Pid" in out.stdout and "| `law.i_max` |" in out.stdout
    offline = robotctl(env, "simulate", str(scenario), "--out", str(tmp_path / "offline"))
    assert offline.returncode == 0, offline.stderr
    ros = robotctl(env, "run", str(scenario), "--out", str(tmp_path / "ros"))
    assert ros.returncode == 0, ros.stderr
    metrics = [json.loads((tmp_path / run / "metrics.json").read_text())
               for run in ("offline", "ros")]
    for block in ("per_joint", "control", "window", "signals"):     # lockstep == offline
        assert metrics[0][block] == metrics[1][block], block
    assert metrics[1]["law"] == "pid" and metrics[1]["mode"] == "ros_lockstep"
    joint = metrics[0]["per_joint"]
    assert joint["final_abs_error"][0] < 1e-3 and joint["reach_time_s"][0] < 2.0
    assert set(metrics[0]["signals"]) == {"e.pivot", "integral.pivot"}
    assert (tmp_path / "ros" / "arm.png").is_file()       # the arm drawn from its skeleton


def test_without_the_package_the_scenario_names_what_is_missing(installed, tmp_path):
    scenario, env = installed
    out = robotctl(dict(os.environ), "simulate", str(scenario), "--out", str(tmp_path / "r"))
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1
    assert "parameter 'plant_sim.plant.kind': unknown plant 'pendulum'; known: [" in out.stderr
    assert "once that package is installed: docs/extending.md" in out.stderr
