"""Read ROS 2 params files (``node: ros__parameters: {...}``) into flat dotted mappings.

The same file is given to ``ros2 run ... --ros-args --params-file`` and to the offline runner;
this module reproduces what rcl does with it (nested keys joined by dots, ``/**`` applied to
every node) and rejects malformed files with an error naming the key.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from robotctl_ros.params import ParameterError

WILDCARD = "/**"


def _flatten(prefix: str, value: Any, out: dict[str, Any]) -> None:
    if isinstance(value, dict):
        if not value:
            raise ParameterError(prefix, "empty mapping")
        for k, v in value.items():
            if not isinstance(k, str):
                raise ParameterError(f"{prefix}.{k}", "keys must be strings")
            _flatten(f"{prefix}.{k}" if prefix else k, v, out)
        return
    if isinstance(value, list):
        kinds = {type(v) for v in value}
        if any(isinstance(v, (dict, list)) for v in value):
            raise ParameterError(prefix, "lists must hold scalars (ROS parameters are 1-D)")
        if len(kinds) > 1 and kinds != {int, float}:
            raise ParameterError(prefix, f"list mixes types {sorted(k.__name__ for k in kinds)}")
        if kinds == {int, float}:
            raise ParameterError(prefix, "list mixes integers and floats; write e.g. 1.0, not 1")
    if value is None:
        raise ParameterError(prefix, "has no value")
    out[prefix] = value


def load_params_file(path: str | Path) -> dict[str, dict[str, Any]]:
    """``{node_name: {dotted_key: value}}`` from a ROS 2 params file, ``/**`` merged in."""
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ParameterError(str(path), "no such params file") from None
    except yaml.YAMLError as err:
        raise ParameterError(str(path), f"not valid YAML: {err}") from None
    if not isinstance(doc, dict) or not doc:
        raise ParameterError(str(path), "a params file must map node names to ros__parameters")
    nodes: dict[str, dict[str, Any]] = {}
    for node, body in doc.items():
        name = str(node)
        if not isinstance(body, dict) or set(body) != {"ros__parameters"}:
            raise ParameterError(name, "must hold exactly one key, 'ros__parameters'")
        flat: dict[str, Any] = {}
        params = body["ros__parameters"]
        if not isinstance(params, dict):
            raise ParameterError(f"{name}.ros__parameters", "must be a mapping")
        for k, v in params.items():
            _flatten(str(k), v, flat)
        nodes[name.lstrip("/") if name != WILDCARD else name] = flat
    shared = nodes.pop(WILDCARD, {})
    return {name: {**shared, **flat} for name, flat in nodes.items()}
