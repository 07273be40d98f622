"""The inner loop: what a one-line edit to a law costs the next ``robotctl simulate``.

    python benchmarks/bench_edit.py [--scenario config/scara_smc.yaml] [--duration 1]

On a copy of the package (a temporary tree first on ``PYTHONPATH``, a kernel cache of its
own, warmed first), each case edits one file and reruns ``robotctl simulate SCENARIO
--duration D`` in a fresh process, printing its wall time, which way its closed loop ran
(compiled, or per sample while the compiled loop compiles in the background) and what it
compiled (the ``compiling ...`` lines the command prints). The cases: a rerun with nothing
changed; a comment appended to the law's kernel file; a sign rewritten in its step (the same
numbers); the next run once the background compile is done; an edit to the law's Python class
(a gain's description); the same kernel edit with ``ROBOTCTL_BACKGROUND_COMPILE=0`` (the run
waits for its compiled loop); the first run on an empty cache; and docs/extending.md's plugin
package (installed beside the copy): its law's file edited.
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import REPO, wait_background  # (puts the repo on sys.path, isolates DDS)

KERNEL = "robotctl_ros/kernels/sliding.py"
SIGN = ("u[i] = -p[K + i] * np.sign(signals[i])", "u[i] = -(p[K + i] * np.sign(signals[i]))")
LAW_CLASS = ("robotctl_ros/control/smc.py", '"switching gain K per joint"',
             '"switching gain K per joint (edited)"')
PLUGIN = REPO / "docs" / "extending" / "robotctl_pendulum"


def simulate(tree: Path, env: dict, scenario: str, duration: float) -> tuple[float, str, list]:
    """(wall [s], the loop's path, [(what compiled, seconds)]) of one ``robotctl simulate``."""
    out = Path(tempfile.mkdtemp(dir=tree))
    t0 = time.perf_counter()
    run = subprocess.run([sys.executable, "-m", "robotctl_ros.cli", "simulate", scenario,
                          "--duration", str(duration), "--out", str(out / "run")], cwd=tree,
                         env=env, capture_output=True, text=True, timeout=600)
    wall = time.perf_counter() - t0
    if run.returncode != 0:
        raise SystemExit(f"robotctl simulate failed:\n{run.stderr[-2000:]}")
    path = next((line.strip() for line in run.stdout.splitlines()
                 if line.strip().startswith("the closed loop")), "?")
    names = re.findall(r"^compiling (\S+)", run.stderr, re.M)
    seconds = [float(s) for s in re.findall(r"^  compiled in ([\d.]+) s", run.stderr, re.M)]
    return wall, path, list(zip(names, seconds, strict=False))


def edit(path: Path, old: str | None, new: str) -> None:
    text = path.read_text()
    if old is None:
        path.write_text(text + new)
        return
    if old not in text:
        raise SystemExit(f"{path}: '{old}' not found (the benchmark's edit is out of date)")
    path.write_text(text.replace(old, new, 1))


def row(case: str, result: tuple[float, str, list]) -> None:
    wall, path, compiled = result
    what = ", ".join(f"{name} {s:.1f} s" for name, s in compiled) or "nothing"
    print(f"| {case} | {wall:.2f} | {path[:90]} | {len(compiled)}: {what[:160]} |", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenario", default="config/scara_smc.yaml")
    parser.add_argument("--duration", type=float, default=1.0)
    args = parser.parse_args()
    load = os.getloadavg()
    print(f"{args.scenario}, --duration {args.duration}, {os.cpu_count()} CPUs, load average "
          f"{load[0]:.2f} at the start, {time.strftime('%Y-%m-%d %H:%M')}\n")
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "tree"
        for part in ("robotctl_ros", "plant_sim", "config"):
            shutil.copytree(REPO / part, tree / part,
                            ignore=shutil.ignore_patterns("__pycache__"))
        cache = Path(tmp) / "kernels"
        env = {**os.environ, "PYTHONPATH": str(tree), "ROBOTCTL_KERNEL_CACHE": str(cache),
               "ROBOTCTL_BACKGROUND_COMPILE": "1"}
        run = lambda e=env: simulate(tree, e, args.scenario, args.duration)  # noqa: E731
        waiting = {**env, "ROBOTCTL_BACKGROUND_COMPILE": "0"}
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "robotctl_ros.cli", "warm", args.scenario],
                       cwd=tree, env=env, check=True, capture_output=True, timeout=900)
        print(f"(the copy's cache warmed as set-up warms it, robotctl warm SCENARIO: "
              f"{time.perf_counter() - t0:.1f} s)\n")
        print("| case | wall [s] | the closed loop | compiled (top level) |")
        print("| --- | ---: | --- | --- |")
        row("warm, nothing changed", run())
        edit(tree / KERNEL, None, "# an edit\n")
        row(f"a comment appended to {KERNEL}", run())
        print(f"| (the background compile finished {wait_background(cache):.1f} s later) "
              f"| | | |")
        row("the next run", run())
        edit(tree / KERNEL, *SIGN)
        row(f"a sign rewritten in {KERNEL} (smc_step)", run())
        wait_background(cache)
        edit(tree / LAW_CLASS[0], *LAW_CLASS[1:])
        row(f"a gain's description edited in {LAW_CLASS[0]}", run())
        edit(tree / KERNEL, None, "# another edit\n")
        row("a comment appended, ROBOTCTL_BACKGROUND_COMPILE=0", run(waiting))
        empty = {**env, "ROBOTCTL_KERNEL_CACHE": str(Path(tmp) / "empty")}
        row("the first run on an empty kernel cache", run(empty))
        wait_background(Path(tmp) / "empty")
        site, source = Path(tmp) / "site", Path(tmp) / "plugin"
        shutil.copytree(PLUGIN, source)     # (the build leaves its files beside the sources)
        subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps",
                        "--no-build-isolation", "--target", str(site), str(source)],
                       check=True, capture_output=True, timeout=300)
        plugin_env = {**env, "PYTHONPATH": f"{tree}{os.pathsep}{site}"}
        scenario = str(site / "robotctl_pendulum" / "pendulum_pid.yaml")
        simulate(tree, plugin_env, scenario, args.duration)
        row("the plugin package's scenario, warm", simulate(tree, plugin_env, scenario,
                                                            args.duration))
        edit(site / "robotctl_pendulum" / "pid.py", None, "# an edit\n")
        row("a comment appended to the plugin's law (pid.py)",
            simulate(tree, plugin_env, scenario, args.duration))


if __name__ == "__main__":
    main()
