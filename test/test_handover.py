"""The in-process handover (robotctl_ros.nodes.handover): sinks get every message, shadows get
each message once (by handover while nothing outside listens, over DDS once something does),
an outside subscriber gets every message from its match on, and the lockstep run's bag is the
same with the recorder fed by handover as with it subscribed over DDS."""
from __future__ import annotations

import numpy as np
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from robotctl_ros.bag import cdr
from robotctl_ros.bag.reader import open_reader, record_from_bag
from robotctl_ros.nodes.handover import Handover
from robotctl_ros.nodes.inprocess import run_lockstep
from robotctl_ros.scenario import load_scenario
from ros_helpers import RosHarness


def test_sinks_get_everything_shadows_once_and_an_outside_subscriber_from_its_match_on():
    h = RosHarness()
    try:
        handover = Handover()
        talker = h.add(Node("talker", context=h.context))
        shadowed = h.add(Node("shadowed", context=h.context))
        by_handover, by_dds, sunk = [], [], []

        def on_dds(raw: bytes) -> None:
            by_dds.append(cdr.stamp_ns(raw))
        sub = shadowed.create_subscription(JointState, "js", on_dds, 100, raw=True)
        handover.shadow(sub, lambda raw: by_handover.append(cdr.stamp_ns(raw)))
        out = handover.publisher(talker, JointState, "js", 100)
        handover.recorder(lambda name, msgtype, qos: (
            (lambda raw: sunk.append(cdr.stamp_ns(raw))) if name == "/js" else None))
        box = cdr.Templates()

        def send(k: int) -> None:
            out.publish(box.joint_state("s", ["a"], k, np.zeros(1)))
        assert h.spin_until(lambda: out.get_subscription_count() == 1)
        h.spin_for(0.1)                                 # (the matched events handled)
        for k in range(5):
            send(k)
        h.spin_for(0.2)
        assert not out.over_dds and by_handover == list(range(5)) and by_dds == []
        outside = h.add(Node("outside", context=h.context))
        seen = []
        outside.create_subscription(JointState, "js", lambda m: seen.append(
            m.header.stamp.nanosec), 100)
        assert h.spin_until(lambda: out.over_dds)       # its match recounted the outlet
        for k in range(5, 10):
            send(k)
        assert h.spin_until(lambda: len(seen) == 5 and len(by_dds) == 5)
        h.spin_for(0.1)
        assert seen == list(range(5, 10))
        assert by_handover + by_dds == list(range(10))   # each message once
        assert sunk == list(range(10))
    finally:
        h.close()


def test_the_handover_clock_moves_the_joined_nodes_sim_time():
    h = RosHarness(["--ros-args", "-p", "use_sim_time:=true"])
    try:
        handover = Handover()
        plant = h.add(Node("plant_like", context=h.context))
        follower = h.add(Node("follower", context=h.context))
        handover.join(follower)
        handover.join(plant)      # (its own /clock subscription: use_sim_time for all here)
        clock = handover.publisher(plant, Clock, "/clock", 10)
        assert h.spin_until(lambda: clock.get_subscription_count() >= 1)
        h.spin_for(0.1)
        assert not clock.over_dds
        clock.publish(cdr.clock(1_234_000_000))
        assert follower.get_clock().now().nanoseconds == 1_234_000_000  # at once, no DDS
        assert handover.clock_ns == 1_234_000_000
    finally:
        h.close()


def test_a_lockstep_bag_holds_what_the_offline_bag_holds(tmp_path):
    """The recorder fed by handover: every topic, every sample, the same bytes as the offline
    runner's bag (the per-sample runner writes what the nodes publish)."""
    from robotctl_ros.bag.writer import BagWriter
    from robotctl_ros.runner import simulate
    scen = load_scenario("config/scara_smc.yaml")
    ros = record_from_bag(run_lockstep(scen, tmp_path / "ros", 0.3, timeout_s=60.0))
    writer = BagWriter(tmp_path / "off")
    simulate(scen, 0.3, per_sample=True, bag=writer)
    writer.close()
    a, b = raw_messages(tmp_path / "ros"), raw_messages(tmp_path / "off")
    for topic in ("/joint_states", "/ground_truth/joint_states", "/wrench", "/clock"):
        # (a sample the plant re-sent while discovery completed is in the bag twice)
        ros_unique = list(dict.fromkeys(a[topic]))
        assert len(ros_unique) == 300 and ros_unique == b[topic], topic
    for topic in ("/commands/effort", "/reference", "/controller/state"):
        assert len(a[topic]) == 300 and a[topic] == b[topic], topic
    assert len(ros.t) == 300


def raw_messages(bag) -> dict[str, list[bytes]]:
    reader = open_reader(bag)
    out: dict[str, list[bytes]] = {}
    try:
        for conn, _t, raw in reader.messages():
            out.setdefault(conn.topic, []).append(bytes(raw))
    finally:
        reader.close()
    return out
