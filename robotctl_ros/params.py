"""Typed parameter schemas shared by YAML files, ROS parameters and the offline runner.

A schema is a frozen dataclass whose fields are declared with :func:`spec` (unit, description,
bounds, size). Nested dataclasses become dotted names (``law.lam``), exactly the names ROS 2
gives nested keys of a ``ros__parameters`` block. :func:`build` turns a flat ``{dotted: value}``
mapping into a validated instance; :func:`describe` lists every parameter with its default for
ROS declarations and documentation. Every failure is a :class:`ParameterError` naming the key.
"""
from __future__ import annotations

import contextlib
import dataclasses
import functools
import math
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from robotctl_ros.errors import UsageError

#: sample periods: at least 1 µs (1 MHz), at most 10 s
MIN_PERIOD_S, MAX_PERIOD_S = 1e-6, 10.0
#: the longest list a parameter may hold (per-joint vectors, tables, rule bases)
MAX_LIST = 10_000
#: |x| of a real-valued parameter without a declared ``high``: no gain, rate, mass or
#: stiffness of an arm, its model or its law is larger in SI units (steel's Young's modulus
#: is 2e11 Pa); 1e308 gains are refused in every path (file, node, live set, event)
MAX_MAGNITUDE = 1e12


class ParameterError(UsageError, ValueError):
    """A parameter is unknown, missing, mistyped, wrongly sized, non-finite or out of range."""

    def __init__(self, key: str, problem: str):
        self.key = key
        self.problem = problem
        super().__init__(f"parameter '{key}': {problem}")

    def under(self, prefix: str) -> ParameterError:
        """The same error with ``prefix`` prepended to the key."""
        return ParameterError(f"{prefix}{self.key}" if prefix else self.key, self.problem)


class _Required:
    """Marker default of a field that every scenario must set (paper values live in YAML)."""

    def __repr__(self) -> str:
        return "required"


REQUIRED: Any = _Required()


def spec(default: Any, doc: str, *, unit: str = "", low: float | None = None,
         high: float | None = None, strict_low: bool = False, size: int | None = None,
         min_size: int = 0, choices: tuple[str, ...] | None = None,
         unique: bool = False, per: str | None = None, symbol: str = "") -> Any:
    """A schema field: default, description, unit and the checks applied to its value.

    ``default`` may be :data:`REQUIRED`: the value must then come from the params file (the
    values a paper specifies or the reconstruction proposes are never defaults in code).
    ``low``/``high`` bound every element (``strict_low`` makes ``low`` exclusive); ``size`` fixes
    the length of a tuple field, ``min_size`` bounds it from below (every list holds at most
    :data:`MAX_LIST` values); ``unique`` refuses repeated entries; ``choices`` restricts a str.
    ``per`` declares a tuple with one value per ``per`` ("joint", "coordinate", ...), whose
    count only the class that uses the schema knows: it checks them all with
    :func:`require_sizes`. ``symbol``: the paper's symbol for it and where it is defined
    ("k_v, seed 002"), for the table of symbols and keys (docs/parameters.md).
    """
    meta = dict(doc=doc, unit=unit, low=low, high=high, strict_low=strict_low, size=size,
                min_size=min_size, choices=choices, unique=unique, per=per, symbol=symbol)
    if isinstance(default, type) and dataclasses.is_dataclass(default):
        return dataclasses.field(default_factory=default, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


@dataclass(frozen=True)
class ParamInfo:
    """One declared parameter: dotted name, default value and human-readable description."""

    name: str
    default: Any
    description: str
    unit: str
    constraints: str = ""
    low: float | None = None     # the bounds every element is checked against
    high: float | None = None
    symbol: str = ""             # the paper's symbol, where the schema names it


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    """A schema's field types (resolved once per class: a sweep validates every variant)."""
    return typing.get_type_hints(cls)


def describe(schema: Any, prefix: str = "") -> list[ParamInfo]:
    """Every leaf parameter of a schema class (with its defaults) or of a validated instance
    (with its values), as dotted names: for ROS declarations and documentation tables."""
    out: list[ParamInfo] = []
    cls = schema if isinstance(schema, type) else type(schema)
    hints = _hints(cls)
    defaults = cls() if isinstance(schema, type) else schema
    for f in dataclasses.fields(cls):
        hint = hints[f.name]
        name = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(hint):
            out.extend(describe(getattr(defaults, f.name), name + "."))
            continue
        unit = f.metadata.get("unit", "")
        doc = f.metadata.get("doc", "")
        out.append(ParamInfo(name, getattr(defaults, f.name), f"{doc} [{unit}]" if unit else doc,
                             unit, _constraints(f.metadata), f.metadata.get("low"),
                             f.metadata.get("high"), f.metadata.get("symbol", "")))
    return out


def _constraints(meta: Mapping[str, Any]) -> str:
    parts = []
    if meta.get("low") is not None:
        parts.append(f"{'>' if meta.get('strict_low') else '>='} {meta['low']:g}")
    if meta.get("high") is not None:
        parts.append(f"<= {meta['high']:g}")
    if meta.get("size") is not None:
        parts.append(f"{meta['size']} values")
    elif meta.get("min_size"):
        parts.append(f">= {meta['min_size']} values")
    if meta.get("choices"):
        parts.append(" / ".join(meta["choices"]))
    return ", ".join(parts)


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check_bounds(key: str, x: float, meta: Mapping[str, Any], real: bool = True) -> None:
    if not math.isfinite(x):
        raise ParameterError(key, f"must be finite, got {x!r}")
    low, high = meta.get("low"), meta.get("high")
    if real and high is None and abs(x) > MAX_MAGNITUDE:
        raise ParameterError(key, f"{x!r} is beyond ±{MAX_MAGNITUDE:g}: no quantity of an "
                             f"arm, its model or its law is that large in SI units")
    if low is not None:
        if meta.get("strict_low") and not x > low:
            raise ParameterError(key, f"must be > {low}, got {x!r}")
        if not meta.get("strict_low") and not x >= low:
            raise ParameterError(key, f"must be >= {low}, got {x!r}")
    if high is not None and not x <= high:
        raise ParameterError(key, f"must be <= {high}, got {x!r}")


def _coerce(key: str, value: Any, hint: Any, meta: Mapping[str, Any]) -> Any:
    origin = typing.get_origin(hint)
    if hint is float:
        if not _is_number(value):
            raise ParameterError(key, f"expected a number, got {type(value).__name__} {value!r}")
        _check_bounds(key, float(value), meta)
        return float(value)
    if hint is int:
        if not isinstance(value, int) or isinstance(value, bool):
            raise ParameterError(key, f"expected an integer, got {type(value).__name__} {value!r}")
        _check_bounds(key, float(value), meta, real=False)
        return int(value)
    if hint is bool:
        if not isinstance(value, bool):
            raise ParameterError(key, f"expected true/false, got {value!r}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ParameterError(key, f"expected a string, got {type(value).__name__} {value!r}")
        choices = meta.get("choices")
        if choices and value not in choices:
            raise ParameterError(key, f"must be one of {list(choices)}, got {value!r}")
        return value
    if origin is tuple:
        (elem,) = {a for a in typing.get_args(hint) if a is not Ellipsis}
        if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
            raise ParameterError(key, f"expected a list, got {type(value).__name__} {value!r}")
        if len(value) > MAX_LIST:
            raise ParameterError(key, f"{len(value)} values; a parameter list holds at most "
                                 f"{MAX_LIST}")
        items = list(value)
        if elem is str:
            for i, item in enumerate(items):
                if isinstance(item, str) and not item.strip():
                    raise ParameterError(f"{key}[{i}]", f"empty or blank name {item!r}: every "
                                         f"entry must name something")
        size, min_size = meta.get("size"), meta.get("min_size", 0)
        if meta.get("unique") and len(set(items)) != len(items):
            repeated = sorted({v for v in items if items.count(v) > 1})
            raise ParameterError(key, f"repeats {repeated}: every entry must be unique")
        if size is not None and len(items) != size:
            raise ParameterError(key, f"expected {size} values, got {len(items)}")
        if len(items) < min_size:
            raise ParameterError(key, f"expected at least {min_size} values, got {len(items)}")
        out = []
        for i, item in enumerate(items):
            sub = dict(meta, size=None, min_size=0, unique=False)
            out.append(_coerce(f"{key}[{i}]", item, elem, sub))
        return tuple(out)
    raise TypeError(f"schema field {key} has unsupported type {hint!r}")


def build(cls: type, flat: Mapping[str, Any], prefix: str = "",
          used: set[str] | None = None) -> Any:
    """Validate the keys of ``flat`` under ``prefix`` into an instance of schema ``cls``.

    Missing keys take their defaults. Keys consumed are added to ``used`` so the caller can
    reject the rest with :func:`reject_unknown`. A key the schema renamed (its class's
    ``RENAMED``, old -> new) is refused naming the new one. Cross-field checks run as
    ``cls.check(self)``, which raises :class:`ParameterError` with a key relative to the
    schema.
    """
    used = set() if used is None else used
    for old, new in getattr(cls, "RENAMED", {}).items():
        if f"{prefix}{old}" in flat:
            raise ParameterError(f"{prefix}{old}", f"renamed: set {prefix}{new} instead (the "
                                 f"same value and unit; docs/parameters.md, symbols and keys)")
    hints = _hints(cls)
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        key = f"{prefix}{f.name}"
        hint = hints[f.name]
        if dataclasses.is_dataclass(hint):
            kwargs[f.name] = build(hint, flat, key + ".", used)
        elif key in flat:
            used.add(key)
            kwargs[f.name] = _coerce(key, flat[key], hint, f.metadata)
        elif f.default is REQUIRED:
            raise ParameterError(key, f"required ({f.metadata.get('doc', '')}) but not set")
    obj = cls(**kwargs)
    check = getattr(obj, "check", None)
    if check is not None:
        try:
            check()
        except ParameterError as err:
            raise err.under(prefix) from None
    return obj


def reject_unknown(flat: Mapping[str, Any], used: set[str], where: str,
                   ignore: tuple[str, ...] = ()) -> None:
    """Raise a :class:`ParameterError` for the first key of ``flat`` not in ``used``."""
    unknown = sorted(k for k in flat if k not in used and k not in ignore)
    if unknown:
        raise ParameterError(f"{where}.{unknown[0]}" if where else unknown[0],
                             "unknown parameter" + (
                                 f" (and {len(unknown) - 1} more)" if len(unknown) > 1 else ""))


@contextlib.contextmanager
def numerically_sound(section: str, *also: type[Exception]):
    """Building a model, law or reference from validated values: an overflow or a singular
    matrix on the way (values finite but absurd, 1e308 masses) is a ParameterError naming the
    section, not a traceback."""
    try:
        yield
    except ParameterError:
        raise                          # (already names its key)
    except (ArithmeticError, ValueError, np.linalg.LinAlgError, *also) as err:
        # (a ValueError of a block: e.g. a width that underflows to 0 from a 5e-324)
        raise ParameterError(section, f"these values cannot be used ({type(err).__name__}: "
                             f"{err}); check their magnitudes") from None


def require_size(key: str, values: tuple, n: int, what: str) -> None:
    """Raise a :class:`ParameterError` unless ``values`` has ``n`` entries (one per ``what``)."""
    if len(values) != n:
        raise ParameterError(key, f"expected {n} values (one per {what}), got {len(values)}")


def require_sizes(params: Any, counts: Mapping[str, int], section: str) -> None:
    """Every field of ``params`` declared ``per=`` one of ``counts`` has that many values, else a
    :class:`ParameterError` naming ``<section>.<field>``."""
    for f in dataclasses.fields(params):
        per = f.metadata.get("per")
        if per is not None and per in counts:
            require_size(f"{section}.{f.name}", getattr(params, f.name), counts[per], per)


def check_rule_table(key: str, rules: tuple[int, ...], entries: int, per: str,
                     outputs: int, output_name: str) -> None:
    """A fuzzy rule table: ``entries`` entries (one per ``per``), each indexing one of
    ``outputs`` output sets called ``output_name``; raise naming ``key`` otherwise."""
    if len(rules) != entries:
        raise ParameterError(key, f"needs {entries} entries (one per {per}), got {len(rules)}")
    if max(rules) >= outputs:
        raise ParameterError(key, f"entries index {output_name} (0..{outputs - 1}), got "
                             f"{max(rules)}")
