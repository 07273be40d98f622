"""Read ROS 2 params files (``node: ros__parameters: {...}``) into flat dotted mappings.

The same file is given to ``ros2 run ... --ros-args --params-file`` and to the offline runner;
this module reproduces what rcl does with it (nested keys joined by dots, ``/**`` applied to
every node) and rejects malformed files with an error naming the key.
"""
from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from robotctl_ros.params import MAX_LIST, ParameterError

WILDCARD = "/**"
#: where ``package://robotctl_ros/`` points: this package (the shipped arms are in arms/)
PACKAGE_DIR = Path(__file__).resolve().parent
#: a scenario is a few kB; a larger file is refused before it is parsed
MAX_FILE_BYTES = 1 << 20


class RclLoader(yaml.SafeLoader):
    """Plain scalars typed as rcl's parameter parser types them, not as YAML 1.1 does, so a file
    means the same to ``robotctl`` and to the nodes: ``1e-3``, ``1E5``, ``inf`` and ``nan`` are
    floats (strtod), ``0x10`` and ``012`` integers (strtol, base 0), ``1_000``, ``1:30`` and ``~``
    strings; booleans are YAML 1.1's words (y/n/yes/no/on/off/true/false: a bare ``y`` is a
    bool to rcl); mapping keys are strings. Quoted scalars are strings. ``test_hardening.py``
    checks this against rcl on a table of scalars."""


class AliasRefused(yaml.YAMLError):
    """A params file that uses a YAML alias (``*name``): refused while it is read, before
    any expansion (a "billion laughs" file would otherwise take seconds to minutes)."""

    def __init__(self, event):
        super().__init__(f"line {event.start_mark.line + 1}: the alias *{event.anchor} is "
                         f"refused: a params file takes no YAML anchors or aliases (write the "
                         f"values out)")


def _compose_node(loader, parent, index):
    if loader.check_event(yaml.AliasEvent):
        raise AliasRefused(loader.peek_event())
    return yaml.SafeLoader.compose_node(loader, parent, index)


RclLoader.compose_node = _compose_node


def _string_keys(loader, node, deep=False):
    """A mapping whose keys stay the text they are written as (rcl's node and parameter
    names: a key ``n`` is not a bool)."""
    for key, _ in node.value:
        if isinstance(key, yaml.ScalarNode):
            key.tag = "tag:yaml.org,2002:str"
    return yaml.SafeLoader.construct_mapping(loader, node, deep)


RclLoader.construct_mapping = _string_keys
RclLoader.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag == "tag:yaml.org,2002:null"]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
for _ch, _resolvers in RclLoader.yaml_implicit_resolvers.items():
    _resolvers[:] = [(tag, re.compile(r"^$")) for tag, _ in _resolvers]   # only '' is null
_BOOL = re.compile(r"^(?:[yYnN]|yes|Yes|YES|no|No|NO|true|True|TRUE|false|False|FALSE|on|On|ON"
                   r"|off|Off|OFF)$")
_INT = re.compile(r"^[-+]?(?:0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)$")
_FLOAT = re.compile(r"^[-+]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?|\.?(?:inf|Inf|INF)"
                    r"(?:inity)?|\.?(?:nan|NaN|NAN))$")
_YAML_SPECIAL = re.compile(r"^[-+]?\.(?:inf|Inf|INF|nan|NaN|NAN)$")   # YAML's .inf, .nan
for _tag, _rx in (("tag:yaml.org,2002:bool", _BOOL), ("tag:rcl,int", _INT),
                  ("tag:rcl,float", _FLOAT)):
    RclLoader.add_implicit_resolver(_tag, _rx, list("-+0123456789.iInNyYtTfFoO"))


def _strtol(loader, node) -> int:
    text = loader.construct_scalar(node)
    sign, digits = (-1, text[1:]) if text[0] == "-" else (1, text.lstrip("+"))
    if digits[:2] in ("0x", "0X"):
        return sign * int(digits, 16)
    return sign * int(digits, 8 if len(digits) > 1 and digits[0] == "0" else 10)


def _strtod(loader, node) -> float:
    text = loader.construct_scalar(node)
    return float(text.replace(".", "", 1) if _YAML_SPECIAL.match(text) else text)


def _bool(loader, node) -> bool:
    return loader.construct_scalar(node).lower() in ("y", "yes", "true", "on")


RclLoader.add_constructor("tag:yaml.org,2002:bool", _bool)
RclLoader.add_constructor("tag:rcl,int", _strtol)
RclLoader.add_constructor("tag:rcl,float", _strtod)


def _check_unique_keys(node: yaml.Node, path: str, prefix: str = "") -> None:
    """Every mapping of the composed document holds each key once (YAML takes the last of two
    silently; rcl too): a repeated one is refused naming its dotted key, both lines and the
    file. ``ros__parameters`` is not part of a dotted key."""
    if isinstance(node, yaml.SequenceNode):
        for item in node.value:
            _check_unique_keys(item, path, prefix)
    if not isinstance(node, yaml.MappingNode):
        return
    seen: dict[str, int] = {}
    for key_node, value_node in node.value:
        key = str(key_node.value)
        line = key_node.start_mark.line + 1
        dotted = prefix if key == "ros__parameters" else f"{prefix}.{key}" if prefix else key
        if key in seen:
            raise ParameterError(dotted, f"given twice in {path} (lines {seen[key]} and {line}); "
                                 f"YAML would silently keep the second: keep one")
        seen[key] = line
        _check_unique_keys(value_node, path, dotted)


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
        if len(value) > MAX_LIST:
            raise ParameterError(prefix, f"{len(value)} values; a parameter list holds at most "
                                 f"{MAX_LIST}")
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
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ParameterError(str(path), f"{size} bytes: a params file over "
                                 f"{MAX_FILE_BYTES} bytes is refused (scenarios are a few kB)")
        loader = RclLoader(path.read_text())      # (parsed once: composed, checked, built)
        try:
            node = loader.get_single_node()
            if node is not None:
                _check_unique_keys(node, str(path))
            doc = loader.construct_document(node) if node is not None else None
        finally:
            loader.dispose()
    except FileNotFoundError:
        raise ParameterError(str(path), "no such params file") from None
    except IsADirectoryError:
        raise ParameterError(str(path), "is a directory, not a params file") from None
    except (PermissionError, UnicodeDecodeError) as err:
        raise ParameterError(str(path), f"cannot be read ({err})") from None
    except AliasRefused as err:
        raise ParameterError(str(path), str(err)) from None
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
        try:
            for k, v in params.items():
                _flatten(str(k), v, flat)
        except ParameterError as err:
            raise err.under(f"{name.lstrip('/') if name != WILDCARD else name}.") from None
        nodes[name.lstrip("/") if name != WILDCARD else name] = flat
    shared = nodes.pop(WILDCARD, {})
    return {name: {**shared, **flat} for name, flat in nodes.items()}


def reads_as_string(text: str) -> bool:
    """Whether rcl reads the plain (unquoted) scalar ``text`` as a string."""
    return bool(text) and not any(rx.match(text) for rx in (_BOOL, _INT, _FLOAT))


class RclDumper(yaml.SafeDumper):
    """Writes params files rcl reads back as written: a string rcl would take for a bool or a
    number (``y``, ``1e3``) is quoted."""


def _represent_str(dumper: yaml.SafeDumper, value: str):
    style = None if reads_as_string(value) else "'"
    return dumper.represent_scalar("tag:yaml.org,2002:str", value, style=style)


RclDumper.add_representer(str, _represent_str)


def resolve_path(value: str, key: str) -> Path:
    """A file named by the parameter ``key``: package://robotctl_ros/... in this package,
    package://<other>/... in that ROS package's share directory (ament_index), else a path."""
    if not value.startswith("package://"):
        return Path(value).expanduser()
    package, _, rest = value[len("package://"):].partition("/")
    if package == "robotctl_ros":
        return PACKAGE_DIR / rest
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory(package)) / rest
    except Exception as err:    # (no ament index here, or no such package)
        raise ParameterError(key, f"cannot resolve '{value}': package '{package}' not found "
                             f"({type(err).__name__}); give a file path instead") from None
