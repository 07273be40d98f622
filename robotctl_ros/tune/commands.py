"""``robotctl tune SCENARIO --vary KEY=LOW:HIGH ... --objective EXPR``: the study, the tuned
scenario (``tuned.yaml``, runs as is), the shipped values against the tuned ones on variants
the optimiser never saw, and the report (docs/tuning.md)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from robotctl_ros.scenario import CONTROLLER_NODE, Scenario, validate
from robotctl_ros.tune.objective import check_statistic, parse_objective
from robotctl_ros.tune.space import TuneError, parse_variables, values_of
from robotctl_ros.tune.study import Setup, evaluate, open_study, run_study, score

#: the held-out variants are drawn with the study's seed plus this
HELD_OUT_SEED = 1_000_003


@dataclass(frozen=True)
class Tuned:
    """What a study found: the chosen trial's values, and the shipped and tuned objective
    values on the held-out variants (None: a candidate that failed there)."""

    values: dict[str, Any]
    shipped: list[float] | None
    tuned: list[float] | None
    trials: int
    failed: int


def setup_of(scenario: Scenario, vary: list[str], objectives: list[str], robust_vary,
             variants: int, statistic: str, duration_s: float | None,
             max_limited_share: float, seed: int) -> Setup:
    """The study's settings, every input checked (a one-line TuneError naming it)."""
    if not vary:
        raise TuneError("--vary: give at least one KEY=LOW:HIGH")
    if not objectives or len(objectives) > 2:
        raise TuneError(f"--objective: one or two, got {len(objectives)}")
    if not 0.0 <= max_limited_share <= 1.0:
        raise TuneError(f"--max-limited-share {max_limited_share}: a share in [0, 1]")
    if variants < 1:
        raise TuneError(f"--variants {variants}: at least 1")
    variables = parse_variables(vary, scenario)
    rows = evaluate(Setup(scenario, variables, [], [], 1, "worst", duration_s, 1.0, seed),
                    [{}])[0]
    if rows[0]["error"] is not None:
        raise TuneError(f"{scenario.path}: the scenario's own run fails ({rows[0]['error']})")
    parsed = [parse_objective(o, rows[0]) for o in objectives]
    return Setup(scenario, variables, parsed, list(robust_vary), variants,
                 check_statistic(statistic), duration_s, max_limited_share, seed)


def chosen(study, setup: Setup) -> dict[str, Any]:
    """The best trial's controller values (two objectives: the Pareto front's member with the
    smallest sum of objectives each scaled by the front's range)."""
    if len(setup.objectives) == 1:
        try:
            trial = study.best_trial
        except ValueError:
            raise TuneError("every candidate failed: widen the ranges or the constraints "
                            "(the failures: tune.md)") from None
    else:
        front = study.best_trials
        if not front:
            raise TuneError("every candidate failed: widen the ranges or the constraints")
        v = np.array([t.values for t in front])
        span = np.maximum(v.max(axis=0) - v.min(axis=0), 1e-300)
        trial = front[int(np.argmin(((v - v.min(axis=0)) / span).sum(axis=1)))]
    return values_of(setup.variables, trial.params, setup.scenario)


def tune(setup: Setup, out: Path, trials: int, batch: int, sampler: str = "tpe",
         scheduler=None, held_out: int = 16, progress=None) -> Tuned:
    """Run (or resume) the study in ``out``; write ``tuned.yaml`` and the report."""
    from robotctl_ros.tune.report import write_report
    held = open_study(setup, out, sampler)
    run_study(setup, held, trials, batch, scheduler, progress)
    study = held.live
    values = chosen(study, setup)
    nodes = {n: dict(flat) for n, flat in setup.scenario.nodes.items()}
    nodes[CONTROLLER_NODE].update(values)
    validate(out / "tuned.yaml", nodes).write_params_file(out / "tuned.yaml")
    check = Setup(**{**vars(setup), "variants": max(held_out, 1)})
    rows = evaluate(check, [{}, values], scheduler, seed=setup.seed + HELD_OUT_SEED)
    shipped, tuned = (score(check, r)[0] for r in rows)
    failed = sum(t.state.name == "FAIL" for t in study.trials)
    result = Tuned(values, shipped, tuned, len(study.trials), failed)
    write_report(out, setup, study, result, held_out)
    return result


def improvement(result: Tuned) -> float:
    """Shipped over tuned on the first objective (held out): > 1 where the tuned is better."""
    if result.tuned is None:
        return 0.0
    if result.shipped is None:
        return math.inf
    return result.shipped[0] / max(result.tuned[0], 1e-300)
