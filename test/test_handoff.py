"""The shared-memory message ring that hands a node's telemetry to the recorder
(robotctl_ros.bag.handoff over robotctl_ros.kernels.ring): records come out as they went in,
in order, across the wrap; a full ring drops and counts, never overwrites; the manifest
round-trips; a missing or left-over ring is a one-line error saying what to do."""
from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robotctl_ros.bag.handoff import MessageRing, RingError, no_ring
from robotctl_ros.kernels.ring import RECORD_HEAD, ring_put

TOPICS = [("/joint_states", "sensor_msgs/msg/JointState", {"depth": 10}),
          ("/truth", "sensor_msgs/msg/JointState", {"depth": 10, "reliability": "reliable"})]


@pytest.fixture
def pair(request):
    """A ring made as the launcher makes it, and the recorder's view of it."""
    name = f"robotctl-test-{os.getpid()}-{request.node.name[:40]}"
    capacity = getattr(request, "param", 4096)
    writer = MessageRing.create(name, capacity)
    reader = MessageRing.attach(name)
    yield writer, reader
    reader.release()
    writer.release()


def _record(k: int, size: int) -> bytes:
    return bytes((k + i) % 256 for i in range(size))


def test_records_come_out_in_order_with_their_channel_and_log_time(pair):
    writer, reader = pair
    writer.declare(TOPICS)
    assert reader.manifest() == [tuple(t) for t in TOPICS]
    sent = [(k % 2, 1000 + k, _record(k, 1 + 7 * k)) for k in range(12)]
    for channel, log_ns, data in sent:
        assert writer.put(TOPICS[channel][0], log_ns, data)
    assert reader.take() == sent
    assert reader.take() == []
    assert writer.records == 12 and writer.lost == 0


def test_a_reader_keeps_up_across_many_wraps(pair):
    writer, reader = pair
    writer.declare(TOPICS)
    got, sent = [], []
    for k in range(2000):                   # ~100 records per 4 KiB turn: 20+ wraps
        data = _record(k, k % 61)
        sent.append((0, k, data))
        assert writer.put("/joint_states", k, data)
        if k % 17 == 0:
            got += reader.take()
    got += reader.take()
    assert got == sent and writer.lost == 0


@pytest.mark.parametrize("pair", [256], indirect=True)
def test_a_full_ring_drops_and_counts_and_never_overwrites_untaken_records(pair):
    writer, reader = pair
    writer.declare(TOPICS)
    record = _record(0, 48)                 # 64 bytes with its head: four fill the ring
    kept = [writer.put("/truth", k, record) for k in range(6)]
    assert kept == [True] * 4 + [False] * 2 and writer.lost == 2
    assert [t for _, t, _ in reader.take()] == [0, 1, 2, 3]
    assert writer.put("/truth", 9, record)   # room again once taken
    assert [t for _, t, _ in reader.take()] == [9]


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 200), st.booleans()), min_size=1, max_size=120))
def test_any_interleaving_of_puts_and_takes_loses_nothing_silently(ops):
    name = f"robotctl-test-{os.getpid()}-prop"
    writer = MessageRing.create(name, 1024)
    reader = MessageRing.attach(name)
    try:
        writer.declare(TOPICS)
        sent, got = [], []
        for k, (size, take) in enumerate(ops):
            data = _record(k, size)
            if writer.put("/joint_states", k, data):
                sent.append((0, k, data))
            if take:
                got += reader.take()
        got += reader.take()
        assert got == sent                   # every kept record, in order, intact
        assert writer.lost + len(sent) == len(ops)
    finally:
        reader.release()
        writer.release()


def test_the_compiled_put_of_a_step_and_a_step_without_a_ring(pair):
    writer, reader = pair
    writer.declare(TOPICS)
    data = np.frombuffer(_record(3, 40), np.uint8)
    assert ring_put(writer.header, writer.area, 1, 77, data, 8, 20)
    assert reader.take() == [(1, 77, data[8:28].tobytes())]
    header, area = no_ring()                 # capacity 0: nothing handed, nothing counted
    assert not ring_put(header, area, 0, 0, data, 0, 8) and header.sum() == 0
    assert RECORD_HEAD == 16


def test_a_missing_or_left_over_ring_says_what_to_do(pair):
    writer, _ = pair
    with pytest.raises(RingError, match=f"{writer.name} exists already.*remove /dev/shm"):
        MessageRing.create(writer.name)
    with pytest.raises(RingError, match="no such shared memory.*leave telemetry.ring empty"):
        MessageRing.attach(f"robotctl-test-{os.getpid()}-absent")
    with pytest.raises(RingError, match="do not fit its manifest"):
        writer.declare([(f"/t{i}" * 40, "std_msgs/msg/String", {}) for i in range(200)])


def test_closing_and_readiness_are_seen_by_the_other_side(pair):
    writer, reader = pair
    assert not writer.ready and not reader.closed
    reader.set_ready()
    writer.close()
    assert writer.ready and reader.closed
    assert reader.manifest() is None         # nothing declared yet
