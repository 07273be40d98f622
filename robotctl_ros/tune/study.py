"""``robotctl tune``'s study: optuna asks candidates in batches, each candidate's runs (the
scenario with its values, over the variants of the plant drawn as ``robotctl sweep`` draws
them) run on the compiled batch here, or as Dask tasks on a sweep's scheduler, and their
metrics make its objective values (robust: the worst variant, or a quantile) and its
constraints; the study lives in SQLite in the output directory, so a stopped study resumes and
optuna-dashboard opens it."""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from robotctl_ros.scenario import CONTROLLER_NODE, Scenario, with_overrides
from robotctl_ros.sweep.execute import Job, run_chunk
from robotctl_ros.sweep.plan import Plan, Vary
from robotctl_ros.tune.objective import Objective, robust
from robotctl_ros.tune.space import TuneError, Variable, values_of

STUDY = "tune"
LIMITED_SHARE = "signals.limited.share"


@dataclass(frozen=True)
class Setup:
    """One study's settings (``tune.json``: a resumed study must have the same)."""

    scenario: Scenario
    variables: list[Variable]
    objectives: list[Objective]
    varies: list[Vary]
    variants: int               # runs per candidate (1: the scenario's own plant)
    statistic: str              # worst | qNN
    duration_s: float | None
    max_limited_share: float
    seed: int

    def spec(self) -> dict[str, Any]:
        return {"scenario": str(self.scenario.path),
                "variables": [[v.name, v.low, v.high, v.log] for v in self.variables],
                "objectives": [o.text for o in self.objectives],
                "vary": [[v.key, v.index, v.kind, list(v.args)] for v in self.varies],
                "variants": self.variants, "statistic": self.statistic,
                "duration_s": self.duration_s, "max_limited_share": self.max_limited_share,
                "seed": self.seed}

    def plan(self, values: dict[str, Any], seed: int | None = None) -> Plan:
        """The runs of a candidate (``values``: controller keys) over the variants."""
        candidate = with_overrides(self.scenario, CONTROLLER_NODE, values) if values \
            else self.scenario
        return Plan(candidate, self.varies, n=self.variants if self.varies else 1,
                    seed=self.seed if seed is None else seed)


def score(setup: Setup, rows: list[dict[str, Any]]) -> tuple[list[float] | None, str]:
    """(objective values, "") of a candidate's runs, or (None, why it fails)."""
    for row in rows:
        if row["error"] is not None:
            return None, f"run {row['run']}: {row['error']}"
        share = row.get(LIMITED_SHARE, 0.0) or 0.0
        if share > setup.max_limited_share:
            return None, (f"run {row['run']}: the limits changed the command in {share:.1%} "
                          f"of the samples (--max-limited-share {setup.max_limited_share:g})")
    return [robust([o.value(r) for r in rows], setup.statistic) for o in setup.objectives], ""


def evaluate(setup: Setup, candidates: list[dict[str, Any]], scheduler=None,
             seed: int | None = None) -> list[list[dict[str, Any]]]:
    """Each candidate's rows (``candidates``: controller values), locally (each candidate's
    variants one compiled batch on every core) or on ``scheduler`` (a task per candidate)."""
    jobs = [Job(setup.plan(c, seed), setup.duration_s) for c in candidates]
    if scheduler is None:
        return [run_chunk(job, list(range(job.plan.runs))) for job in jobs]
    from distributed import Client
    client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
    try:
        futures = [client.submit(run_chunk, Job(j.plan, j.duration_s, threads=False),
                                 list(range(j.plan.runs)), pure=False) for j in jobs]
        return client.gather(futures)
    finally:
        if client is not scheduler:
            client.close()


class Study:
    """The live study (optuna's in memory: asking reads every trial, which SQLite makes a
    fifth of a study's time) and its record in ``study.db`` (SQLite: what a resumed study
    starts from, what optuna-dashboard opens), written after every batch."""

    def __init__(self, setup: Setup, out: Path, sampler: str):
        import optuna
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        many = len(setup.objectives) > 1
        if sampler == "cmaes" and many:
            raise TuneError("--sampler cmaes: one objective only (two: tpe or nsga2)")
        make = {"tpe": lambda: optuna.samplers.TPESampler(seed=setup.seed, multivariate=True),
                "cmaes": lambda: optuna.samplers.CmaEsSampler(seed=setup.seed),
                "nsga2": lambda: optuna.samplers.NSGAIISampler(seed=setup.seed)}
        directions = ["minimize"] * len(setup.objectives)
        self.record = optuna.create_study(storage=_storage(out / "study.db"),
                                          study_name=STUDY, directions=directions,
                                          load_if_exists=True)
        self.live = optuna.create_study(directions=directions, sampler=make[sampler]())
        self.live.add_trials([t for t in self.record.trials if t.state.is_finished()])
        self.saved = len(self.live.trials)

    def save(self) -> None:
        """The trials finished since the last save, into study.db."""
        new = [t for t in self.live.trials[self.saved:] if t.state.is_finished()]
        self.record.add_trials(new)
        self.saved = len(self.live.trials)


def open_study(setup: Setup, out: Path, sampler: str) -> Study:
    """The study of ``out`` (created, or resumed when its settings are the same)."""
    out.mkdir(parents=True, exist_ok=True)
    spec_path = out / "tune.json"
    spec = setup.spec()
    if spec_path.exists() and json.loads(spec_path.read_text()) != spec:
        raise TuneError(f"--out {out}: holds a study of other settings (tune.json): give "
                        f"another --out, or the same settings to resume it")
    spec_path.write_text(json.dumps(spec, indent=2) + "\n")
    return Study(setup, out, sampler)


def _storage(path: Path):
    """The study's SQLite storage, its commits not waiting for the disk (``synchronous =
    NORMAL`` in WAL mode: a crash loses at most the last trials, never the file; measured,
    optuna's per-parameter commits were a fifth of a study's time otherwise)."""
    import optuna
    from sqlalchemy import event
    storage = optuna.storages.RDBStorage(f"sqlite:///{path}")

    def pragmas(connection, _record):
        cursor = connection.cursor()
        cursor.execute("PRAGMA journal_mode=WAL")
        cursor.execute("PRAGMA synchronous=NORMAL")
        cursor.close()
    event.listen(storage.engine, "connect", pragmas)
    storage.engine.dispose()          # (connections made from now on take them)
    return storage


def run_study(setup: Setup, held: Study, trials: int, batch: int, scheduler=None,
              progress=None) -> None:
    """Ask, evaluate and tell in batches until the study holds ``trials`` finished ones,
    each batch saved."""
    import optuna
    from optuna.distributions import FloatDistribution
    space = {v.name: FloatDistribution(v.low, v.high, log=v.log) for v in setup.variables}
    study = held.live
    done = len([t for t in study.trials if t.state.is_finished()])
    while done < trials:
        asked = [study.ask(space) for _ in range(min(batch, trials - done))]
        values = [values_of(setup.variables, t.params, setup.scenario) for t in asked]
        for trial, rows in zip(asked, evaluate(setup, values, scheduler), strict=True):
            scores, why = score(setup, rows)
            if scores is None:
                trial.set_user_attr("failure", why)
                study.tell(trial, state=optuna.trial.TrialState.FAIL)
            else:
                study.tell(trial, scores)
        done += len(asked)
        held.save()
        if progress is not None:
            progress(done, trials, study)
