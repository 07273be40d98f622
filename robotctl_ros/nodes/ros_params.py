"""ROS parameters from the typed schemas.

A node reads the overrides rcl gathered for it (``--params-file``, ``-p``, ``/**``), validates
them with the same pure parser the offline runner uses, then declares every schema parameter
read-only with its description and validated value, so ``ros2 param list/describe/dump`` show
the full, checked configuration.
"""
from __future__ import annotations

from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from robotctl_ros.params import ParameterError, build, describe, reject_unknown
from robotctl_ros.scenario import ROS_BUILTIN


def override_values(node: Node) -> dict[str, Any]:
    """``{dotted name: value}`` of every parameter override given to ``node``."""
    # rclpy keeps the rcl overrides in Node._parameter_overrides (public API has no accessor
    # for overrides that were not declared; we need them all to reject unknown keys).
    out: dict[str, Any] = {}
    for name, param in node._parameter_overrides.items():
        value = param.value
        if value is None:      # rcl gives an empty list ``[]`` no type: NOT_SET
            value = []
        out[name] = value if isinstance(value, (str, bool, int, float)) else list(value)
    return out


def declare_validated(node: Node, schema_instance: Any, prefix: str = "") -> None:
    """Declare every parameter of a validated schema instance, read-only, with description."""
    for info in describe(schema_instance, prefix):
        value = list(info.default) if isinstance(info.default, tuple) else info.default
        node.declare_parameter(info.name, value, ParameterDescriptor(
            description=info.description, read_only=True, dynamic_typing=True))


def declare_section(node: Node, section: str, kind: str, params: Any) -> None:
    """Declare ``<section>.kind`` and the selected class's validated parameters, read-only."""
    node.declare_parameter(f"{section}.kind", kind, ParameterDescriptor(
        description=f"which {section} implementation runs", read_only=True, dynamic_typing=True))
    declare_validated(node, params, f"{section}.")


def node_params(node: Node, schema: type) -> Any:
    """The node's parameter overrides validated into ``schema`` (unknown keys refused), then
    declared read-only; a ParameterError names the key under the node's name."""
    flat = override_values(node)
    used: set[str] = set()
    try:
        params = build(schema, flat, "", used)
        reject_unknown(flat, used, "", ROS_BUILTIN)
    except ParameterError as err:
        raise err.under(node.get_name() + ".") from None
    declare_validated(node, params)
    return params
