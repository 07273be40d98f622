"""Cold start: a scenario's first ``robotctl simulate`` and ``robotctl run`` on an empty kernel
cache, the same after ``robotctl warm SCENARIO`` (what ``scripts/dev.sh``'s set-up runs), and
a second run (the cache as warm as it gets), each in a fresh process.

    python benchmarks/bench_coldstart.py [--scenario config/scara_rbfnn_fsmc.yaml]

Printed per case: the wall time of the whole command (``simulate``: the run, its bag, metrics,
report and figures; ``--duration`` given), and for ``run`` the time from the process start to
its first progress line (samples flowing: discovery done, the nodes stepping).
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import REPO  # (puts the repo on sys.path, isolates DDS)


def timed(args: list[str], env: dict) -> tuple[float, float | None]:
    """(wall [s], seconds to the first progress line on stderr or None) of ``robotctl args``."""
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "robotctl_ros.cli", *args], cwd=REPO,
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)
    first = None
    for line in proc.stderr:
        if first is None and "samples (" in line:
            first = time.perf_counter() - t0
    if proc.wait() != 0:
        raise SystemExit(f"robotctl {' '.join(args)} failed")
    return time.perf_counter() - t0, first


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenario", default="config/scara_rbfnn_fsmc.yaml")
    parser.add_argument("--duration", type=float, default=1.0)
    args = parser.parse_args()
    load = os.getloadavg()
    print(f"{args.scenario}, --duration {args.duration}, {os.cpu_count()} CPUs, load average "
          f"{load[0]:.2f} at the start, {time.strftime('%Y-%m-%d %H:%M')}\n")
    print("| cache | simulate [s] | run [s] | run: first samples after [s] |")
    print("| --- | ---: | ---: | ---: |")
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "ROBOTCTL_KERNEL_CACHE": str(Path(tmp) / "kernels")}
        k = [0]

        def case(name: str) -> None:
            k[0] += 1
            sim, _ = timed(["simulate", args.scenario, "--duration", str(args.duration),
                            "--out", str(Path(tmp) / f"sim{k[0]}")], env)
            wall, first = timed(["run", args.scenario, "--duration", str(args.duration),
                                 "--out", str(Path(tmp) / f"run{k[0]}")], env)
            print(f"| {name} | {sim:.2f} | {wall:.2f} | {first:.2f} |", flush=True)

        case("empty (simulate compiles first, run then finds its kernels)")
        env["ROBOTCTL_KERNEL_CACHE"] = str(Path(tmp) / "kernels-2")
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "robotctl_ros.cli", "warm", args.scenario],
                       cwd=REPO, env=env, check=True, stdout=subprocess.DEVNULL)
        print(f"| (robotctl warm of the scenario: {time.perf_counter() - t0:.2f} s) | | | |")
        case("after robotctl warm")
        case("warm again")
        env["ROBOTCTL_KERNEL_CACHE"] = str(Path(tmp) / "kernels-3")
        wall, first = timed(["run", args.scenario, "--duration", str(args.duration),
                             "--out", str(Path(tmp) / "run-empty")], env)
        print(f"| empty, run first | | {wall:.2f} | {first:.2f} |")


if __name__ == "__main__":
    main()
