"""The recorder node: serialized messages of a topic list into a rosbag2 MCAP bag.

Subscribes without deserialising (``raw=True``) to every topic of the contract by default,
each once it has a publisher and with the reliability its publishers offer (rosbag2's rule),
logs each message at its reception time on the node clock (sim time under ``use_sim_time``),
stores the QoS the publishers offer, flushes closed chunks every ``flush_period_s``, and on
SIGINT/SIGTERM drains what is still in flight before writing the bag's summary and
metadata.yaml. After a SIGKILL, ``robotctl bag recover DIR`` rebuilds the bag.
"""
from __future__ import annotations

import importlib
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from robotctl_ros.bag.contract import CONTRACT_TOPICS, to_bag_qos
from robotctl_ros.bag.recording import RecorderParams
from robotctl_ros.bag.writer import BagWriter
from robotctl_ros.nodes.ros_params import declare_validated, override_values
from robotctl_ros.params import ParameterError, build, reject_unknown
from robotctl_ros.scenario import RECORDER_NODE, ROS_BUILTIN

DRAIN_MAX_S = 5.0


def message_class(msgtype: str):
    pkg, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


class RecorderNode(Node):
    def __init__(self, **node_kwargs):
        node_kwargs.setdefault("node_name", RECORDER_NODE)
        super().__init__(**node_kwargs)
        flat = override_values(self)
        used: set[str] = set()
        try:
            self.params = build(RecorderParams, flat, "", used)
            reject_unknown(flat, used, "", ROS_BUILTIN)
        except ParameterError as err:
            raise err.under(self.get_name() + ".") from None
        declare_validated(self, self.params)
        self.bag = BagWriter(self.params.output)
        self.last_message = time.monotonic()
        self._closed = False
        self._pending = list(self.params.topics)
        self._subs = {}
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(self.params.flush_period_s, self.bag.flush, clock=steady)
        self._pending_timer = self.create_timer(0.05, self._subscribe_pending, clock=steady)
        self._subscribe_pending()
        self.get_logger().info(f"recording {list(self.params.topics)} to {self.bag.path}")

    @property
    def counts(self) -> dict[str, int]:
        return self.bag.counts

    def _subscribe_pending(self) -> None:
        """Subscribe to every topic that now has a publisher, as rosbag2 does: reliably if
        every publisher offers reliable delivery, else best effort (a driver's sensor-data
        joint_states), so that every publisher matches."""
        types = dict(self.get_topic_names_and_types())
        for topic in list(self._pending):
            name = self.resolve_topic_name(topic)
            infos = self.get_publishers_info_by_topic(name)
            msgtype = CONTRACT_TOPICS.get(topic) or (types.get(name) or [None])[0]
            if msgtype is None or not infos:
                continue  # not published yet: retried by the timer
            offered = [to_bag_qos(i.qos_profile) for i in infos]
            self.bag.add_topic(name, msgtype, offered)
            reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE
                           for i in infos)
            qos = QoSProfile(depth=self.params.depth, reliability=ReliabilityPolicy.RELIABLE
                             if reliable else ReliabilityPolicy.BEST_EFFORT)
            self._subs[name] = self.create_subscription(
                message_class(msgtype), name, self._writer_for(name), qos, raw=True)
            self._pending.remove(topic)
        if not self._pending:
            self._pending_timer.cancel()

    def _writer_for(self, name: str):
        write, clock = self.bag.write, self.get_clock()

        def on_message(raw: bytes) -> None:
            self.last_message = time.monotonic()
            write(name, clock.now().nanoseconds, raw)
        return on_message

    def connected(self) -> bool:
        """Every topic subscribed and matched to at least one publisher."""
        return not self._pending and all(
            self.count_publishers(name) > 0 for name in self._subs)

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
            self.bag.close()
            self.get_logger().info(f"bag {self.bag.path} closed: {self.bag.counts}")

    def destroy_node(self) -> None:
        self.close()
        super().destroy_node()
