"""The recorder as a process: SIGINT and SIGTERM lose nothing that was published; after SIGKILL
`robotctl bag recover` gets back at least 99 % of what was published more than one flush
interval before the kill."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from rclpy.duration import Duration
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray

from conftest import REPO
from robotctl_ros.bag.reader import read_topics
from robotctl_ros.cli import main
from ros_helpers import RosHarness

FLUSH_S = 0.1


def start_recorder(bag, *extra):
    code = "from robotctl_ros.nodes.executables import recorder; recorder()"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), *sys.path[1:]]))
    return subprocess.Popen(
        [sys.executable, "-c", code, "--ros-args", "-p", f"output:={bag}",
         "-p", "topics:=[commands/effort]", "-p", f"flush_period_s:={FLUSH_S}", *extra],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


@pytest.fixture
def publisher():
    h = RosHarness()
    node = h.add(Node("flood", context=h.context))
    pub = node.create_publisher(Float64MultiArray, "commands/effort", 10000)  # no overflow
    yield h, pub
    h.close()


def publish(pub, i):
    msg = Float64MultiArray()
    msg.data = [float(i)]
    pub.publish(msg)


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_closes_bag_with_everything(tmp_path, publisher, sig):
    h, pub = publisher
    bag = tmp_path / "bag"
    proc = start_recorder(bag)
    try:
        assert h.spin_until(lambda: pub.get_subscription_count() > 0, 20.0), "no recorder"
        time.sleep(0.3)  # let the recorder's side of discovery settle as well
        for i in range(3000):
            publish(pub, i)
            if i % 100 == 0:
                h.executor.spin_once(timeout_sec=0.0)
        assert pub.wait_for_all_acked(Duration(seconds=10))  # all reached the recorder's DDS
        proc.send_signal(sig)
        out, _ = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out
    data = [m.data[0] for m in read_topics(bag)["/commands/effort"]]
    assert data == [float(i) for i in range(3000)]


@pytest.mark.slow
def test_sigkill_then_recover(tmp_path, publisher, capfd):
    h, pub = publisher
    bag = tmp_path / "bag"
    proc = start_recorder(bag)
    sent_at = []
    try:
        assert h.spin_until(lambda: pub.get_subscription_count() > 0, 20.0), "no recorder"
        time.sleep(0.3)
        t_end = time.monotonic() + 2.0
        i = 0
        while time.monotonic() < t_end:  # ~1 kHz for 2 s
            publish(pub, i)
            sent_at.append(time.monotonic())
            i += 1
            time.sleep(0.001)
        t_kill = time.monotonic()
        proc.send_signal(signal.SIGKILL)
        proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert not (bag / "metadata.yaml").exists()
    assert main(["report", str(bag)]) == 2
    assert "metadata.yaml is missing" in capfd.readouterr().err
    assert main(["bag", "recover", str(bag)]) == 0
    got = {m.data[0] for m in read_topics(bag.with_name("bag.recovered"))["/commands/effort"]}
    early = [k for k, t in enumerate(sent_at) if t < t_kill - FLUSH_S]
    kept = np.mean([float(k) in got for k in early])
    print(f"recovered {len(got)} of {len(sent_at)} sent; {kept:.2%} of the {len(early)} sent "
          f"more than {FLUSH_S} s before the kill")
    assert kept >= 0.99
