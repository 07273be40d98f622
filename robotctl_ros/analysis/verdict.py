"""Whether a recorded run held (pure: from its metrics). A run that ran to its end can still have
failed as a control run: the controller stopped itself at a soft limit or its law refused
samples, the plant's watchdog applied the safe command, the loop stopped on overload, or the
record covers less than the duration asked for. Each is one line naming what stopped, where
and when; ``robotctl run`` and ``simulate`` exit non-zero with the first, and ``run.json`` and
the report's first line carry them (:mod:`robotctl_ros.rundir`)."""
from __future__ import annotations

from typing import Any

#: the share of the asked-for duration a record may miss (the last sample's period)
COVERAGE_SLACK_S = 1e-9
#: the share of the plant's states a controller must answer for a realtime run to hold (the
#: rest the plant bridges with the command it holds: a few are a loaded host, more a loop
#: that does not keep up)
ANSWERED_SHARE = 0.95


def problems(metrics: dict[str, Any], requested_s: float) -> list[str]:
    """What made the run fail, most telling first (the controller's own stop before the
    watchdog it caused); empty for a run that held."""
    loops = metrics.get("loops") or {}
    ranked = sorted((line for name, loop in loops.items() for line in _loop_problems(name, loop)),
                    key=lambda ranked_line: ranked_line[0])
    out = [line for _, line in ranked] + _answered(loops)
    covered = metrics.get("span_s", metrics.get("duration_s", 0.0))
    period = metrics.get("dt_s", 0.0)
    if covered + period + COVERAGE_SLACK_S < requested_s:
        out.append(f"the record covers {covered:.3f} s of the {requested_s:g} s asked for "
                   f"({metrics.get('samples', 0)} samples)")
    return out


def _answered(loops: dict[str, dict[str, Any]]) -> list[str]:
    """A controller that answered too few of the plant's states (realtime: each one it did
    not answer the plant held the last command over)."""
    plant = next((v for k, v in loops.items() if k.startswith("plant_sim")), None)
    ctl = next((v for k, v in loops.items() if k.startswith("controller")), None)
    if not plant or not ctl or not plant.get("samples"):
        return []
    share = (ctl.get("samples") or 0) / plant["samples"]
    if share >= ANSWERED_SHARE:
        return []
    return [f"the controller answered {ctl.get('samples', 0):.0f} of the plant's "
            f"{plant['samples']:.0f} states ({share:.1%} < {ANSWERED_SHARE:.0%}): it did not "
            f"keep up with the plant's rate"]


def _loop_problems(name: str, loop: dict[str, Any]) -> list[tuple[int, str]]:
    """A node's final statistics (its /diagnostics status): its stops and refusals, each
    ranked (0: a cause, a law's or the controller's own stop; 1: a loop that stopped; 2: the
    plant's watchdog, which a controller's stop causes)."""
    node = name.split(":")[0]
    out = []
    stop = loop.get("limit_stop")
    if stop not in (None, "none"):
        out.append((0, f"{node} stopped itself at a soft limit: {stop}"))
    refused = loop.get("law_refused") or 0
    if refused:
        out.append((0, f"{node}: its law refused {refused} samples (the last: "
                       f"{loop.get('last_law_refusal', '?')})"))
    failure = loop.get("failure")
    if failure not in (None, "none"):
        out.append((1, f"{node}: {failure}"))
    trips = loop.get("watchdog_trips") or 0
    if trips:
        out.append((2, f"{node}: the watchdog applied the safe command {trips} time"
                           f"{'s' if trips > 1 else ''} (no valid command for command_timeout_s; "
                       f"first at t = {loop.get('watchdog_first_s', '?')} s)"))
    return out
