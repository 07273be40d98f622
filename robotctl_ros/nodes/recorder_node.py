"""The recorder node: serialized messages of a topic list into a rosbag2 MCAP bag.

Subscribes without deserialising (``raw=True``) to every topic of the contract by default,
each once it has a publisher and with the reliability its publishers offer (rosbag2's rule),
logs each message at its reception time on the node clock (sim time under ``use_sim_time``),
stores the QoS the publishers offer, flushes closed chunks every ``flush_period_s``, and on
SIGINT/SIGTERM drains what is still in flight before writing the bag's summary and
metadata.yaml. After a SIGKILL, ``robotctl bag recover DIR`` rebuilds the bag.
"""
from __future__ import annotations

import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from robotctl_ros.bag.contract import to_bag_qos
from robotctl_ros.bag.recording import RecorderParams
from robotctl_ros.bag.writer import BagWriter
from robotctl_ros.nodes.handover import Handover
from robotctl_ros.nodes.ros_params import node_params
from robotctl_ros.nodes.tap import TopicTap
from robotctl_ros.scenario import RECORDER_NODE

DRAIN_MAX_S = 5.0


class RecorderNode(Node):
    def __init__(self, handover: Handover | None = None, **node_kwargs):
        """``handover``: the in-process graph (:mod:`robotctl_ros.nodes.handover`) whose
        topics are taken from it rather than subscribed to."""
        node_kwargs.setdefault("node_name", RECORDER_NODE)
        super().__init__(**node_kwargs)
        self.params = node_params(self, RecorderParams)
        self.bag = BagWriter(self.params.output)
        self.last_message = time.monotonic()
        self._closed = False
        self.failure = ""      # why recording stopped (the process then exits 1)
        self.lost = 0
        #: whether the node clock is on sim time (read again at each flush)
        self._sim_time = self.get_clock().ros_time_is_active
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(self.params.flush_period_s, self._flush, clock=steady)
        self.tap = TopicTap(self, self.params.topics, self.params.depth, self._writer_for,
                            start=handover is None)
        self.handover = handover
        if handover is not None:
            handover.join(self)
            handover.recorder(self._claim)
            self.tap.poll()
        self.get_logger().info(f"recording {list(self.params.topics)} to {self.bag.path}")

    def _flush(self) -> None:
        self._sim_time = self.get_clock().ros_time_is_active
        self.bag.flush()

    @property
    def counts(self) -> dict[str, int]:
        return self.bag.counts

    def _writer_for(self, name: str, msgtype: str, profiles: list, now_ns=None):
        """The callback writing ``name``'s messages at their reception time (``now_ns()``,
        default the node clock's; by handover the same time read without building an rclpy
        Time: the process's last /clock under sim time, else the system clock)."""
        self.bag.add_topic(name, msgtype, [to_bag_qos(p) for p in profiles])
        write, clock = self.bag.write, self.get_clock()
        if now_ns is None:
            def now_ns() -> int:    # (the system clock read without an rclpy Time off sim time)
                return clock.now().nanoseconds if self._sim_time else time.time_ns()

        def on_message(raw: bytes) -> None:
            self.last_message = time.monotonic()
            if self.failure:
                self.lost += 1
                return
            try:
                write(name, now_ns(), raw)
            except OSError as err:           # a full disk, a vanished directory
                self.failure = (f"bag {self.bag.path}: writing failed ({err}); messages from "
                                f"now on are counted as lost; what was flushed is kept "
                                f"(robotctl bag recover {self.bag.path})")
                self.lost += 1
                self.get_logger().error(self.failure)
        return on_message

    def _claim(self, name: str, msgtype: str, qos):
        """A topic offered in process: recorded from the handover if the tap has not
        subscribed to it yet."""
        if not self.tap.take(name):
            return None
        handover = self.handover          # (on sim time its clock is the process's /clock)
        return self._writer_for(name, msgtype, [qos],
                                (lambda: handover.clock_ns) if self._sim_time else None)

    def connected(self) -> bool:
        """Every topic subscribed and matched to at least one publisher."""
        return self.tap.connected()

    def finish(self, executor) -> None:
        """Drain in-flight messages (until ``drain_s`` of quiet, at most 5 s), close the bag."""
        end = time.monotonic() + DRAIN_MAX_S
        while time.monotonic() < end and time.monotonic() - self.last_message < \
                self.params.drain_s:
            executor.spin_once(timeout_sec=0.02)
        self.close()

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            try:
                self.bag.close()
            except OSError as err:
                self.failure = self.failure or f"bag {self.bag.path}: closing failed ({err})"
                self.get_logger().error(f"{self.failure}; {self.lost} messages lost")
                return
            self.get_logger().info(f"bag {self.bag.path} closed: {self.bag.counts}"
                                   + (f"; {self.lost} messages lost" if self.lost else ""))

    def destroy_node(self) -> None:
        self.close()
        super().destroy_node()
