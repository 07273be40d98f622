"""What ``robotctl tune`` varies: controller keys, each over a range (log scale where asked),
shared by every joint or one per joint, validated against the scenario (a key the controller
has, that may change while it runs, a non-empty range)."""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

from robotctl_ros.errors import UsageError
from robotctl_ros.retune import is_live
from robotctl_ros.scenario import CONTROLLER_NODE, Scenario

_SPEC = re.compile(r"^(?P<key>[A-Za-z_][\w.]*?)(?:\[(?P<index>\d+|\*)\])?="
                   r"(?P<low>[^:]+):(?P<high>[^:]+)(?::(?P<scale>log))?$")


class TuneError(UsageError, ValueError):
    """A variable, objective or constraint ``robotctl tune`` cannot take."""


@dataclass(frozen=True)
class Variable:
    """One tuned number: ``key`` of the controller (``index``: one entry of a per-joint
    tuple; None: the value itself, or every entry of a tuple alike), in [low, high]."""

    key: str
    index: int | None
    low: float
    high: float
    log: bool

    @property
    def name(self) -> str:
        return self.key if self.index is None else f"{self.key}[{self.index}]"


def parse_variables(specs: list[str], scenario: Scenario) -> list[Variable]:
    """``KEY=LOW:HIGH[:log]`` (``KEY[i]``: joint i alone, ``KEY[*]``: one variable per
    joint) of the scenario's controller."""
    flat = scenario.nodes[CONTROLLER_NODE]
    out: list[Variable] = []
    for spec in specs:
        m = _SPEC.match(spec.replace(" ", ""))
        if m is None:
            raise TuneError(f"--vary {spec!r}: expected KEY=LOW:HIGH[:log], e.g. "
                            f"law.kp=10:500:log or law.kd[2]=1:50")
        key, index = m["key"], m["index"]
        if key not in flat:
            raise TuneError(f"--vary {spec!r}: the controller has no '{key}' (its keys: "
                            f"{', '.join(k for k in flat if k.startswith('law.'))})")
        if not is_live(CONTROLLER_NODE, key):
            raise TuneError(f"--vary {spec!r}: '{key}' cannot change while the controller "
                            f"runs (a kind, joint names, sizes): it cannot be tuned")
        low, high = _number(m["low"], spec), _number(m["high"], spec)
        if not low < high:
            raise TuneError(f"--vary {spec!r}: empty range [{low:g}, {high:g}]")
        if m["scale"] and low <= 0:
            raise TuneError(f"--vary {spec!r}: a log scale needs LOW > 0")
        value = flat[key]
        count = len(value) if isinstance(value, (list, tuple)) else None
        if index is not None and count is None:
            raise TuneError(f"--vary {spec!r}: '{key}' is one number, not one per joint")
        if index not in (None, "*") and int(index) >= count:
            raise TuneError(f"--vary {spec!r}: '{key}' has {count} entries")
        indices = range(count) if index == "*" else [None if index is None else int(index)]
        out += [Variable(key, i, low, high, bool(m["scale"])) for i in indices]
    names = [v.name for v in out]
    if len(set(names)) != len(names):
        raise TuneError(f"--vary: {sorted({n for n in names if names.count(n) > 1})} given "
                        f"twice")
    return out


def _number(text: str, spec: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise TuneError(f"--vary {spec!r}: {text!r} is not a number") from None
    if value != value or abs(value) == float("inf"):
        raise TuneError(f"--vary {spec!r}: {text!r} is not finite")
    return value


def values_of(variables: list[Variable], chosen: dict[str, float],
              scenario: Scenario) -> dict[str, Any]:
    """The controller's values for the chosen numbers (a tuple key rebuilt whole)."""
    flat = scenario.nodes[CONTROLLER_NODE]
    out: dict[str, Any] = {}
    for v in variables:
        x = float(chosen[v.name])
        current = out.get(v.key, flat[v.key])
        if isinstance(current, (list, tuple)):
            entries = list(current)
            for i in range(len(entries)) if v.index is None else [v.index]:
                entries[i] = x
            out[v.key] = entries
        else:
            out[v.key] = x
    return out
