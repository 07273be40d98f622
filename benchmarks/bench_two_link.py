"""Two-link flexible arm benchmark (seed 000 b): µs per dynamics evaluation, per plant step (RK4),
per law step (flexible and rigid), the one-off design of τ2 = lqr (at configure), and the
offline real-time factor of each scenario at 1 kHz.

    python benchmarks/bench_two_link.py [--seconds 2]

One run, one machine: compare the figures as ratios.
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from common import REPO, closed_loop_inputs, per_call_us  # (repo on sys.path, DDS isolated)

from plant_sim.simulator import Simulator
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario


def bench(seconds: float) -> dict[str, float]:
    out = {}
    for kind in ("flexible", "rigid"):
        scen = load_scenario(REPO / "config" / f"two_link_{kind}_impedance.yaml")
        sim_params, plant = scen.plant()
        inputs = closed_loop_inputs(scen, seconds)
        if kind == "flexible":
            model, n = plant.model, plant.n
            states = [(q, dq, np.zeros(2), np.zeros(2)) for _, q, dq, _, _ in inputs]
            out["forward dynamics [us/call]"] = per_call_us(model.forward_dynamics, states)
            out["plant step, RK4 [us/step]"] = per_call_us(
                Simulator(plant, sim_params).advance, [(np.zeros(n),)] * len(inputs))
            law = scen.controller().law
            out["tau2 = lqr design, once [ms]"] = 1e-3 * per_call_us(
                law.design, [(np.array(plant.params.q0),)] * 5)
        out[f"{kind} law step [us/step]"] = per_call_us(scen.controller().step, inputs,
                                                        repeat=1)
        t0 = time.perf_counter()
        simulate(scen, seconds)
        out[f"{kind} offline real-time factor"] = seconds / (time.perf_counter() - t0)
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="simulated seconds")
    args = parser.parse_args()
    for key, value in bench(args.seconds).items():
        print(f"{key:<40} {value:10.2f}")
