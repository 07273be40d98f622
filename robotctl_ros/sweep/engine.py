"""Runs a sweep's chunks locally (default) or on a Dask cluster, streaming each finished chunk
to its Parquet part, and combines the parts into the table.

Locally, a scenario with a compiled loop runs its chunks one after the other in this process,
each chunk one compiled call on all cores; other scenarios run one chunk per worker process.
With ``scheduler`` (``tcp://HOST:8786``, or a ``distributed.Client``/cluster object in tests),
every chunk is a Dask task: the compiled batch then runs serially inside its task (the
workers are the parallelism), and the package must be importable on the workers.
"""
from __future__ import annotations

import multiprocessing
import sys
import time
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import replace
from pathlib import Path
from typing import Any

import pyarrow as pa

from robotctl_ros.compiled import unsupported
from robotctl_ros.sweep.execute import Job, run_chunk
from robotctl_ros.sweep.plan import Plan
from robotctl_ros.sweep.table import SweepDir

#: runs per chunk (task): the compiled batch amortises its call over many runs, a per-sample
#: run is long on its own
CHUNK_COMPILED = 32
CHUNK_PER_SAMPLE = 2


def sweep_spec(plan: Plan, duration_s: float | None, chunk: int) -> dict[str, Any]:
    """What identifies a sweep (``sweep.json``): resuming needs the same."""
    return {"scenario": str(plan.scenario.path), "nodes": _plain(plan.scenario.nodes),
            "vary": [[v.key, v.index, v.kind, list(v.args)] for v in plan.varies],
            "columns": [v.column for v in plan.varies], "n": plan.n, "seed": plan.seed,
            "runs": plan.runs, "duration_s": duration_s, "chunk": chunk}


def _plain(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return x


class Progress:
    """Runs done / failed / ETA on stderr: a live line on a terminal, else every 10 %."""

    def __init__(self, total: int):
        self.total, self.done, self.failed = total, 0, 0
        self.start, self.start_done = time.monotonic(), 0
        self._last_decile = -1

    def resume_at(self, done: int) -> None:
        """Runs already in the table of an interrupted sweep."""
        self.done = self.start_done = done
        if done:
            print(f"  resuming: {done}/{self.total} runs already done", file=sys.stderr)

    def __call__(self, rows: list[dict[str, Any]]) -> None:
        self.done += len(rows)
        self.failed += sum(r["error"] is not None for r in rows)
        rate = (self.done - self.start_done) / max(time.monotonic() - self.start, 1e-9)
        eta = (self.total - self.done) / rate if rate > 0 else float("nan")
        line = (f"  runs {self.done}/{self.total} done, {self.failed} failed, "
                f"ETA {eta:.0f} s")
        if sys.stderr.isatty():
            print(f"\r{line}", end="\n" if self.done >= self.total else "", file=sys.stderr,
                  flush=True)
        elif self.done * 10 // self.total != self._last_decile:
            self._last_decile = self.done * 10 // self.total
            print(line, file=sys.stderr, flush=True)


def run_sweep(plan: Plan, out: str | Path, duration_s: float | None = None,
              scheduler: Any = None, chunk: int | None = None,
              run_timeout_s: float | None = None, workers: int | None = None,
              progress: Progress | None = None) -> pa.Table:
    """Run every run of ``plan`` not already in ``out`` and return the whole table.

    Every run's scenario is validated first (a bad value is refused before anything runs).
    """
    compiled = unsupported(plan.scenario) is None
    chunk = chunk or (CHUNK_COMPILED if compiled else CHUNK_PER_SAMPLE)
    plan.scenario.samples(duration_s)
    for r in range(plan.runs):
        plan.scenario_of(r)
    folder = SweepDir(out, sweep_spec(plan, duration_s, chunk))
    chunks = [list(range(a, min(a + chunk, plan.runs))) for a in range(0, plan.runs, chunk)]
    todo = [c for c in range(len(chunks)) if not folder.done(c)]
    job = Job(plan, duration_s, run_timeout_s)
    if progress is not None:
        progress.resume_at(plan.runs - sum(len(chunks[c]) for c in todo))
    if scheduler is not None:
        results = _dask(replace(job, threads=False), chunks, todo, scheduler)
    elif compiled:
        results = ((c, run_chunk(job, chunks[c])) for c in todo)
    else:
        results = _processes(job, chunks, todo, workers)
    for c, rows in results:
        folder.write_part(c, rows)
        if progress is not None:
            progress(rows)
    return folder.combine(len(chunks))


def _processes(job: Job, chunks: list[list[int]], todo: list[int],
               workers: int | None) -> Iterator[tuple[int, list[dict[str, Any]]]]:
    ctx = multiprocessing.get_context("spawn")   # (no fork of a process that may hold rclpy)
    with ProcessPoolExecutor(workers or multiprocessing.cpu_count(), mp_context=ctx) as pool:
        futures = {pool.submit(run_chunk, job, chunks[c]): c for c in todo}
        for future in as_completed(futures):
            yield futures[future], future.result()


def _dask(job: Job, chunks: list[list[int]], todo: list[int],
          scheduler: Any) -> Iterator[tuple[int, list[dict[str, Any]]]]:
    from distributed import Client
    from distributed import as_completed as dask_completed
    client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
    try:
        futures = {client.submit(run_chunk, job, chunks[c], pure=False): c for c in todo}
        for future in dask_completed(futures):
            yield futures[future], future.result()
    finally:
        if client is not scheduler:
            client.close()
