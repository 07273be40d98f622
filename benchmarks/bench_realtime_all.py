"""Every shipped scenario in realtime over topics, as ``robotctl run SCENARIO --mode realtime
--duration S`` runs it (plant, controller and recorder each in its own process, recorded; MuJoCo's
at its own physics cost: ``launch.run_processes`` of each tree), this tree's and another tree's
(``--base DIR``: a checkout of the tree before, run with its own package on PYTHONPATH) one after
the other in the same run, with unrecorded rows beside the recorded ones (``--unrecorded``). The
machine's load average is printed before and after.

    python benchmarks/bench_realtime_all.py [--seconds 10] [--only panda_computed_torque,...]
                                            [--base /tmp/base] [--unrecorded]

Per run, from the nodes' own final statistics (``metrics.json``'s ``loops``): the plant's and the
controller's per-sample compute p50 / p99 [µs] (callback or tick start to its last publish), the
plant's deadline misses and skipped deadlines as a share of its samples, the share of states
the controller answered, the round trip (state published -> its command back at the plant)
p50 / p99 [µs], the tracking against the offline run of the same duration (the largest
relative difference of a joint's RMS error, %, and that joint's RMS error realtime vs offline
[rad or m]), the launcher's exit status, and this tree's
verdict on the bag (what ``robotctl run`` says of it: "held", or the first reason it failed,
:func:`robotctl_ros.analysis.verdict.problems`).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from common import REPO  # (puts the repo on sys.path, isolates DDS)

from robotctl_ros.analysis.metrics import compute_metrics
from robotctl_ros.analysis.report import analyse
from robotctl_ros.analysis.verdict import problems
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario


def load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


RUN = r"""
import sys
from pathlib import Path
from robotctl_ros.launch import run_processes
from robotctl_ros.scenario import load_scenario
import robotctl_ros
print("package:", Path(robotctl_ros.__file__).parent, file=sys.stderr)
run_processes(load_scenario(sys.argv[1]), Path(sys.argv[2]), float(sys.argv[3]),
              mode="realtime", record=sys.argv[4] == "1")
"""


def realtime(tree: Path, scenario: Path, seconds: float, record: bool) -> dict:
    """One realtime run of ``scenario`` with the package of ``tree``: its nodes' final loop
    statistics (their logs), and this tree's metrics of its bag."""
    out = Path(tempfile.mkdtemp(prefix="rt-")) / "run"
    env = {**os.environ, "PYTHONPATH": str(tree)}
    done = subprocess.run([sys.executable, "-c", RUN, str(scenario), str(out), str(seconds),
                           str(int(record))], env=env, cwd=tree, capture_output=True,
                          text=True, timeout=600)   # (cwd: ``-c`` puts it first on sys.path)
    used = [ln.split(":", 1)[1].strip() for ln in done.stderr.splitlines()
            if ln.startswith("package:")]
    if not used or not used[0].startswith(str(tree)):
        raise SystemExit(f"the run of {tree} imported the package from {used}")
    row = {"rc": done.returncode,
           "error": done.stderr.strip().splitlines()[-1] if done.returncode else "",
           "metrics": {}, "verdict": "-"}
    if record and (out / "bag").is_dir():
        try:
            row["metrics"] = analyse(out / "bag").metrics
            failed = problems(row["metrics"], seconds)
            row["verdict"] = failed[0] if failed else "held"
        except Exception as err:   # noqa: BLE001 - (a bag that cannot be read is a result)
            row["error"] = row["error"] or f"bag: {err}"
    row["metrics"]["loops"] = final_statistics(out / "logs")
    return row


def final_statistics(logs: Path) -> dict:
    """``{node: its final loop statistics}`` from the JSON line each node logs at exit."""
    out = {}
    for log in logs.glob("*.log"):
        for line in log.read_text(errors="replace").splitlines():
            if "final loop statistics" in line:
                text = line.split("final loop statistics", 1)[1].replace("NaN", "null")
                out[log.stem] = json.loads(text)
    return out


def figures(row: dict, offline_rms: list[float] | None) -> list[str]:
    """The columns of one run."""
    m = row.get("metrics") or {}
    loops = m.get("loops") or {}
    plant = loops.get("plant_sim", {})
    ctl = next((v for k, v in loops.items() if k not in ("plant_sim", "recorder")), {})

    def us(loop, key):
        v = loop.get(key)
        return "-" if v is None else f"{v:.0f}"
    n = plant.get("samples") or 0
    misses = (plant.get("deadline_misses", 0) + plant.get("deadlines_skipped", 0)) / n * 100 \
        if n else float("nan")
    answered = (ctl.get("samples") or 0) / n * 100 if n else float("nan")
    tracking = "-"
    if offline_rms and m.get("per_joint"):
        rms = m["per_joint"]["rms_error"]
        diff, worst = max((abs(a - b) / b * 100, (a, b))
                          for a, b in zip(rms, offline_rms, strict=True) if b)
        tracking = f"{diff:.2f} ({worst[0]:.2e} vs {worst[1]:.2e})"
    return [f"{us(plant, 'compute_p50_us')} / {us(plant, 'compute_p99_us')}",
            f"{us(ctl, 'compute_p50_us')} / {us(ctl, 'compute_p99_us')}",
            f"{misses:.3f}", f"{answered:.2f}",
            f"{us(plant, 'latency_p50_us')} / {us(plant, 'latency_p99_us')}", tracking,
            str(row["rc"]), row["verdict"][:120]]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--only", default="", help="comma-separated scenario names")
    parser.add_argument("--base", default="", help="a checkout of the tree before")
    parser.add_argument("--unrecorded", action="store_true", help="also --no-record rows")
    args = parser.parse_args()
    names = [n for n in args.only.split(",") if n] or sorted(
        p.stem for p in (REPO / "config").glob("*.yaml"))
    trees = [("this tree", REPO)] + ([("before", Path(args.base))] if args.base else [])
    print(f"load average before: {load()}; {args.seconds:g} s each")
    print("| scenario | tree | recorded | plant compute p50 / p99 [µs] | controller compute "
          "p50 / p99 [µs] | plant misses + skipped [%] | states answered [%] | round trip "
          "p50 / p99 [µs] | tracking vs offline [% RMS] (worst joint's RMS error, realtime vs "
          "offline) | exit | verdict |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name in names:
        scenario = REPO / "config" / f"{name}.yaml"
        try:
            offline = simulate(load_scenario(scenario), args.seconds)
            offline_rms = list(compute_metrics(offline)["per_joint"]["rms_error"])
        except Exception as err:   # noqa: BLE001 - (the offline run says why it failed)
            offline_rms = None
            print(f"| {name} | offline | | failed: {err} |")
        for tree_name, tree in trees:
            for record in (True, False) if args.unrecorded else (True,):
                row = realtime(tree, tree / "config" / scenario.name, args.seconds, record)
                cols = figures(row, offline_rms)
                print(f"| {name} | {tree_name} | {'yes' if record else 'no'} | "
                      + " | ".join(cols) + " |"
                      + (f" {row['error'][:160]}" if row["error"] else ""), flush=True)
    print(f"load average after: {load()}")


if __name__ == "__main__":
    main()
