"""Where a node's per-sample messages go besides its control path: to the recorder through a
shared-memory ring (:mod:`robotctl_ros.bag.handoff`, put by the node's compiled step), and onto
DDS only while a subscription is matched (``ros2 topic echo``, the live view, a recorder that
subscribes), its count asked ten times a second rather than per sample.
In the lockstep graph of one process the handover's :class:`~robotctl_ros.nodes.handover.Outlet`
plays this part."""
from __future__ import annotations

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from robotctl_ros.bag.contract import to_bag_qos
from robotctl_ros.bag.handoff import MessageRing
from robotctl_ros.nodes.handover import Handover, msgtype_of, publisher

#: how often a telemetry publisher asks whether a subscription is matched [s]
POLL_S = 0.1


class TelemetryPublisher:
    """A publisher that publishes only while a subscription is matched (the count asked every
    :data:`POLL_S` on the steady clock, not per sample: a subscriber matched a moment ago may
    miss the messages of that moment; the recorder never does, it takes them from the ring or
    subscribed before the run)."""

    def __init__(self, node: Node, msg_type, topic: str, qos, events=None):
        self.publisher = node.create_publisher(msg_type, topic, qos, event_callbacks=events)
        self.subscribers = self.publisher.get_subscription_count()
        self._timer = node.create_timer(POLL_S, self._poll,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _poll(self) -> None:
        try:
            self.subscribers = self.publisher.get_subscription_count()
        except Exception:   # noqa: BLE001 - (destroyed with its node's cleanup)
            self._timer.cancel()

    def publish(self, data) -> None:
        if self.subscribers:
            self.publisher.publish(data)

    def __getattr__(self, name: str):
        return getattr(self.publisher, name)


def telemetry_publisher(node: Node, handover: Handover | None, msg_type, topic: str, qos,
                        events=None):
    """A per-sample telemetry publisher: the handover's outlet in the lockstep graph, else a
    :class:`TelemetryPublisher`."""
    if handover is not None:
        return publisher(node, handover, msg_type, topic, qos, events)
    return TelemetryPublisher(node, msg_type, topic, qos, events)


def open_ring(node: Node, name: str, publishers: list) -> MessageRing | None:
    """The ring ``name`` (None for ""), its manifest declared from ``publishers`` (topic,
    type and offered QoS of each, in channel order)."""
    if not name:
        return None
    ring = MessageRing.attach(name)
    ring.declare([(p.topic_name, msgtype_of(p.msg_type), _qos_dict(p.qos_profile))
                  for p in publishers])
    node.get_logger().info(f"telemetry handed to the recorder through the ring {name}")
    return ring


def _qos_dict(profile) -> dict:
    """The offered QoS as the bag stores it (rosbag2's offered_qos_profiles fields)."""
    q = to_bag_qos(profile)
    return {"history": q.history.value, "depth": q.depth,
            "reliability": q.reliability.value, "durability": q.durability.value,
            "deadline": [q.deadline.sec, q.deadline.nsec],
            "lifespan": [q.lifespan.sec, q.lifespan.nsec], "liveliness": q.liveliness.value,
            "liveliness_lease_duration": [q.liveliness_lease_duration.sec,
                                          q.liveliness_lease_duration.nsec],
            "avoid_ros_namespace_conventions": q.avoid_ros_namespace_conventions}
