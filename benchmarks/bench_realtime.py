"""Realtime benchmark: the 1 kHz SCARA loop with plant_sim and the controller in separate
processes (as ``ros2 run`` starts them), for ``--seconds`` of wall time, next to a plain Python
``time.sleep(T)`` loop measured in the same run (its own process, concurrently).

    python benchmarks/bench_realtime.py [--seconds 60] [--priority 0] [--record]

Printed per loop: p50 / p99 / max period error |t_k - t_k-1 - T| [µs]; for the plant also the
lateness behind the absolute deadline and the deadline-miss rate (ticks > T/2 late); for the
plain loop its drift (t_N - N·T). Targets (issue 8): plant p99 ≤ 200 µs, misses ≤ 0.1 %.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from common import REPO  # (puts the repo on sys.path, isolates DDS)

from robotctl_ros.launch import run_processes
from robotctl_ros.scenario import load_scenario, validate

PLAIN = r"""
import json, sys, time
import numpy as np
T, n = float(sys.argv[1]), int(sys.argv[2])
stamps = np.empty(n, dtype=np.int64)
for k in range(n):
    time.sleep(T)
    stamps[k] = time.monotonic_ns()
err = np.abs(np.diff(stamps) - T * 1e9) / 1e3
print(json.dumps({"p50": float(np.percentile(err, 50)), "p99": float(np.percentile(err, 99)),
                  "max": float(err.max()), "misses": float(np.mean(err > T * 1e6 / 2)),
                  "drift_ms": float((stamps[-1] - stamps[0] - (n - 1) * T * 1e9) / 1e6)}))
"""


def final_statistics(log: Path) -> dict:
    line = [ln for ln in log.read_text().splitlines() if "final loop statistics" in ln][-1]
    return json.loads(line.split("final loop statistics ", 1)[1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--priority", type=int, default=0, help="SCHED_FIFO priority of the "
                        "plant and the controller (0: normal scheduling)")
    parser.add_argument("--record", action="store_true", help="also run the recorder")
    args = parser.parse_args()
    scen = load_scenario(REPO / "config" / "scara_smc.yaml")
    rt = {"realtime.priority": args.priority}
    nodes = {**scen.nodes, "plant_sim": {**scen.nodes["plant_sim"], **rt},
             "controller": {**scen.nodes["controller"], **rt}}
    scen = validate(scen.path, nodes)
    T = scen.plant()[0].period_s
    with tempfile.TemporaryDirectory() as tmp:
        plain = subprocess.Popen([sys.executable, "-c", PLAIN, str(T),
                                  str(round(args.seconds / T))], stdout=subprocess.PIPE,
                                 text=True)
        run_processes(scen, Path(tmp), args.seconds, record=args.record)
        plant = final_statistics(Path(tmp) / "logs" / "plant_sim.log")
        ctrl = final_statistics(Path(tmp) / "logs" / "smc.log")
        grants = [ln.split("]: ", 1)[1] for ln in
                  (Path(tmp) / "logs" / "plant_sim.log").read_text().splitlines()
                  if "SCHED_FIFO" in ln or "mlockall" in ln]
        plain_stats = json.loads(plain.communicate(timeout=args.seconds + 60)[0])
    n = plant["samples"]
    print(f"1 kHz SCARA, {args.seconds:.0f} s, separate processes, priority {args.priority}"
          f"{' (' + '; '.join(grants) + ')' if grants else ''}"
          f"{', with the recorder' if args.record else ''}")
    print(f"{'loop':<34}{'p50 µs':>9}{'p99 µs':>9}{'max µs':>10}{'misses':>10}")
    print(f"{'plant period error':<34}{plant['jitter_p50_us']:>9.0f}{plant['jitter_p99_us']:>9.0f}"
          f"{plant['jitter_max_us']:>10.0f}{plant['deadline_misses'] / n:>10.3%}")
    print(f"{'plant lateness behind deadline':<34}{plant['lateness_p50_us']:>9.0f}"
          f"{plant['lateness_p99_us']:>9.0f}{plant['lateness_max_us']:>10.0f}"
          f"{'':>10}")
    print(f"{'plant compute (RK4 + publish)':<34}{plant['compute_p50_us']:>9.0f}"
          f"{plant['compute_p99_us']:>9.0f}{plant['compute_max_us']:>10.0f}")
    print(f"{'controller compute':<34}{ctrl['compute_p50_us']:>9.0f}"
          f"{ctrl['compute_p99_us']:>9.0f}{ctrl['compute_max_us']:>10.0f}")
    print(f"{'sample -> command latency':<34}{plant['latency_p50_us']:>9.0f}"
          f"{plant['latency_p99_us']:>9.0f}{plant['latency_max_us']:>10.0f}")
    print(f"{'plain time.sleep loop period error':<34}{plain_stats['p50']:>9.0f}"
          f"{plain_stats['p99']:>9.0f}{plain_stats['max']:>10.0f}{plain_stats['misses']:>10.3%}")
    print(f"plant: {int(n)} samples, {int(plant['deadlines_skipped'])} deadlines skipped; "
          f"plain loop drift {plain_stats['drift_ms']:.0f} ms over the run")


if __name__ == "__main__":
    main()
