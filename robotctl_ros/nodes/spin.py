"""The executor choice and the ``main()`` shape shared by every executable."""
from __future__ import annotations

from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node


def make_executor(context=None):
    """EventsExecutor: measured ~8x the round trips/s of SingleThreadedExecutor here
    (benchmarks/bench_foundation.py prints both)."""
    return EventsExecutor(context=context)


def run_node(factory: Callable[[], Node], args=None) -> None:
    """Init rclpy, spin one node until Ctrl-C or shutdown, tear everything down cleanly."""
    rclpy.init(args=args)
    node = None
    try:
        node = factory()
        executor = make_executor()
        executor.add_node(node)
        # EventsExecutor.spin() of rclpy 7.1.6 never dispatched timers here (the plant's
        # lockstep watch and realtime tick); spin_once in a loop does, and a SIGINT still ends
        # it through ExternalShutdownException.
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
