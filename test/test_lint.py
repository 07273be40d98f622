"""ruff (line length 99, as ament) passes on the whole tree; the pure core imports no ROS."""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

from conftest import REPO

PURE = ["robotctl_ros/models", "robotctl_ros/control",
        "robotctl_ros/blocks", "robotctl_ros/reference", "robotctl_ros/analysis",
        "robotctl_ros/params.py", "robotctl_ros/paramfile.py", "robotctl_ros/registry.py",
        "robotctl_ros/scenario.py", "robotctl_ros/runner.py", "robotctl_ros/record.py",
        "plant_sim/plants", "plant_sim/simulator.py", "plant_sim/integrators.py"]
ROS = re.compile(r"^\s*(import|from)\s+(rclpy|\w+_msgs|builtin_interfaces|rcl_interfaces)\b",
                 re.M)


def test_ruff_clean():
    ruff = shutil.which("ruff", path=str(Path(sys.executable).parent)) or shutil.which("ruff")
    assert ruff, "ruff not installed (requirements.txt)"
    proc = subprocess.run([ruff, "check", str(REPO)], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_pure_core_imports_no_ros():
    for entry in PURE:
        path = REPO / entry
        for f in ([path] if path.suffix == ".py" else sorted(path.rglob("*.py"))):
            assert not ROS.search(f.read_text()), f"{f.relative_to(REPO)} imports ROS"


#: the longest function outside the numba kernels (where a split can cost the constant
#: folding measured in the compiled loop) and the longest node module, in lines
MAX_FUNCTION, MAX_NODE = 60, 250


def test_functions_are_short_and_nodes_thin():
    import ast
    long = []
    for root in ("robotctl_ros", "plant_sim"):
        for path in sorted((REPO / root).rglob("*.py")):
            if "kernels" in path.relative_to(REPO).parts:
                continue
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                    size = node.end_lineno - node.lineno + 1
                    if size > MAX_FUNCTION:
                        long.append(f"{path.relative_to(REPO)}:{node.lineno} {node.name} "
                                    f"({size} lines)")
    fat = [f"{p.relative_to(REPO)} ({n} lines)" for p in sorted(
        (REPO / "robotctl_ros" / "nodes").glob("*.py"))
        if (n := len(p.read_text().splitlines())) > MAX_NODE]
    assert not long, f"functions over {MAX_FUNCTION} lines: {long}"
    assert not fat, f"node modules over {MAX_NODE} lines: {fat}"
