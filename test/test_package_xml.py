"""package.xml declares what the code imports: every third-party module imported by the package
(robotctl_ros/, plant_sim/) is an exec_depend by its rosdep key, every one the tests import a
test_depend (or exec_depend), so `rosdep install --from-paths` installs what the nodes need."""
from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET

import pytest

from conftest import REPO

#: import name -> rosdep key (ROS packages are their own key); None: optional, pip only
ROSDEP = {"numpy": "python3-numpy", "yaml": "python3-yaml", "matplotlib": "python3-matplotlib",
          "pinocchio": "pinocchio", "rosbags": "python3-rosbags-pip",
          "mcap": "mcap-ros2-support", "mcap_ros2": "mcap-ros2-support",
          "pytest": "python3-pytest", "hypothesis": "python3-hypothesis",
          "websockets": "python3-websockets", "numba": "python3-numba",
          "scipy": "python3-scipy",
          # pip only (rosdistro has no key): the live view, the sweep table, the Dask engine
          "foxglove": None, "pyarrow": None, "distributed": None, "optuna": None,
          "sqlalchemy": "python3-sqlalchemy",
          # an optional extra, the MuJoCo plant: rosdistro's pip key
          "mujoco": "python3-mujoco-pip"}
ROS = {"rclpy", "ament_index_python", "builtin_interfaces", "rcl_interfaces"}
OWN = {"robotctl_ros", "plant_sim", "conftest", "ros_helpers", "parallel", "oldest",
       "test_lockstep_ros",
       "test_retune", "test_urdf_model", "test_identify",
       "arms"}    # (arms: scripts/arms.py, the shipped URDFs)


def imports(*roots: str) -> set[str]:
    found = set()
    for root in roots:
        for path in (REPO / root).rglob("*.py"):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.Import):
                    found |= {a.name.split(".")[0] for a in node.names}
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    found.add(node.module.split(".")[0])
    return {m for m in found if m not in sys.stdlib_module_names and m not in OWN}


def key(module: str) -> str | None:
    if module in ROSDEP:
        return ROSDEP[module]
    if module in ROS or module.endswith("_msgs"):
        return module
    pytest.fail(f"import '{module}' has no rosdep key in test_package_xml.ROSDEP: find it "
                f"(rosdistro rosdep/*.yaml), declare it in package.xml and add it here")


def declared(tag: str) -> set[str]:
    return {e.text for e in ET.parse(REPO / "package.xml").getroot().iter(tag)}


def test_every_runtime_import_is_an_exec_depend():
    missing = {m: key(m) for m in imports("robotctl_ros", "plant_sim")
               if key(m) is not None and key(m) not in declared("exec_depend")}
    assert not missing, f"package.xml lacks exec_depend for {missing}"


def test_every_test_import_is_declared():
    have = declared("exec_depend") | declared("test_depend")
    missing = {m: key(m) for m in imports("test") if key(m) is not None and key(m) not in have}
    assert not missing, f"package.xml lacks test_depend for {missing}"


def test_the_optional_live_view_is_imported_only_where_it_is_used():
    """foxglove-sdk has no rosdep key: only the live view node imports it, and that import
    is guarded, so the other nodes and the CLI run without it."""
    users = [p.relative_to(REPO).as_posix() for p in (REPO / "robotctl_ros").rglob("*.py")
             if "import foxglove" in p.read_text()]
    assert users == ["robotctl_ros/nodes/live_node.py"]
    assert "except ImportError" in (REPO / users[0]).read_text()
