"""Messages handed from node to node inside one process, beside DDS: what ``robotctl run``'s
lockstep graph (:mod:`robotctl_ros.nodes.inprocess`) uses so that a sample costs one DDS round
trip (``joint_states`` out, the command back) and not one DDS message per telemetry topic.

A :class:`Handover` joins the nodes spun in one process. Their per-sample publishers are
:class:`Outlet`\\ s: each message goes, as the same serialized bytes, to the in-process receivers
of its topic (the recorder's bag writer; for ``/clock`` the nodes' sim-time sources; the plant's
markers for ``reference``), and onto DDS only while a subscription outside those receivers is
matched (the controller's ``joint_states``, the plant's command, a ``ros2 topic echo``, the
live view...), so an outside subscriber gets every message from its match on, as over DDS. The
bag holds the same messages, stamps and per-sample order as when the recorder subscribes over
DDS; its log times are the recorder's clock at the handover (the sim time of the last
``/clock``, or the system clock), now deterministic under sim time. A topic the recorder takes
by handover it does not subscribe to: what another process publishes on it is not recorded
(in the lockstep graph nothing else may: a second commander stops the run).
"""
from __future__ import annotations

import struct
from collections.abc import Callable
from functools import partial

from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from rclpy.time import Time

CLOCK_TOPIC = "/clock"
#: how often an outlet asks whether a subscription outside the process is matched [s]
MATCHED_POLL_S = 0.1
#: Clock in CDR: the 4-byte encapsulation header, then int32 sec, uint32 nanosec
_CLOCK = struct.Struct("<iI")

#: (absolute topic name, message type, offered QoS profile) -> the raw-bytes receiver, or None
Claim = Callable[[str, str, object], Callable[[bytes], None] | None]


def msgtype_of(msg_type) -> str:
    """``pkg/msg/Name`` of a message class."""
    return f"{msg_type.__module__.split('.')[0]}/msg/{msg_type.__name__}"


class Outlet:
    """A publisher whose messages go to the in-process receivers of its topic: always to its
    sinks (the recorder, which does not subscribe to what it takes here), and to its shadows
    (callbacks behind a DDS subscription of a joined node) unless a subscription outside them
    is matched, in which case the message goes onto DDS instead and reaches the shadows
    there too (never twice). Anything else is the publisher's (``topic_name``,
    ``get_subscription_count``, ``wait_for_all_acked``...)."""

    def __init__(self, handover: Handover, publisher, node: Node):
        self._handover = handover
        self.publisher = publisher
        self.sinks, self.shadows = handover.receivers(publisher.topic_name)
        self._matched = publisher.get_subscription_count()
        node.create_timer(MATCHED_POLL_S, self._poll,
                          clock=RosClock(clock_type=ClockType.STEADY_TIME))

    def _poll(self) -> None:
        try:
            self._matched = self.publisher.get_subscription_count()
        except Exception:   # noqa: BLE001 - (destroyed with its node)
            self._matched = 0

    @property
    def matched(self) -> int:
        """Subscriptions matched (the count asked every :data:`MATCHED_POLL_S`)."""
        return self._matched

    @property
    def over_dds(self) -> bool:
        """Whether a matched subscription is not behind one of the shadows (the count asked
        every :data:`MATCHED_POLL_S`: a subscriber that matched a moment ago may miss that
        moment's messages; the in-process receivers never miss one, they get each message
        either way)."""
        return self._matched > len(self.shadows)

    def publish(self, data: bytes) -> None:
        for receive in self.sinks:
            receive(data)
        if self.over_dds:
            self.publisher.publish(data)
        else:
            for _sub, receive in self.shadows:
                receive(data)

    def __getattr__(self, name: str):
        return getattr(self.publisher, name)


class Handover:
    """The nodes of one process, their outlets and the in-process receivers per topic."""

    def __init__(self):
        self._receivers: dict[str, tuple[list, list]] = {}
        self._offered: dict[str, tuple[str, object]] = {}
        self._claim: Claim | None = None
        #: the time [ns] of the last ``/clock`` published in this process: what the joined
        #: nodes' sim-time clocks read
        self.clock_ns = 0
        self._time: Time | None = None
        self._outlets: list[Outlet] = []
        self.receivers(CLOCK_TOPIC)[0].append(self._tick)

    def refresh(self) -> None:
        """Every outlet asks now whether an outside subscription is matched (the graph's
        discovery complete: before the first sample)."""
        for outlet in self._outlets:
            outlet._poll()

    def _tick(self, data: bytes) -> None:
        sec, nanosec = _CLOCK.unpack_from(data, 4)
        self.clock_ns = sec * 1_000_000_000 + nanosec
        self._time = None

    def join(self, node: Node) -> None:
        """``node``'s sim time follows the ``/clock`` of this process by handover (its time
        source's subscription a shadow)."""
        for sub in node.subscriptions:
            if sub.topic_name == CLOCK_TOPIC:
                self.shadow(sub, partial(self._set_clock, node))

    def receivers(self, topic: str) -> tuple[list, list]:
        """The (live) lists of sinks and shadows of ``topic``."""
        return self._receivers.setdefault(topic, ([], []))

    def shadow(self, subscription, receive: Callable[[bytes], None]) -> None:
        """``receive`` (what ``subscription``, a raw one, calls) gets the topic's in-process
        messages by handover while nothing outside is subscribed."""
        name = subscription.topic_name
        self.receivers(name)[1].append((subscription, receive))

    def _set_clock(self, node: Node, _data: bytes) -> None:
        """What ``node``'s /clock subscription does with the message (:meth:`_tick` has read
        its time): the node's ROS clock set to it."""
        if self._time is None:               # (one Time for every joined node)
            self._time = Time(nanoseconds=self.clock_ns)
        node.get_clock().set_ros_time_override(self._time)

    def publisher(self, node: Node, msg_type, topic: str, qos,
                  event_callbacks: PublisherEventCallbacks | None = None) -> Outlet:
        """``node.create_publisher`` as an :class:`Outlet`."""
        outlet = Outlet(self, node.create_publisher(msg_type, topic, qos,
                                                    event_callbacks=event_callbacks), node)
        self._outlets.append(outlet)
        name = outlet.publisher.topic_name
        if name not in self._offered:
            self._offered[name] = (msgtype_of(msg_type), outlet.publisher.qos_profile)
            if self._claim is not None:
                self._offer(name)
        return outlet

    def recorder(self, claim: Claim) -> None:
        """The recorder: ``claim`` is asked for every topic offered, now and later; the
        receiver it returns is a sink of that topic."""
        self._claim = claim
        for name in list(self._offered):
            self._offer(name)

    def _offer(self, name: str) -> None:
        msgtype, qos = self._offered[name]
        receive = self._claim(name, msgtype, qos)
        if receive is not None:
            self.receivers(name)[0].append(receive)


def publisher(node: Node, handover: Handover | None, msg_type, topic: str, qos,
              event_callbacks: PublisherEventCallbacks | None = None):
    """A publisher, or an :class:`Outlet` of ``handover`` where the node has one."""
    if handover is None:
        return node.create_publisher(msg_type, topic, qos, event_callbacks=event_callbacks)
    return handover.publisher(node, msg_type, topic, qos, event_callbacks)
