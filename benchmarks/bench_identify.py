"""How long identification takes: the Panda (7 joints) from a 20 s excitation at 1 kHz, the
target ≤ 10 s on this machine, each phase timed.

    python benchmarks/bench_identify.py [--noise 1e-4] [--repeat 3]

Set-up (not timed): the Panda's plant URDF perturbed as test_identify.py perturbs it, an
excitation designed for the shipped URDF (`robotctl excite`, timed apart), its 20 s run
recorded offline. Then ``identify`` on the bag, best of ``--repeat``, with the time of its
phases (reading the bag, filtering and the regressor, the fit, the physically consistent
URDF, the report), and the 1-minute load average before and after.
"""
from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import sys
import tempfile
import time
from pathlib import Path

from common import REPO

sys.path.insert(0, str(REPO / "test"))

from test_identify import Arm, _record  # noqa: E402

from robotctl_ros.identify.commands import identify  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--noise", type=float, default=1e-4, help="position noise σ [rad]")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    load = os.getloadavg()[0]
    tmp = Path(tempfile.mkdtemp(prefix="bench_identify_"))
    t0 = time.perf_counter()
    arm = Arm("panda", tmp)
    print(f"excitation designed in {time.perf_counter() - t0:.1f} s (condition {arm.cond:.4g})")
    scenario = arm.noisy(arm.excitation, 3) if args.noise else arm.excitation
    bag = _record(scenario, tmp / "bag")
    times = []
    for i in range(args.repeat):
        t0 = time.perf_counter()
        result = identify(bag, arm.urdf, arm.root, arm.tip, tmp / f"id{i}")
        times.append(time.perf_counter() - t0)
    print(f"identify: 7 joints, {result.samples.t.size} samples, {result.base.size} base "
          f"parameters: best {min(times):.2f} s of {args.repeat} (target 10 s; error vs the "
          f"plant {arm.error(result):.3g})")
    prof = cProfile.Profile()          # (one more run, profiled: each phase's share)
    prof.enable()
    identify(bag, arm.urdf, arm.root, arm.tip, tmp / "profiled")
    prof.disable()
    stats = pstats.Stats(prof)
    total = max(v[3] for k, v in stats.stats.items() if k[2] == "identify")
    phases = {"read_record": "reading the bag", "prepare": "filters and regressor",
              "weighted_fit": "the fit", "physical_full": "the physical URDF",
              "_write": "the outputs and report"}
    for func, (_, _, _, cum, _) in stats.stats.items():
        if func[2] in phases and "identify" in func[0]:
            print(f"  {phases[func[2]]:<24} {100 * cum / total:5.1f} % (profiled)")
    print(f"load average: {load:.2f} before, {os.getloadavg()[0]:.2f} after")


if __name__ == "__main__":
    main()
