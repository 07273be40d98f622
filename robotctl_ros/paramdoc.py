"""The parameter reference (``docs/parameters.md``), generated from the schemas: every node's own
parameters, then the parameters of each registered plant, law, reference, nominal model and
observer, with defaults, checks and units. ``robotctl params`` prints it; a test keeps the file
current."""
from __future__ import annotations

from collections.abc import Iterable

from plant_sim.plants import PLANTS
from plant_sim.simulator import SimulatorParams
from robotctl_ros.bag.recording import RecorderParams
from robotctl_ros.control import LAWS
from robotctl_ros.control.loop import ControllerParams
from robotctl_ros.hardware.loop_params import LoopNodeParams
from robotctl_ros.models import MODELS
from robotctl_ros.observers import OBSERVERS, ObserverNodeParams
from robotctl_ros.params import describe
from robotctl_ros.reference import REFERENCES
from robotctl_ros.scenario import (
    CONTROLLER_NODE,
    LOOP_NODE,
    OBSERVER_NODE,
    PLANT_NODE,
    RECORDER_NODE,
    RUN_NODE,
    RunParams,
)

#: (node, its own schema, the sections selected by kind: (prefix, registry))
NODES = ((PLANT_NODE, SimulatorParams, (("plant.", PLANTS),)),
         (CONTROLLER_NODE, ControllerParams, (("law.", LAWS), ("reference.", REFERENCES),
                                              ("nominal.", MODELS))),
         (OBSERVER_NODE, ObserverNodeParams, (("", OBSERVERS),)),
         (RECORDER_NODE, RecorderParams, ()),
         (LOOP_NODE, LoopNodeParams, ()),
         (RUN_NODE, RunParams, ()))

HEADER = """# Parameter reference

Generated from the parameter schemas by `robotctl params > docs/parameters.md` (a test fails
when this file is out of date). A scenario file is a ROS 2 params file: each node's parameters
sit under `<node>: ros__parameters:`; a section selected by `kind` takes the parameters of the
class of that name (its entry point, see [extending.md](extending.md)). `required` values have
no default: the scenario gives them.
"""


def _fmt(value) -> str:
    if isinstance(value, tuple):
        value = [round(v, 6) if isinstance(v, float) else v for v in value]
    return "required" if repr(value) == "required" else f"`{value}`"


def _table(schema, prefix: str) -> list[str]:
    rows = ["| parameter | default | checks | description |", "| --- | --- | --- | --- |"]
    for info in describe(schema, prefix):
        text = info.description.replace("|", "\\|")   # (a table cell)
        rows.append(f"| `{info.name}` | {_fmt(info.default)} | {info.constraints} | {text} |")
    return rows


def symbols() -> list[str]:
    """The laws' keys beside the papers' symbols they stand for, and the keys they replace
    (a schema's ``RENAMED``): one name per concept across the laws (gains ``kp``, ``kd``,
    target impedance ``M_d``, ``D_d``, ``K_d``), whatever each paper calls it."""
    rows = ["## Symbols and keys", "",
            "The laws' parameters under one name per concept, beside each paper's symbol. A "
            "key of an earlier release is refused with a line naming its new key.", "",
            "| law | key | symbol (source) | earlier key |", "| --- | --- | --- | --- |"]
    for kind in LAWS.names():
        cls = LAWS.get(kind).Params
        was = {new: old for old, new in getattr(cls, "RENAMED", {}).items()}
        for info in describe(cls, "law."):
            if info.symbol:
                key = info.name.removeprefix("law.")
                earlier = f"`law.{was[key]}`" if key in was else ""
                rows.append(f"| `{kind}` | `{info.name}` | {info.symbol} | {earlier} |")
    return [*rows, ""]


def reference(kinds: Iterable[str] = ()) -> str:
    """The reference as Markdown; with ``kinds``, only those kinds' tables."""
    only = set(kinds)
    out = [] if only else [HEADER]
    for node, schema, sections in NODES:
        if not only:
            out += [f"## Node `{node}`", "", *_table(schema, ""), ""]
        for prefix, registry in sections:
            for kind in registry.names():
                if only and kind not in only:
                    continue
                cls = registry.get(kind)
                source = registry.entry_point(kind).value
                out += [f"### `{node}`: `{prefix}kind: {kind}`", "",
                        f"{registry.what.capitalize()} `{source}`.", "",
                        *_table(cls.Params, prefix), ""]
    if not only:
        out += symbols()
    return "\n".join(out)
