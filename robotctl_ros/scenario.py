"""A scenario: one ROS 2 params file holding every node's parameters plus the run settings.

Node names in the file: ``plant_sim`` (the plant node), ``controller`` (the controller node) and
``robotctl`` (run settings read only by the ``robotctl`` CLI; no ROS node has that name). The same
file is what ``ros2 run ... --ros-args --params-file`` takes.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from plant_sim.plants import Plant
from plant_sim.simulator import SimulatorParams, parse_plant_node
from robotctl_ros.bag.recording import RecorderParams
from robotctl_ros.control.loop import ControlLoop, parse_controller_node
from robotctl_ros.paramfile import load_params_file
from robotctl_ros.params import ParameterError, build, reject_unknown, spec

PLANT_NODE = "plant_sim"
CONTROLLER_NODE = "controller"
RUN_NODE = "robotctl"
RECORDER_NODE = "recorder"
#: parameters every rclpy node declares itself; a params file may set them for any node
ROS_BUILTIN = ("use_sim_time", "start_type_description_service")


@dataclass(frozen=True)
class RunParams:
    """Run settings of the ``robotctl`` pseudo-node."""

    duration_s: float = spec(10.0, "simulated time of a run", unit="s", low=0.0, strict_low=True)
    reach_band: tuple[float, ...] = spec((0.02,), "|e| band for reach_time_s, one value or one "
                                         "per joint", unit="rad or m", low=0.0, strict_low=True,
                                         min_size=1)
    window_start_s: float = spec(3.0, "start of the steady-state window of the window metrics",
                                 unit="s", low=0.0)


@dataclass(frozen=True)
class Scenario:
    """A validated scenario file. :meth:`plant` and :meth:`controller` build fresh instances."""

    path: Path
    nodes: dict[str, dict[str, Any]]
    run: RunParams

    def plant(self) -> tuple[SimulatorParams, Plant]:
        return parse_plant_node(self.nodes[PLANT_NODE], PLANT_NODE, ROS_BUILTIN)

    def controller(self) -> ControlLoop:
        return parse_controller_node(self.nodes[CONTROLLER_NODE], CONTROLLER_NODE,
                                     ignore=ROS_BUILTIN)


def load_scenario(path: str | Path) -> Scenario:
    """Load and fully validate a scenario; every error names the offending dotted key."""
    path = Path(path)
    return validate(path, load_params_file(path))


def with_overrides(scenario: Scenario, node: str, values: dict[str, Any]) -> Scenario:
    """A validated copy of ``scenario`` with ``values`` (dotted keys) set on ``node``."""
    nodes = {**scenario.nodes, node: {**scenario.nodes.get(node, {}), **values}}
    return validate(scenario.path, nodes)


def validate(path: Path, nodes: dict[str, dict[str, Any]]) -> Scenario:
    """Check every node section and their consistency; the :class:`Scenario` if all is well."""
    for required in (PLANT_NODE, CONTROLLER_NODE):
        if required not in nodes:
            raise ParameterError(required, f"{path}: missing node section '{required}'")
    extra = sorted(set(nodes) - {PLANT_NODE, CONTROLLER_NODE, RUN_NODE, RECORDER_NODE})
    if extra:
        raise ParameterError(extra[0], f"{path}: unknown node section (expected "
                             f"{PLANT_NODE}, {CONTROLLER_NODE}, {RECORDER_NODE}, {RUN_NODE})")
    run_flat = nodes.get(RUN_NODE, {})
    used: set[str] = set()
    try:
        run = build(RunParams, run_flat, "", used)
        reject_unknown(run_flat, used, "", ROS_BUILTIN)
    except ParameterError as err:
        raise err.under(RUN_NODE + ".") from None
    if RECORDER_NODE in nodes:  # its output directory is given per run
        rec_flat = {"output": "-", **nodes[RECORDER_NODE]}
        used = set()
        try:
            build(RecorderParams, rec_flat, "", used)
            reject_unknown(rec_flat, used, "", ROS_BUILTIN)
        except ParameterError as err:
            raise err.under(RECORDER_NODE + ".") from None
    scenario = Scenario(path, nodes, run)
    sim, plant = scenario.plant()
    loop = scenario.controller()
    if loop.params.period_s != sim.period_s:
        raise ParameterError(f"{CONTROLLER_NODE}.period_s", f"{loop.params.period_s} differs "
                             f"from {PLANT_NODE}.period_s = {sim.period_s}")
    missing = [j for j in loop.joint_names if j not in plant.joint_names]
    if missing:
        raise ParameterError(f"{CONTROLLER_NODE}.joint_names", f"{missing} not published by "
                             f"the plant (it has {list(plant.joint_names)})")
    if loop.law.output != plant.input_kind:
        raise ParameterError(f"{CONTROLLER_NODE}.law.kind", f"'{loop.law.kind}' commands "
                             f"{loop.law.output}, the plant takes {plant.input_kind}")
    if len(run.reach_band) not in (1, len(loop.joint_names)):
        raise ParameterError(f"{RUN_NODE}.reach_band", f"give 1 or {len(loop.joint_names)} "
                             f"values, got {len(run.reach_band)}")
    return scenario
