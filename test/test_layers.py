"""The layers point one way (docs/architecture.md): every import of this repository's own
modules goes to the same layer or a lower one, and only the ROS layers import rclpy or message
packages. The shared core (parameters, registry, models, kernels, time and loop statistics) is
what the simulator and the controllers both stand on."""
from __future__ import annotations

import ast

import pytest

from conftest import REPO

#: lowest first; a module belongs to the layer of its longest matching prefix
LAYERS = (
    ("core", ("robotctl_ros", "robotctl_ros.errors", "robotctl_ros.params",
              "robotctl_ros.paramfile", "robotctl_ros.sampling", "robotctl_ros.registry",
              "robotctl_ros.qos",
              "robotctl_ros.realtime", "robotctl_ros.loopstats", "robotctl_ros.kernels",
              "robotctl_ros.models", "robotctl_ros.record", "robotctl_ros.retune")),
    ("messages and drawing", ("robotctl_ros.bag", "robotctl_ros.visual")),
    ("plants, laws, references, observers", (
        "plant_sim", "robotctl_ros.blocks", "robotctl_ros.control", "robotctl_ros.reference",
        "robotctl_ros.observers")),
    ("scenarios and loops", ("robotctl_ros.scenario", "robotctl_ros.compiled",
                             "robotctl_ros.runner", "robotctl_ros.hardware",
                             "robotctl_ros.analysis", "robotctl_ros.identify")),
    ("ROS nodes", ("robotctl_ros.nodes",)),
    ("applications", ("robotctl_ros.launch", "robotctl_ros.rundir", "robotctl_ros.sweep",
                      "robotctl_ros.tune",
                      "robotctl_ros.papers", "robotctl_ros.paramdoc", "robotctl_ros.warm",
                      "robotctl_ros.cli")),
)
ROS = ("rclpy", "sensor_msgs", "std_msgs", "geometry_msgs", "rosgraph_msgs",
       "visualization_msgs", "diagnostic_msgs", "lifecycle_msgs", "builtin_interfaces",
       "trajectory_msgs")
FIRST_ROS_LAYER = 4


def layer_of(module: str) -> int:
    best, level = -1, None
    for i, (_, prefixes) in enumerate(LAYERS):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best:
                best, level = len(prefix), i
    assert level is not None, f"{module} is in no layer: add it to LAYERS"
    return level


def modules():
    for package in ("robotctl_ros", "plant_sim"):
        for path in sorted((REPO / package).rglob("*.py")):
            name = ".".join(path.relative_to(REPO).with_suffix("").parts)
            yield name.removesuffix(".__init__"), path


def imported(path):
    """Absolute imports anywhere in the file (deferred ones included)."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module
        elif isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)


@pytest.mark.parametrize("module, path", list(modules()), ids=lambda v: str(v)[:60])
def test_imports_point_down(module, path):
    level = layer_of(module)
    for name in imported(path):
        top = name.split(".")[0]
        if top in ("robotctl_ros", "plant_sim"):
            assert layer_of(name) <= level, (f"{module} ({LAYERS[level][0]}) imports {name} "
                                              f"({LAYERS[layer_of(name)][0]})")
        if top in ROS:
            assert level >= FIRST_ROS_LAYER, f"{module} ({LAYERS[level][0]}) imports {name}"


def test_no_module_imports_itself_round_a_circle():
    """Within a layer too, imports point one way: no circle of this repository's modules
    (deferred imports included), e.g. scenario -> hardware.cycle -> compiled -> scenario."""
    known = dict(modules())
    graph = {}
    for module, path in known.items():
        targets = set()
        for name in imported(path):
            while name and name not in known:     # `from a.b import c`: the module a.b
                name = name.rpartition(".")[0]
            if name and name != module:
                targets.add(name)
        graph[module] = targets
    state: dict[str, int] = {}       # 1: on the path, 2: done

    def visit(module, path):
        state[module] = 1
        for target in sorted(graph[module]):
            if state.get(target) == 1:
                circle = path[path.index(target):] + [target]
                pytest.fail("import circle: " + " -> ".join(circle))
            if target not in state:
                visit(target, path + [target])
        state[module] = 2
    for module in sorted(graph):
        if module not in state:
            visit(module, [module])
