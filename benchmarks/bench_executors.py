"""Which rclpy executor and threading wakes a 1 kHz loop most precisely: a node's 1 ms timer
(steady clock) under SingleThreadedExecutor, MultiThreadedExecutor (2 threads) and
EventsExecutor, each spun as the nodes spin (``spin_once`` in a loop; ``spin()`` for the
multithreaded one), next to the plant's DeadlineLoop (sleep/service, then busy-wait the last
``spin_us`` = 0, 200, 500, 1000 µs) with an idle EventsExecutor serviced while waiting. No
other load; one run, one machine.

    python benchmarks/bench_executors.py [--seconds 10] [--only spin_once]

Printed: p50 / p99 / max |period - 1 ms| [µs] and the share of periods > 1.5 ms; then what
one ``spin_once`` costs with nothing to do (a node with one raw subscription and one timer),
timeout 0, 20 and 50 µs, p50 / p99 / p99.9 [µs]: what a plant servicing its I/O between
deadlines spends at least per call (at 10 kHz the period is 100 µs).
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


def spin_once_cost(make_executor, timeout_s: float, calls: int = 20000) -> tuple[float, ...]:
    """p50 / p99 / p99.9 of one idle ``spin_once(timeout_s)`` [µs]."""
    from std_msgs.msg import Float64MultiArray
    context = rclpy.Context()
    rclpy.init(context=context)
    node = Node("spin_once_cost", context=context)
    node.create_subscription(Float64MultiArray, "spin_once_cost", lambda _m: None, 10, raw=True)
    node.create_timer(0.1, lambda: None, clock=Clock(clock_type=ClockType.STEADY_TIME))
    executor = make_executor(context)
    executor.add_node(node)
    took = np.empty(calls)
    for i in range(calls):
        t0 = time.perf_counter_ns()
        executor.spin_once(timeout_sec=timeout_s)
        took[i] = time.perf_counter_ns() - t0
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown(context=context)
    return tuple(np.percentile(took, (50, 99, 99.9)) / 1000)


def spin_once_rows() -> None:
    print(f"\n{'idle spin_once(timeout)':<34}{'p50 µs':>9}{'p99 µs':>9}{'p99.9 µs':>10}")
    for name, make in (("EventsExecutor", lambda c: EventsExecutor(context=c)),
                       ("SingleThreadedExecutor", lambda c: SingleThreadedExecutor(context=c))):
        for timeout_us in (0, 20, 50):
            p50, p99, p999 = spin_once_cost(make, timeout_us * 1e-6)
            print(f"{f'{name}, {timeout_us} µs':<34}{p50:>9.1f}{p99:>9.1f}{p999:>10.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--only", default="", help="spin_once: only the spin_once rows")
    args = parser.parse_args()
    if args.only == "spin_once":
        spin_once_rows()
        return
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
    spin_once_rows()


if __name__ == "__main__":
    main()
