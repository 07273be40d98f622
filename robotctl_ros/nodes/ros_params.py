"""ROS parameters from the typed schemas.

A node reads the overrides rcl gathered for it (``--params-file``, ``-p``, ``/**``), validates
them with the same pure parser the offline runner uses, then declares every schema parameter
with its description, unit, bounds and validated value, so ``ros2 param list/describe/dump``
show the full, checked configuration; read-only, but for the values that may change while the
node runs (:class:`LiveParameters`).
"""
from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterEvent,
    SetParametersResult,
)
from rclpy.node import Node

from robotctl_ros.bag import changes
from robotctl_ros.nodes.conversions import QOS_DEPTH
from robotctl_ros.params import ParameterError, build, describe, reject_unknown
from robotctl_ros.retune import EVENTS, Schedule, check_live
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


def _descriptor(info, live: bool) -> ParameterDescriptor:
    """The schema's description, unit, bounds and constraints, as ``ros2 param describe`` and
    rqt_reconfigure show them; writable only where the value may change while running."""
    d = ParameterDescriptor(description=info.description, read_only=not live,
                            dynamic_typing=True,
                            additional_constraints=info.constraints or "")
    scalar = info.default
    low, high = info.low, info.high
    if isinstance(scalar, float) and (low is not None or high is not None):
        d.floating_point_range = [FloatingPointRange(
            from_value=float(low if low is not None else -_BIG),
            to_value=float(high if high is not None else _BIG), step=0.0)]
    elif isinstance(scalar, int) and not isinstance(scalar, bool) and \
            (low is not None or high is not None):
        d.integer_range = [IntegerRange(from_value=int(low if low is not None else -2**63),
                                        to_value=int(high if high is not None else 2**63 - 1),
                                        step=0)]
    return d


#: the open end of a one-sided floating-point range
_BIG = 1.7e308


def declare_validated(node: Node, schema_instance: Any, prefix: str = "",
                      live: Callable[[str], bool] = lambda key: False) -> None:
    """Declare every parameter of a validated schema instance with its description, unit and
    bounds; read-only unless ``live(name)`` (:func:`robotctl_ros.retune.is_live`)."""
    for info in describe(schema_instance, prefix):
        value = list(info.default) if isinstance(info.default, tuple) else info.default
        node.declare_parameter(info.name, value, _descriptor(info, live(info.name)))


def declare_section(node: Node, section: str, kind: str, params: Any,
                    live: Callable[[str], bool] = lambda key: False) -> None:
    """Declare ``<section>.kind`` (read-only) and the selected class's validated parameters."""
    node.declare_parameter(f"{section}.kind", kind, ParameterDescriptor(
        description=f"which {section} implementation runs", read_only=True, dynamic_typing=True))
    declare_validated(node, params, f"{section}.", live)


class LiveParameters:
    """A node's values that change while it runs (:mod:`robotctl_ros.retune`): a ``ros2 param
    set`` (the ``rcl_interfaces`` SetParameters service) is validated at once by ``rebuild``,
    the node's own parser on its current values with the new ones (the same schema and checks
    as at start, the law's design work included), and refused with the reason, changing
    nothing; an accepted one waits for the node's next sample boundary (:meth:`due`), as do its
    scheduled changes (``events.*``). Each change that takes effect is published on
    ``parameter_changes`` stamped with its sample (:mod:`robotctl_ros.bag.changes`)."""

    def __init__(self, node: Node, role: str, flat: dict[str, Any],
                 rebuild: Callable[[dict[str, Any]], Any], period_s: float,
                 events: list | None = None, end_s: float = 0.0):
        self.node, self.role, self.rebuild = node, role, rebuild
        self.flat = dict(flat)
        check_events(events or [], self.flat, rebuild, role, end_s)
        self.schedule = Schedule(events or [], period_s)
        self.pending: list[tuple[dict[str, Any], Any]] = []     # (values, rebuilt)
        self.accepted = self.refused = 0
        self.pub = node.create_publisher(ParameterEvent, changes.TOPIC, QOS_DEPTH)
        node.add_on_set_parameters_callback(self._on_set)

    def _on_set(self, params) -> SetParametersResult:
        values = {p.name: _plain(p.value) for p in params if p.name not in ROS_BUILTIN}
        if not values:                 # (use_sim_time and the like: rclpy's own)
            return SetParametersResult(successful=True, reason="")
        try:
            check_live(self.role, values)
            flat = {**self.flat, **values}
            rebuilt = self.rebuild(flat)
        except ParameterError as err:
            self.refused += 1
            self.node.get_logger().error(f"parameter change refused: {err}")
            return SetParametersResult(successful=False, reason=str(err))
        self.flat = flat
        self.pending.append((values, rebuilt))
        self.accepted += 1
        return SetParametersResult(successful=True, reason="")

    def due(self, k: int) -> list[tuple[dict[str, Any], Any]]:
        """The changes that take effect at sample k: the accepted ones, then those scheduled
        by k (each rebuilt on the values before it), in order; each taken once."""
        out, self.pending = self.pending, []
        for change in self.schedule.due(k):
            self.flat = {**self.flat, **change.values}
            out.append((change.values, self.rebuild(self.flat)))
        return out

    def took_effect(self, stamp_ns: int, values: dict[str, Any]) -> None:
        """Say and publish that ``values`` took effect at the sample stamped ``stamp_ns``."""
        self.pub.publish(changes.encode(stamp_ns, self.node.get_fully_qualified_name(),
                                        values))
        self.node.get_logger().info(f"parameters changed at the sample stamped "
                                    f"{stamp_ns * 1e-9:.6f} s: {values}")


def check_events(events: list, flat: dict[str, Any], rebuild: Callable[[dict[str, Any]], Any],
                 role: str, end_s: float = 0.0) -> None:
    """A node's scheduled changes validated at start as a live set is (``rebuild`` on the
    values with each change and those before it), each at or past ``end_s`` (the run's end
    where the node knows it; 0: it runs until stopped) refused: it would never apply."""
    for change in events:
        where = f"{role}.{EVENTS}{change.name}"
        if end_s > 0 and change.t_s >= end_s:
            raise ParameterError(f"{where}.t_s", f"{change.t_s} s is at or past the run's end "
                                 f"(duration_s {end_s} s): it would never apply")
        flat = {**flat, **change.values}
        try:
            rebuild(flat)
        except ParameterError as err:
            key = err.key.removeprefix(f"{role}.")
            raise ParameterError(f"{where}.set.{key}", f"(at t = {change.t_s} s) "
                                 f"{err.problem}") from None


def _plain(value):
    """An rclpy parameter value as the schemas take it (lists, not array.array)."""
    return value if isinstance(value, (str, bool, int, float)) or value is None else list(value)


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
