"""What ``robotctl tune`` minimises and what a candidate must keep: objectives as weighted sums
of the metrics every run computes (``metrics.json``'s keys, flattened: ``window.rms_error``,
``control.total_variation[2]``; a family without its index combines its entries by ``:max``
(the default), ``:sum`` or ``:mean``), and the constraints on a run (the share of samples whose
command the limits changed; a run that diverged, stopped at a soft limit or was refused by its
law is a failure)."""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

from robotctl_ros.tune.space import TuneError

_TERM = re.compile(r"^(?:(?P<w>[0-9.eE+-]+)\*)?(?P<metric>[A-Za-z_][\w.]*(?:\[\d+\])?)"
                   r"(?::(?P<agg>max|sum|mean))?$")
_AGG = {"max": max, "sum": sum, "mean": lambda v: sum(v) / len(v)}


@dataclass(frozen=True)
class Term:
    weight: float
    metric: str
    combine: str

    def value(self, row: dict[str, Any]) -> float:
        if self.metric in row:
            values = [row[self.metric]]
        else:
            values = [v for k, v in row.items() if k.startswith(self.metric + "[")]
        values = [float("inf") if v is None else float(v) for v in values]
        return self.weight * _AGG[self.combine](values)


@dataclass(frozen=True)
class Objective:
    """Σ w_i · metric_i (each combined over its joints)."""

    text: str
    terms: tuple[Term, ...]

    def value(self, row: dict[str, Any]) -> float:
        v = sum(t.value(row) for t in self.terms)
        return v if math.isfinite(v) else float("inf")


def parse_objective(text: str, example: dict[str, Any]) -> Objective:
    """``[w*]METRIC[:max|sum|mean] + ...``, each METRIC checked against ``example`` (a row of
    the scenario's own run)."""
    terms = []
    for part in text.replace(" ", "").split("+"):
        m = _TERM.match(part)
        if m is None:
            raise TuneError(f"--objective {text!r}: {part!r} is not [w*]METRIC[:max|sum|mean]")
        metric = m["metric"]
        family = [k for k in example if k.startswith(metric + "[")]
        if metric not in example and not family:
            known = sorted({k.split("[")[0] for k in example if isinstance(example[k],
                                                                           (int, float))})
            raise TuneError(f"--objective {text!r}: no metric '{metric}' (e.g. "
                            f"{', '.join(k for k in known if '.' in k)[:400]})")
        given = [example[k] for k in ([metric] if metric in example else family)]
        if any(v is None for v in given):
            raise TuneError(f"--objective {text!r}: '{metric}' is empty in the scenario's own "
                            f"run (a window that starts after the run ends? robotctl."
                            f"window_start_s, --duration)")
        weight = float(m["w"]) if m["w"] else 1.0
        if not (math.isfinite(weight) and weight > 0):
            raise TuneError(f"--objective {text!r}: the weight {m['w']} must be > 0")
        terms.append(Term(weight, metric, m["agg"] or "max"))
    return Objective(text, tuple(terms))


def robust(values: list[float], statistic: str) -> float:
    """Over a candidate's variants: ``worst`` (the largest) or ``qNN`` (that quantile)."""
    if not values:
        return float("inf")
    ordered = sorted(values)
    if statistic == "worst":
        return ordered[-1]
    q = int(statistic[1:]) / 100.0
    return ordered[min(len(ordered) - 1, math.ceil(q * len(ordered)) - 1)]


def check_statistic(statistic: str) -> str:
    if statistic == "worst" or (re.fullmatch(r"q\d{1,2}", statistic) and
                                0 < int(statistic[1:]) < 100):
        return statistic
    raise TuneError(f"--robust-stat {statistic!r}: worst or qNN (a quantile, e.g. q90)")
