"""How often the one-commander lock catches a second publisher, by when it starts.

    python benchmarks/bench_commander.py [--runs 20] [--seconds 1.0]

A realtime plant (the SCARA at 1 kHz, wall clock), its controller and a rogue node flooding
``commands/effort`` at 2 kHz with a constant command, in one process (one executor, as the
tests run them), the rogue started before the controller (0.3 s), with it, or after the plant's
first sample (0.3 s). Per order and run: whether the plant stopped naming a second publisher or
two senders, and how long after the rogue's publisher was created. Printed per order: caught
of runs, the time to catch (p50 / max), and what the plant said first. The 1-minute load average is
printed before and after. (Issue 40's race: the lock decides by the graph and by counting
commands per state, not per message, for want of each message's sender; docs/benchmarks.md.)
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np
from common import REPO

sys.path.insert(0, str(REPO / "test"))

from rclpy.node import Node  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from robotctl_ros.nodes.controller_node import ControllerNode  # noqa: E402
from robotctl_ros.nodes.plant_node import PlantNode  # noqa: E402

ARGS = ("-p", "plant_sim:mode:=realtime", "-p", "use_sim_time:=false",
        "-p", "plant_sim:realtime.max_consecutive_misses:=0",
        "-p", "plant_sim:realtime.max_miss_share:=1.0")


def _rogue(h, born: list):
    node = h.add(Node("rogue", context=h.context))
    pub = node.create_publisher(Float64MultiArray, "commands/effort", 10)
    msg = Float64MultiArray(data=[5.0, 5.0, 5.0])
    born.append(time.monotonic())
    node.create_timer(0.0005, lambda: pub.publish(msg))


def run_once(order: str, seconds: float) -> tuple[bool, float, str]:
    """(caught, seconds from the rogue's publisher's creation to the stop, what the plant
    said)."""
    from ros_helpers import RosHarness
    h = RosHarness(["--ros-args", "--params-file", str(REPO / "config" / "scara_smc.yaml"),
                    *ARGS])
    born: list[float] = []
    try:
        plant = h.add(PlantNode(context=h.context))
        if order == "before":
            _rogue(h, born)
            h.spin_for(0.3)
        elif order == "with":
            _rogue(h, born)
        h.add(ControllerNode("smc", context=h.context))
        h.spin_until(lambda: plant.started, 10.0)
        if order == "after":
            h.spin_for(0.3)
            _rogue(h, born)
        h.spin_until(lambda: plant.done, seconds)
        stopped_at = time.monotonic()
        said = plant.failure
        caught = "second command publisher" in said or "two senders" in said
        return caught, (stopped_at - born[0]) if caught else float("nan"), said
    finally:
        h.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--seconds", type=float, default=1.0)
    args = ap.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    print("| rogue starts | caught | to catch p50 / max [s] | first said |\n"
          "| --- | --- | --- | --- |")
    for order in ("before", "with", "after"):
        results = [run_once(order, args.seconds) for _ in range(args.runs)]
        times = [t for c, t, _ in results if c]
        caught = sum(c for c, _, _ in results)
        said = next((s for _, _, s in results if s), "(nothing: the run went on)")
        spans = (f"{np.median(times):.3f} / {max(times):.3f}" if times else "-")
        print(f"| {order} | {caught} of {args.runs} | {spans} | {said[:90]} |")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
