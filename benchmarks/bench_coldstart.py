"""Cold start: a scenario's first ``robotctl simulate`` and ``robotctl run`` on an empty kernel
cache, the same after ``robotctl warm SCENARIO`` (what ``scripts/dev.sh``'s set-up runs), and
a second run (the cache as warm as it gets), each in a fresh process.

    python benchmarks/bench_coldstart.py [--scenario config/scara_rbfnn_fsmc.yaml]
    python benchmarks/bench_coldstart.py --every     # each shipped scenario's first simulate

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

from common import REPO, wait_background  # (puts the repo on sys.path, isolates DDS)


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
    parser.add_argument("--every", action="store_true", help="each shipped scenario's first "
                        "simulate on an empty cache, and its next once the background compile "
                        "is done")
    args = parser.parse_args()
    if args.every:
        return every(args.duration)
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


def every(duration: float) -> None:
    """Per shipped scenario, on a cache of its own: the first ``robotctl simulate`` (its loop
    per sample while the compiled loop compiles in the background), the seconds until that
    compile is done, and the next simulate."""
    load = os.getloadavg()
    print(f"every shipped scenario, --duration {duration}, {os.cpu_count()} CPUs, load "
          f"average {load[0]:.2f} at the start, {time.strftime('%Y-%m-%d %H:%M')}\n")
    print("| scenario | first simulate [s] | background compile done after [s] | "
          "next simulate [s] |")
    print("| --- | ---: | ---: | ---: |")
    for path in sorted((REPO / "config").glob("*.yaml")):
        with tempfile.TemporaryDirectory() as tmp:
            cache = Path(tmp) / "kernels"
            env = {**os.environ, "ROBOTCTL_KERNEL_CACHE": str(cache),
                   "ROBOTCTL_BACKGROUND_COMPILE": "1"}
            try:
                first, _ = timed(["simulate", str(path), "--duration", str(duration), "--out",
                                  str(Path(tmp) / "a")], env)
            except SystemExit as err:
                print(f"| {path.stem} | {err} | | |")
                continue
            waited = wait_background(cache)
            second, _ = timed(["simulate", str(path), "--duration", str(duration), "--out",
                               str(Path(tmp) / "b")], env)
            print(f"| {path.stem} | {first:.2f} | {waited:.1f} | {second:.2f} |", flush=True)


if __name__ == "__main__":
    main()
