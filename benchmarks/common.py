"""What the benchmark scripts share: the repo on sys.path, DDS isolation, per-call timing."""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))


def wait_background(cache: Path, timeout_s: float = 600) -> float:
    """Wait for the background compiles ``robotctl simulate`` started in the kernel cache
    ``cache`` (their pid files, robotctl_ros.warm.in_background) to end; seconds waited."""
    t0 = time.perf_counter()
    while list(cache.glob("*/compiling-*.pid")):
        if time.perf_counter() - t0 > timeout_s:
            raise SystemExit(f"the background compile in {cache} did not end in {timeout_s} s")
        time.sleep(0.2)
    return time.perf_counter() - t0


def per_call_us(fn, args_list, repeat=3) -> float:
    """Best-of-``repeat`` mean wall time of ``fn(*args)`` over ``args_list`` [µs]."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for a in args_list:
            fn(*a)
        best = min(best, (time.perf_counter() - t0) / len(args_list))
    return best * 1e6


def closed_loop_inputs(scen, seconds: float) -> list[tuple]:
    """(t, q, q̇, effort, wrench) of every sample of a closed-loop run, as the law saw them (the
    arguments of ``ControlLoop.step``)."""
    from plant_sim.simulator import Simulator
    sim_params, plant = scen.plant()
    loop = scen.controller()
    sim = Simulator(plant, sim_params)
    inputs = []
    for _ in range(round(seconds / sim_params.period_s)):
        t = sim.t_ns * 1e-9
        q, dq = sim.measure()
        args = (t, q, dq, plant.measured_effort(sim.x, sim.u_applied), plant.wrench(t, sim.x))
        inputs.append(args)
        sim.advance(loop.step(*args).u)
    return inputs
