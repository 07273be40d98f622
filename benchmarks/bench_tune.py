"""``robotctl tune``'s speed: 200 candidates × 8 variants × 5 s of the UR5e's PD + gravity, the
target ≤ 60 s on this 2-core machine, with the same runs one after the other beside it.

    python benchmarks/bench_tune.py [--trials 200] [--variants 8] [--serial-share 0.25]

The study (TPE, batches of 16, the variants' armature scaled 0.5-1.5) is timed whole (its
first batch includes loading the compiled loop from the kernel cache). The serial figure runs
``--serial-share`` of the same runs (the first candidates' variants) through the compiled loop
one after the other without numba's threads and scales by the runs' count (said as such).
Prints the 1-minute load average before and after.
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from common import REPO

from robotctl_ros.scenario import load_scenario
from robotctl_ros.sweep.execute import Job, run_chunk
from robotctl_ros.sweep.plan import parse_vary
from robotctl_ros.tune.commands import setup_of, tune
from robotctl_ros.tune.space import values_of


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--variants", type=int, default=8)
    ap.add_argument("--serial-share", type=float, default=0.25)
    args = ap.parse_args()
    load = os.getloadavg()[0]
    setup = setup_of(load_scenario(REPO / "config" / "ur5e_pd_gravity.yaml"),
                     ["law.kp[*]=50:5000:log", "law.kd[*]=5:500:log"],
                     ["window.rms_error:max"],
                     [parse_vary("plant_sim.plant.model.armature=scale(0.5,1.5)")],
                     args.variants, "worst", 5.0, 0.05, 0)
    out = Path(tempfile.mkdtemp(prefix="bench_tune_"))
    t0 = time.perf_counter()
    result = tune(setup, out, args.trials, 16, held_out=8)
    took = time.perf_counter() - t0
    runs = args.trials * args.variants
    print(f"tune: {args.trials} candidates x {args.variants} variants x 5 s = {runs} runs "
          f"(+ 2 x 8 held out) in {took:.1f} s (target 60 s); {result.failed} failed; held "
          f"out: shipped {result.shipped} vs tuned {result.tuned}")
    import optuna
    study = optuna.load_study(study_name="tune", storage=f"sqlite:///{out / 'study.db'}")
    take = max(1, round(args.trials * args.serial_share))
    t0 = time.perf_counter()
    for trial in study.trials[:take]:
        plan = setup.plan(values_of(setup.variables, trial.params, setup.scenario))
        run_chunk(Job(plan, 5.0, threads=False), list(range(plan.runs)))
    serial = (time.perf_counter() - t0) * args.trials / take
    print(f"the same runs one after the other: {serial:.1f} s (measured on {take} "
          f"candidates, scaled by {args.trials / take:g}); the study's speed-up "
          f"{serial / took:.2f}x")
    print(f"load average: {load:.2f} before, {os.getloadavg()[0]:.2f} after")


if __name__ == "__main__":
    main()
