"""A node's loop statistics on ``/diagnostics`` (diagnostic_msgs/DiagnosticArray), at a low
rate on the steady clock. One DiagnosticStatus per loop: name ``<node>: <loop>``, level WARN
while any overrun has occurred, values = :data:`robotctl_ros.loopstats.KEYS` (µs, counts)."""
from __future__ import annotations

import math
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from robotctl_ros.loopstats import KEYS, LoopStats

TOPIC = "/diagnostics"


def now_ns() -> int:
    return time.monotonic_ns()


class LoopDiagnostics:
    def __init__(self, node: Node, loop: str, nominal_period_s: float, every_s: float = 1.0):
        self.node = node
        self.name = f"{node.get_name()}: {loop}"
        self.stats = LoopStats(round(nominal_period_s * 1e9))
        self.pub = node.create_publisher(DiagnosticArray, TOPIC, 10)
        node.create_timer(every_s, self.publish, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def publish(self) -> None:
        s = self.stats.summary()
        status = DiagnosticStatus()
        status.name = self.name
        status.hardware_id = self.node.get_name()
        status.level = DiagnosticStatus.WARN if s["overruns"] else DiagnosticStatus.OK
        status.message = (f"{int(s['overruns'])} overruns in {int(s['samples'])} samples"
                          if s["overruns"] else f"{int(s['samples'])} samples")
        status.values = [KeyValue(key=k, value="nan" if math.isnan(s[k]) else f"{s[k]:.3f}")
                         for k in KEYS]
        msg = DiagnosticArray()
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.status = [status]
        self.pub.publish(msg)
