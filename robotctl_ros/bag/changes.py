"""``parameter_changes``: a node's values changed while it ran, stamped with the sample they took
effect at (``rcl_interfaces/msg/ParameterEvent``: the node, the changed parameters, the
sample's stamp). The nodes publish these bytes and the offline runner writes them, so both
bags hold the same; :func:`read_changes` gives them back for the report."""
from __future__ import annotations

from typing import Any

import numpy as np

from robotctl_ros.bag.writer import TYPESTORE

TOPIC = "parameter_changes"
MSGTYPE = "rcl_interfaces/msg/ParameterEvent"
_T = TYPESTORE.types
# rcl_interfaces/msg/ParameterType
_BOOL, _INT, _DOUBLE, _STRING = 1, 2, 3, 4
_BOOL_ARRAY, _INT_ARRAY, _DOUBLE_ARRAY, _STRING_ARRAY = 6, 7, 8, 9


def _value(v: Any):
    """An rcl_interfaces/ParameterValue holding ``v`` (a scalar or a list of one type)."""
    arrays = {"byte_array_value": np.zeros(0, np.uint8), "bool_array_value": np.zeros(0, bool),
              "integer_array_value": np.zeros(0, np.int64),
              "double_array_value": np.zeros(0, np.float64), "string_array_value": []}
    fields = dict(type=0, bool_value=False, integer_value=0, double_value=0.0, string_value="",
                  **arrays)
    if isinstance(v, bool):
        fields.update(type=_BOOL, bool_value=v)
    elif isinstance(v, int):
        fields.update(type=_INT, integer_value=v)
    elif isinstance(v, float):
        fields.update(type=_DOUBLE, double_value=v)
    elif isinstance(v, str):
        fields.update(type=_STRING, string_value=v)
    else:
        items = list(v)
        kind = type(items[0]) if items else float
        if kind is str:
            fields.update(type=_STRING_ARRAY, string_array_value=items)
        else:
            key, code, dtype = {bool: ("bool_array_value", _BOOL_ARRAY, bool),
                                int: ("integer_array_value", _INT_ARRAY, np.int64)}.get(
                kind, ("double_array_value", _DOUBLE_ARRAY, np.float64))
            fields.update(type=code, **{key: np.array(items, dtype=dtype)})
    return _T["rcl_interfaces/msg/ParameterValue"](**fields)


def encode(t_ns: int, node: str, values: dict[str, Any]) -> bytes:
    """The ParameterEvent of ``values`` (dotted name -> value) of ``node`` taking effect at the
    sample stamped ``t_ns``, CDR-serialized."""
    sec, nsec = divmod(t_ns, 1_000_000_000)
    msg = _T[MSGTYPE](
        stamp=_T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec), node=node,
        new_parameters=[], deleted_parameters=[],
        changed_parameters=[_T["rcl_interfaces/msg/Parameter"](name=k, value=_value(v))
                            for k, v in sorted(values.items())])
    return bytes(TYPESTORE.serialize_cdr(msg, MSGTYPE))


def decode(msg) -> tuple[int, str, dict[str, Any]]:
    """(stamp [ns], node, {name: value}) of a decoded ParameterEvent."""
    out = {}
    for p in msg.changed_parameters:
        v = p.value
        out[p.name] = {_BOOL: v.bool_value, _INT: v.integer_value, _DOUBLE: v.double_value,
                       _STRING: v.string_value, _BOOL_ARRAY: list(v.bool_array_value),
                       _INT_ARRAY: [int(x) for x in v.integer_array_value],
                       _DOUBLE_ARRAY: [float(x) for x in v.double_array_value],
                       _STRING_ARRAY: list(v.string_array_value)}.get(v.type)
    return msg.stamp.sec * 1_000_000_000 + msg.stamp.nanosec, msg.node, out
