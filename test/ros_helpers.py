"""Bounded spinning helpers for tests that use DDS (never hang: every wait has a deadline)."""
from __future__ import annotations

import time
from collections.abc import Callable

import rclpy

from robotctl_ros.nodes.spin import make_executor


class RosHarness:
    """A private rclpy Context and executor; nodes added with :meth:`add` are torn down."""

    def __init__(self, args: list[str] | None = None):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, args=args)
        self.executor = make_executor(self.context)
        self.nodes = []

    def add(self, node):
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin_until(self, cond: Callable[[], bool], timeout_s: float = 10.0) -> bool:
        deadline = time.monotonic() + timeout_s
        while not cond():
            if time.monotonic() > deadline:
                return False
            self.executor.spin_once(timeout_sec=0.02)
        return True

    def spin_for(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.01)

    def close(self) -> None:
        self.executor.shutdown()
        for node in self.nodes:
            node.destroy_node()
        rclpy.try_shutdown(context=self.context)
