"""Runs of a sweep into table rows: one row per run, with its index, sampled values, every
metric of its ``metrics.json`` (flattened) and its error (None for a complete run)."""
from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from plant_sim.simulator import CommandError, PlantDiverged
from robotctl_ros.analysis.claims import flatten
from robotctl_ros.analysis.metrics import compute_metrics
from robotctl_ros.control.base import ControlLawError
from robotctl_ros.params import ParameterError
from robotctl_ros.runner import RunTimeout
from robotctl_ros.sweep.plan import Plan

#: what ends one run without ending the sweep (the row holds the message)
RUN_FAILURES = (ControlLawError, PlantDiverged, CommandError, ParameterError, RunTimeout,
                ArithmeticError, ValueError)


@dataclass(frozen=True)
class Job:
    """Everything a worker needs for its chunks (plain data: it travels to Dask workers)."""

    plan: Plan
    duration_s: float | None
    run_timeout_s: float | None = None
    threads: bool = True        # the compiled batch on numba's threads (False on Dask)

    @property
    def samples(self) -> int:
        return self.plan.scenario.samples(self.duration_s)


def _row(plan: Plan, run: int, metrics: dict[str, Any] | None,
         error: str | None) -> dict[str, Any]:
    row: dict[str, Any] = {"run": run, "seed": plan.seed, **plan.sampled(run),
                           "error": error}
    if metrics is not None:
        row.update(flatten(metrics))
    return row


def _metrics(plan: Plan, rec) -> dict[str, Any]:
    run = plan.scenario.run
    return compute_metrics(rec, run.reach_band, run.window_start_s)


def run_chunk(job: Job, runs: Sequence[int]) -> list[dict[str, Any]]:
    """The rows of these runs: on the compiled batch where the scenario has one, else one
    per-sample run after the other (each bounded by ``job.run_timeout_s`` of wall time)."""
    from robotctl_ros.compiled import CompiledLoop, unsupported
    plan, n = job.plan, job.samples
    scenarios = {r: plan.scenario_of(r) for r in runs}
    parts = plan.scenario.build()
    if unsupported(plan.scenario, parts) is None:
        loop = CompiledLoop(plan.scenario, parts)
        rec, done, status = loop.run_batch(n, [loop.pack(n, scenarios[r]) for r in runs],
                                           threads=job.threads)
        rows = []
        for i, r in enumerate(runs):
            err = loop.error(rec[i], int(done[i]), int(status[i]))
            rows.append(_row(plan, r, None if err else _metrics(plan, loop.record(rec[i])),
                             None if err is None else f"{type(err).__name__}: {err}"))
        return rows
    return [_per_sample(job, r, scenarios[r]) for r in runs]


def _per_sample(job: Job, run: int, scenario) -> dict[str, Any]:
    from robotctl_ros.runner import simulate
    start, limit = time.monotonic(), job.run_timeout_s

    def watchdog(done: int, total: int) -> None:
        if limit is not None and time.monotonic() - start > limit:
            raise RunTimeout(f"run {run} exceeded {limit:g} s of wall time at sample "
                             f"{done}/{total}")
    try:
        rec = simulate(scenario, job.duration_s, progress=watchdog)
    except RUN_FAILURES as err:
        return _row(job.plan, run, None, f"{type(err).__name__}: {err}")
    return _row(job.plan, run, _metrics(job.plan, rec), None)
