"""What one publish costs: an rclpy JointState message against the same message serialized from
a template (:class:`robotctl_ros.bag.cdr.Layout`) and published as bytes, with no subscriber
and with a raw subscriber in another process.

    python benchmarks/bench_publish.py [--n 3000]

Printed: p50 / p99 / max of the publish call [µs] (publishes 200 µs apart, busy-waited), and
the template encoding alone.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import time

import numpy as np
import rclpy
from common import REPO  # noqa: F401  (puts the repo on sys.path, isolates DDS)
from sensor_msgs.msg import JointState

from robotctl_ros.bag import cdr

SUBSCRIBER = r"""
import time, rclpy
from sensor_msgs.msg import JointState
rclpy.init()
node = rclpy.create_node("bench_publish_sink")
node.create_subscription(JointState, "bench_publish", lambda m: None, 100, raw=True)
end = time.time() + 120
while time.time() < end:
    rclpy.spin_once(node, timeout_sec=0.1)
"""


def timed(publish, message, n: int) -> str:
    ts = []
    for _ in range(n):
        start = time.perf_counter_ns()
        publish(message)
        ts.append(time.perf_counter_ns() - start)
        until = time.perf_counter_ns() + 200_000
        while time.perf_counter_ns() < until:
            pass
    v = np.array(ts[100:]) / 1e3
    return f"{np.percentile(v, 50):.1f} / {np.percentile(v, 99):.1f} / {v.max():.0f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--n", type=int, default=3000)
    args = parser.parse_args()
    names = [f"joint{i}" for i in range(6)]
    z = np.zeros(6)
    msg = JointState(name=names, position=z.tolist(), velocity=z.tolist(), effort=z.tolist())
    layout = cdr.joint_state_layout(names, 6, 6, 6)
    raw = layout.encode(5, z, z, z)
    rclpy.init()
    node = rclpy.create_node("bench_publish")
    pub = node.create_publisher(JointState, "bench_publish", 100)
    print("| subscriber | rclpy message p50 / p99 / max [µs] | serialized bytes |")
    print("| --- | --- | --- |")
    print(f"| none | {timed(pub.publish, msg, args.n)} | {timed(pub.publish, raw, args.n)} |")
    sink = subprocess.Popen([sys.executable, "-c", SUBSCRIBER])
    try:
        deadline = time.monotonic() + 30
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(1.0)
        print(f"| another process | {timed(pub.publish, msg, args.n)} | "
              f"{timed(pub.publish, raw, args.n)} |")
    finally:
        sink.kill()
    start = time.perf_counter()
    for _ in range(args.n):
        layout.encode(123456789, z, z, z)
    print(f"\ntemplate encoding of a 6-joint JointState: "
          f"{(time.perf_counter() - start) / args.n * 1e6:.1f} µs")
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
