"""Offline runs of a test module in parallel worker processes (the machines have 2 cores; the
long flexible-link runs are independent)."""
from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

from robotctl_ros.runner import simulate


def simulate_all(jobs: dict, workers: int = 2) -> dict:
    """``{key: (scenario, duration_s or None)}`` -> ``{key: RunRecord}``; an exception in a
    run is raised here."""
    ctx = multiprocessing.get_context("spawn")  # no fork of a process that may hold rclpy
    with ProcessPoolExecutor(workers, mp_context=ctx) as pool:
        futures = {key: pool.submit(simulate, scen, dur) for key, (scen, dur) in jobs.items()}
        return {key: f.result(timeout=600) for key, f in futures.items()}
