"""docs/extending.md's three paths (an arm, a law, a plant engine), each carried out from a
clean directory with exactly the files the docs' table lists: the files written are counted
against the table, the package (where there is one) installed on its own, and the scenario
simulated by ``robotctl`` as a user would (its exit status and its record checked)."""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from conftest import REPO

EXAMPLE = REPO / "docs" / "extending" / "robotctl_pendulum" / "robotctl_pendulum"
ROBOTCTL = Path(sys.executable).parent / "robotctl"

pytestmark = pytest.mark.slow


def the_table() -> dict[str, tuple[list[str], int]]:
    """{path: (the files listed, the count stated)} of the docs' "Three paths" table."""
    text = (REPO / "docs" / "extending.md").read_text()
    section = text.split("## Three paths, counted", 1)[1].split("\n## ", 1)[0]
    rows = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 3 and cells[2].isdigit():
            rows[cells[0]] = (re.findall(r"`([^`]+)`", cells[1]), int(cells[2]))
    return rows


def written(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file())


def scenario_from(name: str, controller: dict | None = None, plant: dict | None = None,
                  duration_s: float = 1.0) -> str:
    """A shipped scenario with its controller's or plant's sections replaced."""
    doc = yaml.safe_load((REPO / "config" / f"{name}.yaml").read_text())
    if controller:
        doc["controller"]["ros__parameters"].update(controller)
    if plant:
        doc["plant_sim"]["ros__parameters"].update(plant)
    doc["robotctl"]["ros__parameters"].update(duration_s=duration_s)
    return yaml.safe_dump(doc, sort_keys=False)


def pyproject(package: str, group: str, entry: str) -> str:
    return (f'[build-system]\nrequires = ["setuptools>=68"]\n'
            f'build-backend = "setuptools.build_meta"\n\n[project]\nname = "{package}"\n'
            f'version = "0.1.0"\n\n[project.entry-points."robotctl_ros.{group}"]\n{entry}\n\n'
            f'[tool.setuptools]\npackages = ["{package}"]\n')


def simulate(cwd: Path, scenario: str, env: dict | None = None) -> dict:
    out = subprocess.run([str(ROBOTCTL), "simulate", scenario, "--out", "run"], cwd=cwd,
                         env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    return json.loads((cwd / "run" / "metrics.json").read_text())


def install(source: Path, target: Path) -> dict:
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps",
                    "--no-build-isolation", "--target", str(target), str(source)],
                   check=True, capture_output=True, timeout=300)
    return dict(os.environ, PYTHONPATH=str(target))


def check_counted(path: str, root: Path) -> None:
    files, count = the_table()[path]
    assert written(root) == sorted(files), (path, written(root), files)
    assert len(files) == count, path


def test_the_table_lists_three_paths():
    assert set(the_table()) == {"an arm", "a law", "a plant engine"}


def test_an_arm_is_its_urdf_and_a_yaml(tmp_path):
    shutil.copy(REPO / "robotctl_ros" / "arms" / "ur5e.urdf", tmp_path / "my_arm.urdf")
    text = (REPO / "config" / "ur5e_pd_gravity.yaml").read_text()
    text = text.replace("package://robotctl_ros/arms/ur5e.urdf", "my_arm.urdf")
    (tmp_path / "my_arm.yaml").write_text(text)
    check_counted("an arm", tmp_path)
    metrics = simulate(tmp_path, "my_arm.yaml")
    assert metrics["law"] == "pd_gravity" and max(metrics["per_joint"]["rms_error"]) < 0.05


def test_a_law_is_one_class_its_entry_point_and_a_scenario(tmp_path):
    src = tmp_path / "src"
    (src / "my_law").mkdir(parents=True)
    (src / "my_law" / "__init__.py").write_text("")
    shutil.copy(EXAMPLE / "pid.py", src / "my_law" / "pid.py")
    (src / "pyproject.toml").write_text(pyproject("my_law", "laws", 'pid = "my_law.pid:Pid"'))
    (src / "pid_scara.yaml").write_text(scenario_from("scara_smc", controller={"law": {
        "kind": "pid", "kp": [400.0, 400.0, 400.0], "ki": [100.0, 100.0, 100.0],
        "kd": [40.0, 40.0, 40.0], "i_max": [0.05, 0.05, 0.05]}}))
    check_counted("a law", src)
    env = install(src, tmp_path / "site")
    metrics = simulate(src, "pid_scara.yaml", env)
    assert metrics["law"] == "pid" and set(metrics["signals"]) >= {"e.joint1", "integral.joint1"}


def test_a_plant_engine_is_one_class_its_entry_point_and_a_scenario(tmp_path):
    src = tmp_path / "src"
    (src / "my_plant").mkdir(parents=True)
    (src / "my_plant" / "__init__.py").write_text("")
    shutil.copy(EXAMPLE / "pendulum.py", src / "my_plant" / "pendulum.py")
    (src / "pyproject.toml").write_text(pyproject(
        "my_plant", "plants", 'pendulum = "my_plant.pendulum:Pendulum"'))
    doc = yaml.safe_load((EXAMPLE / "pendulum_pid.yaml").read_text())
    doc["controller"]["ros__parameters"].update(
        reference={"kind": "joint_via_points", "times": [0.0, 1.0], "positions": [0.0, 1.0]},
        law={"kind": "pd", "kp": [60.0], "kd": [8.0]})
    (src / "pendulum_pd.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))
    check_counted("a plant engine", src)
    env = install(src, tmp_path / "site")
    metrics = simulate(src, "pendulum_pd.yaml", env)      # (4 s: 3 s held at the goal)
    assert metrics["law"] == "pd" and metrics["per_joint"]["final_abs_error"][0] < 0.2
