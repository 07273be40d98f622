"""Parameters that change while a loop runs (pure: no ROS): which may, how a change is validated
(the node's own parser, the same schema and checks as at start), and scheduled changes.

A change takes effect at a sample boundary: everything of sample k (its measurements, the law's
step) uses the new values from the sample it is applied at on; the plant's state, the law's
state and the observer's estimate carry over. Values that reshape a state, kinds, joint names
and the node settings (periods, QoS, modes) stay fixed.

Scheduled changes (``events.<name>.t_s`` and ``events.<name>.set.<key>`` in a node's section;
in a scenario ``robotctl.events.<name>.{t_s, node, set.<key>}``) apply at the sample
k = t_s / period_s of the run, so a step in the true plant (a payload picked up at 5 s), a
friction change or a gain step is the same offline, in lockstep and in realtime.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from robotctl_ros.params import ParameterError

#: per node, the dotted prefixes whose values may change while it runs
LIVE: dict[str, tuple[str, ...]] = {
    "controller": ("law.", "reference.", "limits."),
    "plant_sim": ("plant.",),
    "observer": ("model.", "K01", "K02"),
}
#: keys under a live prefix that stay fixed: they select code or name the joints
FIXED = frozenset({"law.kind", "reference.kind", "plant.kind", "plant.joint_names",
                   "reference.coordinates", "reference.send_at_s", "reference.send_files"})
EVENTS = "events."


def is_live(node: str, key: str) -> bool:
    """Whether ``key`` of ``node`` (its role: controller, plant_sim, observer) may change while
    the node runs."""
    return key not in FIXED and any(key == p or key.startswith(p) for p in LIVE.get(node, ()))


def check_live(node: str, keys) -> None:
    """A ParameterError naming the first key that cannot change while ``node`` runs."""
    for key in keys:
        if not is_live(node, key):
            raise ParameterError(key, "cannot change while the node runs (it fixes the "
                                 "node's structure: kinds, joint names, sizes, periods, QoS)")


@dataclass(frozen=True)
class ScheduledChange:
    """Values of one node set at a time of the run."""

    name: str
    t_s: float
    values: dict[str, Any] = field(default_factory=dict)

    def sample(self, period_s: float) -> int:
        """The sample it takes effect at (a whole number of periods, else a ParameterError)."""
        return sample_at(self.t_s, period_s, f"{EVENTS}{self.name}.t_s")


def sample_at(t_s: float, period_s: float, key: str) -> int:
    """The sample of time ``t_s`` [s]: a whole number of periods, else a ParameterError on
    ``key``."""
    k = round(t_s / period_s)
    if abs(k * period_s - t_s) > 1e-9 * max(1.0, t_s):
        raise ParameterError(key, f"{t_s} s is not a sample time of period {period_s} s (e.g. "
                             f"{k * period_s:.9g} s)")
    return k


def split_schedule(flat: Mapping[str, Any], node: str
                   ) -> tuple[dict[str, Any], list[ScheduledChange]]:
    """(the node's flat parameters without its ``events.*`` keys, its scheduled changes in
    time order); a malformed event or a change of a fixed key is a ParameterError naming the
    event's key."""
    rest = {k: v for k, v in flat.items() if not k.startswith(EVENTS)}
    by_name: dict[str, dict[str, Any]] = {}
    for key, value in flat.items():
        if not key.startswith(EVENTS):
            continue
        name, _, leaf = key[len(EVENTS):].partition(".")
        if not name or not leaf:
            raise ParameterError(key, "expected events.<name>.t_s or events.<name>.set.<key>")
        by_name.setdefault(name, {})[leaf] = value
    events = []
    for name, entry in by_name.items():
        where = f"{EVENTS}{name}"
        t = entry.pop("t_s", None)
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not 0.0 <= t < 1e9:
            raise ParameterError(f"{where}.t_s", f"required: the time it applies at, >= 0 s "
                                 f"(got {t!r})")
        values = {k.removeprefix("set."): v for k, v in entry.items() if k.startswith("set.")}
        other = sorted(k for k in entry if not k.startswith("set."))
        if other:
            raise ParameterError(f"{where}.{other[0]}", "unknown (an event has t_s and set.*)")
        if not values:
            raise ParameterError(f"{where}.set", "no value to set")
        try:
            check_live(node, values)
        except ParameterError as err:
            raise err.under(f"{where}.set.") from None
        events.append(ScheduledChange(name, float(t), values))
    return rest, sorted(events, key=lambda e: (e.t_s, e.name))


def schedule_flat(events: list[ScheduledChange]) -> dict[str, Any]:
    """The ``events.*`` keys of a node's section for these changes (what a params file holds)."""
    out: dict[str, Any] = {}
    for e in events:
        out[f"{EVENTS}{e.name}.t_s"] = e.t_s
        out.update({f"{EVENTS}{e.name}.set.{k}": v for k, v in e.values.items()})
    return out


class Schedule:
    """A node's scheduled changes, consumed in order as its samples go by."""

    def __init__(self, events: list[ScheduledChange], period_s: float):
        self.pending = [(e.sample(period_s), e) for e in events]

    def due(self, k: int) -> list[ScheduledChange]:
        """The changes that take effect by sample k (each returned once)."""
        out = []
        while self.pending and self.pending[0][0] <= k:
            out.append(self.pending.pop(0)[1])
        return out


def prepared_events(scenario, prepare, period_s: float) -> list[tuple[int, dict, Any]]:
    """The scenario's scheduled changes as (sample, values, ``prepare(scenario with the
    changes up to this one)``), in order: each prepared ahead of the run, swapped in at its
    sample (the in-process loop's, where no node applies its own)."""
    out, applied = [], []
    for node, change in scenario.events:
        applied.append((node, change))
        out.append((change.sample(period_s), change.values, prepare(scenario.changed(applied))))
    return out
