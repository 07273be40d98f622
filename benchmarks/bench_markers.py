"""robot_markers cost: per frame for each arm, amortised per sample at the default 30 frames
per second of sample time, and what it adds to whole runs (offline with its bag, and lockstep
over ROS): markers off, the plant's reference subscription alone, and 30 frames/s, alternating
in the same run of this script.

    python benchmarks/bench_markers.py [--duration 2.0] [--repeat 4]
"""
from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from common import REPO  # (puts the repo on sys.path, isolates DDS)

from robotctl_ros.bag.writer import BagWriter
from robotctl_ros.nodes.inprocess import run_lockstep
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario, with_overrides
from robotctl_ros.visual.markers import RobotScene

SCENARIOS = ("scara_rbfnn_fsmc", "planar_afismc", "flexible_absmc_blf_observer",
             "puma_fs_impedance", "two_link_flexible_impedance")


def per_frame_us(name: str, frames: int = 300) -> tuple[float, int]:
    scen = load_scenario(REPO / "config" / f"{name}.yaml")
    sim, plant = scen.plant()
    loop = scen.controller()
    scene = RobotScene(plant, sim.markers, round(sim.period_s * 1e9))
    x, w = plant.initial_state(), plant.wrench(0.0, plant.initial_state())
    ref = (loop.reference_names, loop.reference.sample(0.0).q)
    t0 = time.perf_counter()
    for k in range(frames):
        scene.frame(k, x[:plant.n], w, ref)
    return (time.perf_counter() - t0) / frames * 1e6, scene.every


def run_seconds(name: str, duration: float, rate_hz: float, ros: bool) -> float:
    scen = with_overrides(load_scenario(REPO / "config" / f"{name}.yaml"), "plant_sim",
                          {"markers.rate_hz": rate_hz})
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        if ros:
            run_lockstep(scen, Path(tmp) / "bag", duration, timeout_s=600.0)
        else:
            writer = BagWriter(Path(tmp) / "bag")
            simulate(scen, duration, bag=writer)
            writer.close()
        return time.perf_counter() - t0


#: markers off; on but (almost) never due (the plant's reference subscription alone); on
VARIANTS = {"off": 0.0, "subscribed only": 0.001, "30 frames/s": 30.0}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--repeat", type=int, default=4)
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f} (2 cores)")
    print(f"{'scenario':32s} {'µs/frame':>9s} {'samples/frame':>14s} {'µs/sample':>10s}")
    for name in SCENARIOS:
        us, every = per_frame_us(name)
        print(f"{name:32s} {us:9.0f} {every:14d} {us / every:10.2f}")
    n = round(args.duration / 1e-3)
    for ros in (False, True):
        times: dict[str, list[float]] = {v: [] for v in VARIANTS}
        for _ in range(args.repeat):          # alternating, median of each: load drifts
            for variant, rate in VARIANTS.items():
                times[variant].append(run_seconds("scara_rbfnn_fsmc", args.duration, rate, ros)
                                      / n * 1e6)
        label = "lockstep over ROS" if ros else "offline with bag"
        print(f"SCARA {args.duration:g} s {label}, µs/sample, median (range) of "
              f"{args.repeat}: " + "; ".join(
                  f"{v} {statistics.median(t):.1f} ({min(t):.0f}-{max(t):.0f})"
                  for v, t in times.items()))


if __name__ == "__main__":
    main()
