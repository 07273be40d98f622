"""Flexible-link benchmark (seed 002): µs per step of each part, offline real-time factors and
the lockstep ROS rate with the observer node in the loop.

    python benchmarks/bench_flexible.py [--seconds 2]

One run, one machine: compare the figures as ratios.
- plant: µs per Simulator.advance (one 0.1 ms sample, RK4, the scenario's substeps) and per
  advance with 4x the substeps (the cost of a finer internal step);
- observer: µs per FlexibleLinkObserver.step (RK4 over one sample, measured positions
  interpolated) on the states of a recorded run;
- laws: µs per ControlLoop.step (reference + law) for PD, ABSMC-QF, ABSMC-BLF on recorded
  states;
- offline: real-time factor of `simulate` for the three observer scenarios (the loop runs at
  10 kHz, so RTF 1 means 10 000 closed-loop samples per wall second);
- lockstep: ROS samples/s of plant -> observer -> controller -> plant plus the recorder.
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from common import REPO, per_call_us  # (puts the repo on sys.path, isolates DDS)

from plant_sim.simulator import Simulator
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario, validate

LAWS = ("pd", "absmc_qf", "absmc_blf")


def scenario(name: str):
    return load_scenario(REPO / "config" / f"{name}.yaml")


def bench_parts(seconds: float) -> dict[str, float]:
    out = {}
    base = scenario("flexible_absmc_qf_observer")
    rec = simulate(base, seconds)
    for factor in (1, 4):
        sim_params, plant = base.plant()
        nodes = {**base.nodes, "plant_sim": {**base.nodes["plant_sim"],
                                             "substeps": sim_params.substeps * factor}}
        sim_params, plant = validate(base.path, nodes).plant()
        sim = Simulator(plant, sim_params)
        out[f"plant advance, {sim_params.substeps} RK4 substep(s) [us/step]"] = per_call_us(
            sim.advance, [(u,) for u in rec.u])
    stamps = [round(t * 1e9) for t in rec.t]

    def observe():
        obs = base.observer()
        for t_ns, q, u in zip(stamps, rec.q, rec.u[:, 0], strict=True):
            obs.step(t_ns, q, u)
    t0 = time.perf_counter()
    observe()
    out["observer step [us/step]"] = (time.perf_counter() - t0) / len(stamps) * 1e6
    for law in LAWS:
        loop = scenario(f"flexible_{law}_observer").controller()
        out[f"law {law} [us/step]"] = per_call_us(
            loop.step, list(zip(rec.t, rec.q, rec.dq_est, strict=True)))
    for law in LAWS:
        t0 = time.perf_counter()
        simulate(scenario(f"flexible_{law}_observer"), seconds)
        out[f"offline RTF {law} + observer [x real time]"] = seconds / (time.perf_counter() - t0)
    return out


def bench_ros(seconds: float) -> dict[str, float]:
    from robotctl_ros.nodes.inprocess import run_lockstep
    scen = scenario("flexible_absmc_blf_observer")
    marks = []
    with tempfile.TemporaryDirectory() as tmp:
        run_lockstep(scen, Path(tmp) / "bag", seconds,
                     progress=lambda k, n: marks.append((time.perf_counter(), k)))
    (t_a, k_a), (t_b, k_b) = marks[0], marks[-1]
    return {"lockstep ROS with observer node [samples/s]": (k_b - k_a) / (t_b - t_a)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=2.0,
                        help="simulated seconds per measurement (20 000 samples per 2 s)")
    args = parser.parse_args()
    figures = {**bench_parts(args.seconds), **bench_ros(args.seconds)}
    width = max(map(len, figures))
    for name, value in figures.items():
        print(f"{name:<{width}}  {value:10.2f}")


if __name__ == "__main__":
    main()
