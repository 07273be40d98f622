"""PUMA benchmark (seed 003): µs per dynamics evaluation (Pinocchio), per plant step with the
motors and the wall, per law step; offline real-time factors at 1 kHz and at the scenarios'
10 kHz.

    python benchmarks/bench_puma.py [--seconds 1]

One run, one machine: compare the figures as ratios. At 1 kHz the FS law saturates (README:
it needs 10 kHz), so the 1 kHz figure is the computational rate only.
"""
from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin
from common import REPO, closed_loop_inputs, per_call_us  # (repo on sys.path, DDS isolated)

from plant_sim.simulator import Simulator
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario, validate


def scenario(name: str, period_s: float | None = None):
    scen = load_scenario(REPO / "config" / f"{name}.yaml")
    if period_s is None:
        return scen
    substeps = max(1, round(period_s / 2.5e-4))  # RK4 h <= 0.25 ms (electrical L/R 0.79 ms)
    nodes = {**scen.nodes, "plant_sim": {**scen.nodes["plant_sim"], "period_s": period_s,
                                         "substeps": substeps},
             "controller": {**scen.nodes["controller"], "period_s": period_s}}
    return validate(scen.path, nodes)


def bench(seconds: float) -> dict[str, float]:
    out = {}
    fs = scenario("puma_fs_impedance")
    inputs = closed_loop_inputs(fs, seconds)
    _, plant = fs.plant()
    model, data = plant.model.model, plant.model.data
    qs = [(q, dq, I) for _, q, dq, I, _ in inputs]
    out["pinocchio aba [us/call]"] = per_call_us(lambda q, v, t: pin.aba(model, data, q, v, t),
                                                 qs)
    out["pinocchio rnea [us/call]"] = per_call_us(
        lambda q, v, t: pin.rnea(model, data, q, v, t), qs)
    out["pinocchio crba [us/call]"] = per_call_us(lambda q, v, t: pin.crba(model, data, q), qs)
    out["Puma560Model.forward_dynamics [us/call]"] = per_call_us(
        plant.model.forward_dynamics, qs)
    out["Puma560Model.analytical_jacobian [us/call]"] = per_call_us(
        lambda q, v, t: plant.model.analytical_jacobian(q), qs)
    states = [(0.0, np.concatenate([q, dq, I]), np.zeros(6)) for q, dq, I in qs]
    out["plant derivative (dynamics + motors + wall) [us/call]"] = per_call_us(
        plant.derivative, states)
    sim_params, plant = fs.plant()
    sim = Simulator(plant, sim_params)
    out["plant advance, 0.1 ms, 1 RK4 substep [us/step]"] = per_call_us(
        sim.advance, [(np.zeros(6),) for _ in inputs])
    for name in ("puma_fs_impedance", "puma_voltage_impedance"):
        loop = scenario(name).controller()
        out[f"law {loop.law.kind} [us/step]"] = per_call_us(loop.step, inputs, repeat=1)
    for name in ("puma_fs_impedance", "puma_voltage_impedance"):
        for period in (1e-3, None):
            scen = scenario(name, period)
            t0 = time.perf_counter()
            simulate(scen, seconds)
            rate = "1 kHz, 4 RK4 substeps" if period else "10 kHz"
            out[f"offline RTF {name} at {rate} [x real time]"] = seconds / (
                time.perf_counter() - t0)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=1.0, help="simulated seconds")
    args = parser.parse_args()
    figures = bench(args.seconds)
    width = max(map(len, figures))
    for name, value in figures.items():
        print(f"{name:<{width}}  {value:10.2f}")


if __name__ == "__main__":
    main()
