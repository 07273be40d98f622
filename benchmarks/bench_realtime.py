"""Realtime benchmark: the papers' loops on the wall clock, each run for ``--seconds``, next to a
plain Python ``time.sleep(T)`` loop at the same rates and the machine's floor (a deadline loop
that only busy-waits, no work, no I/O), measured first in the same run, one after the other
(a loop measured beside another busy process measures the other process too).

    python benchmarks/bench_realtime.py [--seconds 60] [--only floor,topic,inprocess,two_link]
                                        [--priority 0] [--cpu -1] [--no-record]

- ``floor``: the plain sleep loop and the busy-wait deadline loop alone, at 1 kHz and 10 kHz.
- ``topic``: the 1 kHz SCARA loop (``smc``), plant, controller and recorder in separate
  processes (``robotctl run --mode realtime``: recorded, unless ``--no-record``), in four
  configurations: as before this benchmark's issue
  (/clock and simulated-time stamps, everything every sample), the lean default (wall-clock
  stamps, no /clock), that with ground truth every 10th sample and no wrench, and that with the
  controller's reference and controller/state every 10th sample too.
- ``inprocess``: ``robotctl run --mode realtime-inprocess`` (the control_loop node and its
  telemetry process, recorded) for the SCARA at 1 kHz, the flexible link with its observer and
  the PUMA with motors and wall at 10 kHz; the recorded telemetry is compared with the offline
  run at the same samples.
- ``two_link``: the two-link flexible arm at 1 kHz in both modes, over topics also with the
  ground truth and the controller's telemetry every 10th sample.

Printed per run: the period error |t_k - t_k-1 - T| p50 / p99 / max [µs], the deadline-miss
share (ticks more than T/2 late) and skipped deadlines, the loop's compute p50 / p99, the topic
loop's latency from a published state to its command arriving at the plant; for recorded runs
the tracking (RMS error) against the offline run's at the same samples, and the largest command
difference. The loops' overload guard is off (each run lasts its ``--seconds``).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from common import REPO  # (puts the repo on sys.path, isolates DDS)

from robotctl_ros.bag.reader import record_from_bag
from robotctl_ros.launch import ProcessRunError, run_processes
from robotctl_ros.rundir import INPROCESS
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario, validate

PLAIN = r"""
import json, sys, time
import numpy as np
T, n = float(sys.argv[1]), int(sys.argv[2])
stamps = np.empty(n, dtype=np.int64)
for k in range(n):
    time.sleep(T)
    stamps[k] = time.monotonic_ns()
err = np.abs(np.diff(stamps) - T * 1e9)
drift = stamps[-1] - stamps[0] - (n - 1) * T * 1e9
print(json.dumps({"samples": n, "jitter_p50_us": float(np.percentile(err, 50)) / 1e3,
                  "jitter_p99_us": float(np.percentile(err, 99)) / 1e3,
                  "jitter_max_us": float(err.max()) / 1e3,
                  "deadline_misses": int(np.sum(err > T * 1e9 / 2)),
                  "deadlines_skipped": int(drift // (T * 1e9)),
                  "compute_p50_us": float("nan"), "compute_p99_us": float("nan"),
                  "latency_p50_us": float("nan"), "latency_p99_us": float("nan")}))
"""

FLOOR = r"""
import json, sys, time
from robotctl_ros.loopstats import LoopStats
from robotctl_ros.realtime import DeadlineLoop
T, n = int(sys.argv[1]), int(sys.argv[2])
loop, stats = DeadlineLoop(T, T // 2), LoopStats(T)
for k in range(n):
    late = loop.wait(lambda s: None, lambda: True)
    now = time.monotonic_ns()
    stats.sample(now, now, None, late)
s = stats.summary()
s["deadlines_skipped"] = loop.skipped
print(json.dumps(s))
"""

TOPIC_VARIANTS = [  # name, plant_sim overrides, controller overrides
    ("before (/clock, sim-time stamps, all every sample)", {"telemetry.sim_clock": True}, {}),
    ("lean default (wall-clock stamps, no /clock)", {}, {}),
    ("+ ground truth every 10th, no wrench", {"telemetry.truth_every": 10,
                                              "telemetry.wrench_every": 0}, {}),
    ("+ reference, controller/state every 10th", {"telemetry.truth_every": 10,
                                                  "telemetry.wrench_every": 0},
     {"telemetry_every": 10}),
]


def final_statistics(log: Path) -> dict:
    lines = [ln for ln in log.read_text().splitlines() if "final loop statistics" in ln]
    return json.loads(lines[-1].split("final loop statistics ", 1)[1]) if lines else {}


def script(code: str, *args) -> dict:
    return json.loads(subprocess.run([sys.executable, "-c", code, *map(str, args)],
                                     capture_output=True, text=True, check=True,
                                     cwd=REPO).stdout)


def header() -> None:
    print("| run | period error p50 / p99 / max [µs] | misses (> T/2) | skipped | "
          "compute p50 / p99 [µs] | state → command p50 / p99 [µs] | tracking |")
    print("| --- | --- | --- | --- | --- | --- | --- |")


def row(name: str, s: dict, tracking: str = "") -> None:
    n = s.get("samples", 0) or float("nan")
    print(f"| {name} | {s['jitter_p50_us']:.0f} / {s['jitter_p99_us']:.0f} / "
          f"{s['jitter_max_us']:.0f} | {s['deadline_misses'] / n:.3%} | "
          f"{int(s['deadlines_skipped'])} | {s['compute_p50_us']:.0f} / "
          f"{s['compute_p99_us']:.0f} | {s['latency_p50_us']:.0f} / {s['latency_p99_us']:.0f} | "
          f"{tracking} |", flush=True)


def with_values(scen, plant: dict, controller: dict, loop: dict | None = None):
    nodes = {**scen.nodes, "plant_sim": {**scen.nodes["plant_sim"], **plant},
             "controller": {**scen.nodes["controller"], **controller}}
    if loop is not None:
        nodes["control_loop"] = loop
    return validate(scen.path, nodes)


def rms(rec) -> float:
    return float(np.sqrt(np.mean((rec.q - rec.qd) ** 2)))


def tracking_vs_offline(scen, bag: Path, seconds: float) -> str:
    """The recorded run's RMS error next to the offline run's at the same samples, and the
    largest difference of the commands (0: the same run)."""
    rec = record_from_bag(bag)
    off = simulate(scen, seconds)
    k = np.rint(rec.t / off.period_s).astype(int)
    k = k[k < len(off.t)]
    du = float(np.abs(rec.u[:len(k)] - off.u[k]).max())
    offline = float(np.sqrt(np.mean((off.q[k] - off.qd[k]) ** 2)))
    return (f"RMS e {rms(rec):.4g} vs offline {offline:.4g} at {1 / rec.period_s:.0f} Hz; "
            f"max Δu {du:.3g}")


def run_one(name: str, scen, seconds: float, mode: str, record: bool, log_name: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        failure = ""
        try:
            run_processes(scen, Path(tmp), seconds, mode=mode, record=record)
        except ProcessRunError as err:
            failure = str(err).split("; ", 1)[-1]
        stats = final_statistics(Path(tmp) / "logs" / f"{log_name}.log")
        tracking = ""
        if record and not failure:
            try:
                tracking = tracking_vs_offline(scen, Path(tmp) / "bag", seconds)
            except (ValueError, ZeroDivisionError) as err:   # (a run stopped early)
                tracking = f"no comparison: {type(err).__name__}: {err}"
        if failure:
            tracking = f"FAILED: {failure[:160]}"
        if stats:
            row(name, stats, tracking)
        else:
            print(f"| {name} | no statistics | | | | | {tracking} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--only", default="floor,topic,inprocess,two_link")
    parser.add_argument("--priority", type=int, default=0, help="SCHED_FIFO priority of the "
                        "loops (0: normal scheduling)")
    parser.add_argument("--cpu", type=int, default=-1, help="pin the in-process loops to this "
                        "CPU and their telemetry process to the others (control_loop.cpu; -1: "
                        "not pinned)")
    parser.add_argument("--no-record", dest="record", action="store_false",
                        help="run the topic rows without the recorder (by default they record, "
                        "as robotctl run does)")
    args = parser.parse_args()
    only = set(args.only.split(","))
    # the overload guard off: the benchmark measures the loops over the whole run (the guard
    # would stop a run this machine's noise pushes past 5 % misses; it is tested on its own)
    rt = {"realtime.priority": args.priority, "realtime.max_consecutive_misses": 0,
          "realtime.max_miss_share": 1.0}
    load = os.getloadavg()
    loop_rt = {**rt, "cpu": args.cpu}
    print(f"{args.seconds:.0f} s per run, priority {args.priority}, in-process loops on CPU "
          f"{args.cpu if args.cpu >= 0 else 'any'}, {os.cpu_count()} CPUs, "
          f"load average {load[0]:.2f} / {load[1]:.2f} at the start, "
          f"{time.strftime('%Y-%m-%d %H:%M')}\n")
    header()
    if "floor" in only:
        for rate in (1000, 10000):
            T = 1_000_000_000 // rate
            n = round(args.seconds * rate)
            row(f"plain `time.sleep(T)` loop, {rate // 1000} kHz", script(PLAIN, T * 1e-9, n))
            row(f"floor: busy-wait deadline loop, no work, no I/O, {rate // 1000} kHz",
                script(FLOOR, T, n))
    config = REPO / "config"
    if "topic" in only:
        scara = load_scenario(config / "scara_smc.yaml")
        for name, plant, ctrl in TOPIC_VARIANTS:
            scen = with_values(scara, {**plant, **rt}, {**ctrl, **rt})
            run_one(f"topics, SCARA smc 1 kHz: {name}", scen, args.seconds, "realtime",
                    args.record, "plant_sim")
    if "inprocess" in only:
        for stem, label in (("scara_smc", "SCARA smc 1 kHz"),
                            ("flexible_absmc_blf_observer", "flexible link + observer 10 kHz"),
                            ("puma_fs_impedance", "PUMA FS impedance, motors, wall 10 kHz")):
            scen = with_values(load_scenario(config / f"{stem}.yaml"), {}, {}, loop_rt)
            run_one(f"in-process, {label}", scen, args.seconds, INPROCESS, True,
                    "control_loop")
    if "two_link" in only:
        two = load_scenario(config / "two_link_flexible_impedance.yaml")
        run_one("topics, two-link arm 1 kHz", with_values(two, rt, rt), args.seconds,
                "realtime", True, "plant_sim")
        run_one("topics, two-link arm 1 kHz, ground truth and controller telemetry every 10th",
                with_values(two, {**rt, "telemetry.truth_every": 10},
                            {**rt, "telemetry_every": 10}), args.seconds, "realtime", True,
                "plant_sim")
        run_one("in-process, two-link arm 1 kHz", with_values(two, {}, {}, loop_rt), args.seconds,
                INPROCESS, True, "control_loop")
    load = os.getloadavg()
    print(f"\nload average {load[0]:.2f} / {load[1]:.2f} at the end")


if __name__ == "__main__":
    main()
