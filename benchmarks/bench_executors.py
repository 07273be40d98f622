"""Which rclpy executor and threading wakes a 1 kHz loop most precisely: a node's 1 ms timer
(steady clock) under SingleThreadedExecutor, MultiThreadedExecutor (2 threads) and
EventsExecutor, each spun as the nodes spin (``spin_once`` in a loop; ``spin()`` for the
multithreaded one), next to the plant's DeadlineLoop (sleep/service, then busy-wait the last
``spin_us`` = 0, 200, 500, 1000 µs) with an idle EventsExecutor serviced while waiting. No
other load; one run, one machine.

    python benchmarks/bench_executors.py [--seconds 10]

Printed: p50 / p99 / max |period - 1 ms| [µs] and the share of periods > 1.5 ms.
"""
from __future__ import annotations

import argparse
import threading
import time

import numpy as np
import rclpy
from common import REPO  # noqa: F401  (puts the repo on sys.path, isolates DDS)
from rclpy.clock import Clock, ClockType
from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node

from robotctl_ros.realtime import DeadlineLoop

PERIOD_S = 1e-3


def summary(stamps: list[int]) -> tuple[float, ...]:
    err = np.abs(np.diff(np.array(stamps)) - PERIOD_S * 1e9) / 1e3
    return (float(np.percentile(err, 50)), float(np.percentile(err, 99)), float(err.max()),
            float(np.mean(err > PERIOD_S * 1e6 / 2)))


def timer_run(make_executor, seconds: float, threaded: bool) -> tuple[float, ...]:
    context = rclpy.Context()
    rclpy.init(context=context)
    node = Node("bench_timer", context=context)
    stamps: list[int] = []
    node.create_timer(PERIOD_S, lambda: stamps.append(time.monotonic_ns()),
                      clock=Clock(clock_type=ClockType.STEADY_TIME))
    executor = make_executor(context)
    executor.add_node(node)
    try:
        end = time.monotonic() + seconds
        if threaded:
            thread = threading.Thread(target=executor.spin, daemon=True)
            thread.start()
            while time.monotonic() < end:
                time.sleep(0.05)
        else:
            while time.monotonic() < end:
                executor.spin_once(timeout_sec=0.1)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    return summary(stamps)


def deadline_run(seconds: float, spin_us: float) -> tuple[float, ...]:
    context = rclpy.Context()
    rclpy.init(context=context)
    node = Node("bench_deadline", context=context)
    executor = EventsExecutor(context=context)
    executor.add_node(node)
    loop = DeadlineLoop(round(PERIOD_S * 1e9), round(spin_us * 1000))
    stamps: list[int] = []
    try:
        for _ in range(round(seconds / PERIOD_S)):
            loop.wait(lambda s: executor.spin_once(timeout_sec=s))
            stamps.append(time.monotonic_ns())
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    return summary(stamps)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    args = parser.parse_args()
    runs = {
        "timer, SingleThreadedExecutor": lambda: timer_run(
            lambda c: SingleThreadedExecutor(context=c), args.seconds, False),
        "timer, MultiThreadedExecutor(2)": lambda: timer_run(
            lambda c: MultiThreadedExecutor(2, context=c), args.seconds, True),
        "timer, EventsExecutor": lambda: timer_run(
            lambda c: EventsExecutor(context=c), args.seconds, False),
        **{f"DeadlineLoop + Events, spin {us} µs": (
            lambda us=us: deadline_run(args.seconds, us)) for us in (0, 200, 500, 1000)},
    }
    print(f"{'1 kHz loop':<34}{'p50 µs':>9}{'p99 µs':>9}{'max µs':>10}{'> T/2':>9}")
    for name, run in runs.items():
        p50, p99, mx, late = run()
        print(f"{name:<34}{p50:>9.0f}{p99:>9.0f}{mx:>10.0f}{late:>9.2%}")


if __name__ == "__main__":
    main()
