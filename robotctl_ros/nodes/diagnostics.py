"""A node's loop statistics on ``/diagnostics`` (diagnostic_msgs/DiagnosticArray), at a low
rate on the steady clock. One DiagnosticStatus per loop: name ``<node>: <loop>``, level WARN
while any overrun has occurred (ERROR while the node's ``status`` reports a fault), values =
:data:`robotctl_ros.loopstats.KEYS` (µs, counts), then the node's own status values (lifecycle
state, clock, refusals, time origin: see the node's ``status()``)."""
from __future__ import annotations

import math
import time
from collections.abc import Callable

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from robotctl_ros.loopstats import KEYS, LoopStats
from robotctl_ros.realtime import setup_realtime

TOPIC = "/diagnostics"
#: status keys whose value, when the test holds, makes the level ERROR
FAULTS = {"clock": lambda v: v == "missing", "failure": lambda v: v != "none",
          "limit_stop": lambda v: v != "none"}


def now_ns() -> int:
    return time.monotonic_ns()


def set_up_realtime(node: Node, params) -> None:
    """Request the process's real-time setup (:func:`robotctl_ros.realtime.setup_realtime`) and
    log what was granted (info) or refused (warning)."""
    for line in setup_realtime(params):
        (node.get_logger().warning if "refused" in line else node.get_logger().info)(line)


class LoopDiagnostics:
    def __init__(self, node: Node, loop: str, nominal_period_s: float, every_s: float = 1.0,
                 status: Callable[[], dict[str, str]] | None = None):
        self.node = node
        self.name = f"{node.get_name()}: {loop}"
        self.stats = LoopStats(round(nominal_period_s * 1e9))
        self.status = status
        self.pub = node.create_publisher(DiagnosticArray, TOPIC, 10)
        node.create_timer(every_s, self.publish, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def publish(self) -> None:
        s = self.stats.summary()
        extra = self.status() if self.status is not None else {}
        status = DiagnosticStatus()
        status.name = self.name
        status.hardware_id = self.node.get_name()
        faults = [f"{k} {v}" for k, v in extra.items() if k in FAULTS and FAULTS[k](v)]
        status.level = (DiagnosticStatus.ERROR if faults else
                        DiagnosticStatus.WARN if s["overruns"] else DiagnosticStatus.OK)
        status.message = (f"{int(s['overruns'])} overruns in {int(s['samples'])} samples"
                          if s["overruns"] else f"{int(s['samples'])} samples")
        if faults:
            status.message += "; " + ", ".join(faults)
        status.values = [KeyValue(key=k, value="nan" if math.isnan(s[k]) else f"{s[k]:.3f}")
                         for k in KEYS] + [KeyValue(key=k, value=v) for k, v in extra.items()]
        msg = DiagnosticArray()
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.status = [status]
        self.pub.publish(msg)
