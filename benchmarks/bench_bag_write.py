"""The bag write, this tree against another (``--base DIR``: a checkout run with its own
package on PYTHONPATH), one after the other in the same run.

    python benchmarks/bench_bag_write.py [--base /tmp/base] [--seconds 10] [--repeat 3]

Per scenario, best of ``--repeat`` in a fresh subprocess per tree: ``simulate`` of
``--seconds`` with and without the bag (the difference: what writing the bag costs, what
``robotctl simulate``'s wall time adds), and the recorder's path: 100 000
``BagWriter.write`` calls of a 200-byte message (µs per message). The machine's load average
is printed before and after.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

from common import REPO  # (puts the repo on sys.path, isolates DDS)

SCENARIOS = ("scara_rbfnn_fsmc", "ur5e_pd_gravity", "flexible_absmc_blf_observer")

TIMING = r"""
import json, sys, tempfile, time
from pathlib import Path
import robotctl_ros
from robotctl_ros.bag.writer import BagWriter
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario
seconds, repeat, names = float(sys.argv[1]), int(sys.argv[2]), sys.argv[3:]
out = {"package": str(Path(robotctl_ros.__file__).parent)}
for name in names:
    s = load_scenario(Path("config") / f"{name}.yaml")
    simulate(s, 0.1)
    sim = bag = float("inf")
    for _ in range(repeat):
        t = time.perf_counter(); simulate(s, seconds); sim = min(sim, time.perf_counter() - t)
        with tempfile.TemporaryDirectory() as tmp:
            w = BagWriter(Path(tmp) / "bag")
            t = time.perf_counter(); simulate(s, seconds, bag=w); w.close()
            bag = min(bag, time.perf_counter() - t)
    out[name] = {"sim": sim, "with_bag": bag}
with tempfile.TemporaryDirectory() as tmp:
    w = BagWriter(Path(tmp) / "bag")
    w.add_topic("/commands/effort", "std_msgs/msg/Float64MultiArray", [])
    data = bytes(200)
    best = float("inf")
    for r in range(repeat):
        t = time.perf_counter()
        for i in range(100_000):
            w.write("/commands/effort", r * 100_000 + i, data)
        best = min(best, (time.perf_counter() - t) / 100_000)
    w.close()
out["write_us"] = best * 1e6
print(json.dumps(out))
"""


def timing(tree: Path, seconds: float, repeat: int, names) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    done = subprocess.run([sys.executable, "-c", TIMING, str(seconds), str(repeat), *names],
                          cwd=tree, env=env, capture_output=True, text=True, timeout=3600)
    if done.returncode:
        raise SystemExit(f"{tree}: {done.stderr[-2000:]}")
    out = json.loads(done.stdout.strip().splitlines()[-1])
    if not out["package"].startswith(str(tree)):
        raise SystemExit(f"the run of {tree} imported the package from {out['package']}")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--base", type=Path, default=None)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", nargs="*", default=list(SCENARIOS))
    args = ap.parse_args()
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    trees = {"this tree": REPO, **({"base": args.base.resolve()} if args.base else {})}
    results = {label: timing(tree, args.seconds, args.repeat, args.only)
               for label, tree in trees.items()}
    print(f"| scenario ({args.seconds:g} s) | tree | simulate [s] | with the bag [s] | "
          f"the bag [s] |")
    print("| --- | --- | ---: | ---: | ---: |")
    for name in args.only:
        for label, r in results.items():
            sim, bag = r[name]["sim"], r[name]["with_bag"]
            print(f"| {name} | {label} | {sim:.3f} | {bag:.3f} | {bag - sim:.3f} |")
    for label, r in results.items():
        print(f"BagWriter.write, 200 B ({label}): {r['write_us']:.2f} µs per message")
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
