"""The executor choice and the ``main()`` shape shared by every executable."""
from __future__ import annotations

import json
import signal
import sys
import threading
import time
from collections.abc import Callable

import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from robotctl_ros.errors import RobotctlError
from robotctl_ros.nodes.managed import ManagedNode
from robotctl_ros.paramfile import load_params_file
from robotctl_ros.params import ParameterError


def make_executor(context=None):
    """EventsExecutor: measured ~8x the round trips/s of SingleThreadedExecutor here
    (benchmarks/bench_foundation.py prints both)."""
    return EventsExecutor(context=context)


def check_params_files(argv: list[str]) -> None:
    """Every ``--params-file`` of the command line read as ``robotctl`` reads a scenario
    (:func:`robotctl_ros.paramfile.load_params_file`: at most 1 MiB, refused before it is
    parsed; no key given twice; lists of at most 10 000 values), before rcl parses it: rcl
    takes the last of two keys silently and takes seconds over a multi-megabyte file."""
    for i, arg in enumerate(argv[:-1]):
        if arg == "--params-file":
            load_params_file(argv[i + 1])


def run_node(factory: Callable[[], Node], args=None, graceful: bool = False) -> None:
    """Init rclpy, spin one node until SIGINT/SIGTERM or shutdown, tear down cleanly.

    SIGINT/SIGTERM only set a flag: the current callback finishes, the loop ends, then the node
    and the context are shut down (rclpy's own handler would invalidate the context under a
    callback that is publishing, which at 10 kHz happens nearly every time). ``graceful``: the
    node's ``finish(executor)`` runs first (the recorder drains in-flight messages before
    closing its bag).
    """
    stop = threading.Event()
    try:
        check_params_files(sys.argv if args is None else args)
    except ParameterError as err:
        print(f"[ERROR] {err}", file=sys.stderr, flush=True)
        raise SystemExit(1) from None
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    node = executor = None
    try:
        try:
            node = factory()
        except RobotctlError as err:
            # a one-line reason, no traceback: what was given is the user's to fix
            print(f"[ERROR] {err}", file=sys.stderr, flush=True)
            raise SystemExit(1) from None
        executor = make_executor()
        executor.add_node(node)

        def running() -> bool:
            return rclpy.ok() and not stop.is_set() and not getattr(node, "done", False)
        if getattr(node, "deadline_driven", False):
            # realtime plant: absolute deadlines; I/O serviced while waiting for the next one
            wait = node.deadline.wait
            while running():
                node.realtime_tick(wait(lambda s: executor.spin_once(timeout_sec=s),
                                        node.answered))
        else:
            # EventsExecutor.spin() of rclpy 7.1.6 never dispatched timers here (the plant's
            # lockstep watch and realtime tick); spin_once in a loop does.
            while running():
                executor.spin_once(timeout_sec=0.1)
        if stop.is_set() and graceful:
            node.finish(executor)
    except ExternalShutdownException:
        pass
    finally:
        if node is not None:
            if isinstance(node, ManagedNode) and rclpy.ok(context=node.context):
                node.on_exit()
            _final_statistics(node, executor)
            node.destroy_node()
        rclpy.try_shutdown()
    if getattr(node, "failure", ""):
        raise SystemExit(1)     # the node stopped on an error it logged (a diverged plant)


def _final_statistics(node: Node, executor) -> None:
    """Publish (and log, as one JSON line) the node's loop statistics once more before it goes,
    so a recorder still running gets the whole run's figures."""
    diagnostics = getattr(node, "diagnostics", None)
    if diagnostics is None or not rclpy.ok():
        return
    diagnostics.publish()
    node.get_logger().info("final loop statistics " + json.dumps(diagnostics.stats.summary()))
    diagnostics.pub.wait_for_all_acked(Duration(seconds=1.0))   # (the recorder has them)
    deadline = time.monotonic() + 0.2
    while executor is not None and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.02)
