"""The papers' claims as bounds on a run's metrics, per scenario of ``config/`` (the levels the
claim tests assert; ``test/test_*_claims.py`` gives each one's source and tolerance). A study
(``robotctl sweep``) reports the share of its runs in which each claim holds.

A claim reads one flat metric key (:func:`flatten` of ``metrics.json``: ``per_joint.
reach_time_s[0]``, ``signals.s.joint1.max_abs_window``); ``[*]`` means every element. A metric
that is None (a reach time never reached) fails the claim.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Claim:
    name: str
    metric: str
    low: float | None = None
    high: float | None = None

    def values(self, row: dict[str, Any]) -> list[Any]:
        if "*" not in self.metric:
            return [row.get(self.metric)]
        pattern = re.compile(re.escape(self.metric).replace(r"\[\*\]", r"\[\d+\]")
                             .replace(r"\*", r"[^.]+") + "$")
        return [v for k, v in row.items() if pattern.match(k)]

    def holds(self, row: dict[str, Any]) -> bool:
        values = self.values(row)
        return bool(values) and all(
            isinstance(v, (int, float)) and math.isfinite(v)
            and (self.low is None or v >= self.low) and (self.high is None or v <= self.high)
            for v in values)

    def describe(self) -> str:
        lo = "" if self.low is None else f"{self.low:g} ≤ "
        hi = "" if self.high is None else f" ≤ {self.high:g}"
        return f"{lo}{self.metric}{hi}"


_SCARA = tuple(
    [Claim(f"A-C1 reach time {j}", f"per_joint.reach_time_s[{i}]", lo, hi)
     for i, (j, lo, hi) in enumerate((("joint1", 1.5, 2.5), ("joint2", 1.0, 2.0),
                                      ("joint3", 0.3, 0.8)))]
    + [Claim("A-C2 TV(u)/s ≤ 100 (window)", "window.total_variation_per_s[*]", None, 100.0),
       Claim("A-C3 max abs(s) ≤ 0.1 (window)", "signals.s.*.max_abs_window", None, 0.1),
       Claim("A-C4 max abs(e) ≤ 0.02 (window)", "window.max_abs_error[*]", None, 0.02)])

_FLEXIBLE_BLF = (
    Claim("C12 abs(z1) < kb (hub 0.25 rad)", "signals.z1.hub.max_abs", None, 0.25),
    Claim("C12 abs(z1) < kb (mode 1: 0.05)", "signals.z1.mode1.max_abs", None, 0.05),
    Claim("C7 max abs(e_hub) < 0.0045 rad (window)", "window.max_abs_error[0]", None, 0.0045),
)

_PUMA = (Claim("C2 abs(u) < 60 V", "control.max_abs[*]", None, 60.0),)

CLAIMS: dict[str, tuple[Claim, ...]] = {
    "scara_rbfnn_fsmc": _SCARA,
    "flexible_absmc_blf": _FLEXIBLE_BLF,
    "flexible_absmc_blf_observer": _FLEXIBLE_BLF,
    "puma_fs_impedance": _PUMA,
    "puma_voltage_impedance": _PUMA,
}


def flatten(metrics: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """``metrics.json`` as one level: nested keys joined by '.', list entries as ``[i]``."""
    out: dict[str, Any] = {}
    for key, value in metrics.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, name + "."))
        elif isinstance(value, list) and key not in ("joints", "commands"):
            for i, v in enumerate(value):
                out[f"{name}[{i}]"] = v
        elif not isinstance(value, list):
            out[name] = value
    return out
