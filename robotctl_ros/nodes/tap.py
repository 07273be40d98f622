"""Raw (serialized) subscriptions to a list of topics, each made once the topic has a publisher,
with the reliability its publishers offer (rosbag2's rule: reliable only if every publisher is,
so that every publisher matches); what the recorder and the live view listen with."""
from __future__ import annotations

import importlib
from collections.abc import Callable

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from robotctl_ros.bag.contract import CONTRACT_TOPICS

#: (absolute topic name, message type, publishers' QoS profiles) -> the raw-bytes callback
Sink = Callable[[str, str, list], Callable[[bytes], None]]


def message_class(msgtype: str):
    pkg, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


class TopicTap:
    def __init__(self, node: Node, topics, depth: int, sink: Sink, start: bool = True,
                 held: frozenset[str] = frozenset()):
        """``start``: poll now (else at the first timer tick, or the owner's :meth:`poll`);
        ``held``: topics (as given) not subscribed before :meth:`resume` (the owner may take
        them another way first, :meth:`take`)."""
        self.node, self.depth, self.sink = node, depth, sink
        self.pending = list(topics)
        self.subscriptions: dict[str, object] = {}
        self.held = set(held)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = node.create_timer(0.05, self.poll, clock=steady)
        if start:
            self.poll()

    def resume(self) -> None:
        """Subscribe to the held topics too from now on."""
        self.held = set()
        self.poll()

    @property
    def paused(self) -> bool:
        """Whether some topics are held."""
        return bool(self.held)

    def take(self, name: str) -> bool:
        """Whether the topic ``name`` (absolute) was pending: it is no longer (its messages
        come another way)."""
        for topic in self.pending:
            if self.node.resolve_topic_name(topic) == name:
                self.pending.remove(topic)
                return True
        return False

    def poll(self) -> None:
        """Subscribe to every pending topic that now has a publisher (but the held ones)."""
        node = self.node
        types = dict(node.get_topic_names_and_types())
        for topic in [t for t in self.pending if t not in self.held]:
            name = node.resolve_topic_name(topic)
            infos = node.get_publishers_info_by_topic(name)
            msgtype = CONTRACT_TOPICS.get(topic) or (types.get(name) or [None])[0]
            if msgtype is None or not infos:
                continue   # not published yet: polled again
            profiles = [i.qos_profile for i in infos]
            reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in profiles)
            qos = QoSProfile(depth=self.depth, reliability=ReliabilityPolicy.RELIABLE
                             if reliable else ReliabilityPolicy.BEST_EFFORT)
            self.subscriptions[name] = node.create_subscription(
                message_class(msgtype), name, self.sink(name, msgtype, profiles), qos, raw=True)
            self.pending.remove(topic)
        if not self.pending:
            self._timer.cancel()

    def connected(self) -> bool:
        """Every topic subscribed and matched to at least one publisher."""
        return not self.pending and all(
            self.node.count_publishers(name) > 0 for name in self.subscriptions)
