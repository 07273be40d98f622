"""The recorder node: serialized messages of a topic list into a rosbag2 MCAP bag.

Subscribes without deserialising (``raw=True``) to every topic of the contract by default,
each once it has a publisher and with the reliability its publishers offer (rosbag2's rule),
logs each message at its reception time on the node clock (sim time under ``use_sim_time``),
stores the QoS the publishers offer, flushes closed chunks every ``flush_period_s``, and on
SIGINT/SIGTERM drains what is still in flight before writing the bag's summary and
metadata.yaml. After a SIGKILL, ``robotctl bag recover DIR`` rebuilds the bag.

The per-sample topics of a run with one process per node come through the nodes' shared-memory
rings instead (``rings``, :mod:`robotctl_ros.bag.handoff`): taken every ``take_period_s``, logged
at the writer's handover time, no DDS message and no callback per sample; records a full ring
dropped are counted and make the recording a failure.
"""
from __future__ import annotations

import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from robotctl_ros.bag.contract import PER_SAMPLE_TOPICS, qos_from_dict, to_bag_qos
from robotctl_ros.bag.handoff import MessageRing, RingError
from robotctl_ros.bag.recording import RecorderParams
from robotctl_ros.bag.writer import BagWriter
from robotctl_ros.nodes.frames import FrameDrawer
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
        #: messages taken by handover, not yet written (:meth:`_write_handed`)
        self._handed: list[tuple[str, int, bytes]] = []
        #: whether the node clock is on sim time (read again at each flush)
        self._sim_time = self.get_clock().ros_time_is_active
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(self.params.flush_period_s, self._flush, clock=steady)
        self.tap = TopicTap(self, self.params.topics, self.params.depth, self._writer_for,
                            start=handover is None,
                            held=PER_SAMPLE_TOPICS if self.params.rings else frozenset())
        self.handover = handover
        if handover is not None:
            handover.join(self)
            handover.recorder(self._claim)
            self.tap.poll()
        self.rings = RingIntake(self, self.params.rings)
        self.get_logger().info(f"recording {list(self.params.topics)} to {self.bag.path}")

    def _flush(self) -> None:
        self._sim_time = self.get_clock().ros_time_is_active
        self._write_handed()
        self.bag.flush()

    def _write_handed(self) -> None:
        """The messages taken by handover since the last flush, into the bag in the order
        they were taken."""
        records = self._handed.copy()       # (the same list stays the handover's)
        self._handed.clear()
        if not records or self.failure:
            self.lost += len(records) if self.failure else 0
            return
        try:
            self.bag.write_batch(records)
        except OSError as err:           # a full disk, a vanished directory
            self.failure = (f"bag {self.bag.path}: writing failed ({err}); messages from "
                            f"now on are counted as lost; what was flushed is kept "
                            f"(robotctl bag recover {self.bag.path})")
            self.lost += len(records)
            self.get_logger().error(self.failure)

    @property
    def counts(self) -> dict[str, int]:
        """Messages recorded per topic (those taken by handover and not yet written too)."""
        pending: dict[str, int] = {}
        for name, _, _ in self._handed:
            pending[name] = pending.get(name, 0) + 1
        return {t: c + pending.get(t, 0) for t, c in self.bag.counts.items()}

    def _writer_for(self, name: str, msgtype: str, profiles: list, now_ns=None):
        """The callback writing ``name``'s messages at their reception time (``now_ns()``,
        default the node clock's; by handover the same time read without building an rclpy
        Time: the process's last /clock under sim time, else the system clock)."""
        self.bag.add_topic(name, msgtype, [to_bag_qos(p) for p in profiles])
        clock = self.get_clock()
        if now_ns is None:
            def now_ns() -> int:    # (the system clock read without an rclpy Time off sim time)
                return clock.now().nanoseconds if self._sim_time else time.time_ns()

        def on_message(raw: bytes) -> None:
            self.last_message = time.monotonic()
            self.record(name, now_ns(), raw)
        return on_message

    def _claim(self, name: str, msgtype: str, qos):
        """A topic offered in process: recorded from the handover if the tap has not
        subscribed to it yet; its messages collected (a list append in the publishing call)
        and written at each flush (:meth:`_write_handed`)."""
        if not self.tap.take(name):
            return None
        self.bag.add_topic(name, msgtype, [to_bag_qos(qos)])
        handover, handed = self.handover, self._handed
        sim_time = self._sim_time        # (on sim time its clock is the process's /clock)

        def on_message(raw: bytes) -> None:
            handed.append((name, handover.clock_ns if sim_time else time.time_ns(), raw))
        return on_message

    def connected(self) -> bool:
        """Every topic subscribed and matched to at least one publisher."""
        return self.tap.connected()

    def record(self, name: str, t_ns: int, data) -> None:
        """One message into the bag (a failure to write is said once, then counted lost)."""
        if self.failure:
            self.lost += 1
            return
        try:
            self.bag.write(name, t_ns, data)
        except OSError as err:           # a full disk, a vanished directory
            self.failure = (f"bag {self.bag.path}: writing failed ({err}); messages from "
                            f"now on are counted as lost; what was flushed is kept "
                            f"(robotctl bag recover {self.bag.path})")
            self.lost += 1
            self.get_logger().error(self.failure)

    def finish(self, executor) -> None:
        """Drain in-flight messages (until ``drain_s`` of quiet, at most 5 s), close the bag."""
        end = time.monotonic() + DRAIN_MAX_S
        while time.monotonic() < end and time.monotonic() - self.last_message < \
                self.params.drain_s:
            executor.spin_once(timeout_sec=0.02)
        self.rings.take()
        self.close()

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self.rings.close()
            self._write_handed()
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


class RingIntake:
    """The recorder's side of the nodes' rings (:mod:`robotctl_ros.bag.handoff`): each ring
    attached, its topics taken from the DDS tap once its writer has declared them, its records
    written to the bag every ``take_period_s`` in log-time order."""

    def __init__(self, recorder: RecorderNode, names: tuple[str, ...]):
        self.recorder = recorder
        self.pending = list(names)
        self.rings: list[tuple[MessageRing, list[str]]] = []
        self.lost = 0
        self.frames = None
        if names and recorder.params.scenario:
            self.frames = FrameDrawer(recorder, recorder.params.scenario, recorder.record)
            if self.frames.enabled:
                recorder.tap.take(self.frames.topic()[0])
                recorder.bag.add_topic(*self.frames.topic()[:2], [self.frames.topic()[2]])
        if names:
            steady = Clock(clock_type=ClockType.STEADY_TIME)
            recorder.create_timer(recorder.params.take_period_s, self.take, clock=steady)
            self._attach()

    def _attach(self) -> None:
        """Attach every ring whose writer has declared its topics (tried again each take);
        a ring is marked ready once the tap has subscribed everything else."""
        rec = self.recorder
        for name in list(self.pending):
            try:
                ring = MessageRing.attach(name)
            except RingError as err:
                rec.get_logger().error(str(err))
                self.pending.remove(name)
                continue
            topics = ring.manifest()
            if topics is None:
                ring.release()
                continue
            for topic, msgtype, qos in topics:
                rec.tap.take(topic)
                rec.bag.add_topic(topic, msgtype, [qos_from_dict(qos)])
            self.rings.append((ring, [t for t, _, _ in topics]))
            self.pending.remove(name)
        if not self.pending and rec.tap.paused:   # (the rings' topics taken: the rest by DDS)
            rec.tap.resume()
        if not rec.tap.pending:
            for ring, _ in self.rings:
                ring.set_ready()

    def take(self) -> None:
        """The records written since the last take, into the bag in log-time order."""
        if self.pending or any(not ring.ready for ring, _ in self.rings):
            self._attach()
        records = []
        for ring, topics in self.rings:
            records += [(t, topics[c], data) for c, t, data in ring.take()]
        if records:
            self.recorder.last_message = time.monotonic()
        records.sort(key=lambda r: r[0])
        for t, topic, data in records:
            self.recorder.record(topic, t, data)
            if self.frames is not None:
                self.frames.take(topic, t, data)

    def close(self) -> None:
        """The last records taken; records a full ring dropped make the recording a failure."""
        self.take()
        if self.frames is not None:
            self.frames.flush()
        for ring, _ in self.rings:
            self.lost += ring.lost
            ring.release()
        self.rings = []
        if self.lost:
            rec = self.recorder
            rec.failure = rec.failure or (f"{self.lost} messages dropped by full telemetry "
                                          f"rings: the recorder did not keep up")
            rec.get_logger().error(rec.failure)
