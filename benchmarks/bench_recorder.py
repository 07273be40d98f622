"""Recorder benchmark: maximum sustained recording rate, in-process and across processes.

    python benchmarks/bench_recorder.py [--messages 20000]

A publisher floods `commands/effort` (Float64MultiArray of 3 doubles, the contract's command)
with a history deep enough never to overwrite unacknowledged samples; the figure is messages
recorded per second over the flood, and "dropped" counts published-but-not-recorded messages.
A burst larger than the recorder's queue depth (10000) overflows it: with rclpy 7.1.6's
EventsExecutor the in-process recorder was then seen to stall, which the output shows.
"""
from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import rclpy
from common import REPO  # (puts the repo on sys.path, isolates DDS)
from rclpy.duration import Duration
from std_msgs.msg import Float64MultiArray

from robotctl_ros.bag.reader import open_reader
from robotctl_ros.nodes.recorder_node import RecorderNode
from robotctl_ros.nodes.spin import make_executor

TOPIC = "commands/effort"


def in_process(n: int, out: Path) -> tuple[float, int]:
    """Recorder and flooding publisher in one process (the publisher in its own thread and
    context, as the in-process `robotctl run` shares a process but not a callback)."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx, args=["--ros-args", "-p", f"recorder:output:={out}",
                                  "-p", f"recorder:topics:=[{TOPIC}]"])
    rec = RecorderNode(context=ctx)
    ex = make_executor(ctx)
    ex.add_node(rec)
    pctx = rclpy.Context()
    rclpy.init(context=pctx)
    pub_node = rclpy.create_node("flood", context=pctx)
    pub = pub_node.create_publisher(Float64MultiArray, TOPIC, n)
    while not rec.connected() or pub.get_subscription_count() == 0:
        ex.spin_once(timeout_sec=0.01)
    for _ in range(50):
        ex.spin_once(timeout_sec=0.01)
    msg = Float64MultiArray(data=[0.0, 1.0, 2.0])
    flood = threading.Thread(target=lambda: [pub.publish(msg) for _ in range(n)])
    t0 = time.perf_counter()
    flood.start()
    deadline = time.monotonic() + 120
    while rec.counts[f"/{TOPIC}"] < n and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.1)
    rate = rec.counts[f"/{TOPIC}"] / (time.perf_counter() - t0)
    dropped = n - rec.counts[f"/{TOPIC}"]
    flood.join()
    ex.shutdown()
    rec.destroy_node()
    pub_node.destroy_node()
    rclpy.try_shutdown(context=ctx)
    rclpy.try_shutdown(context=pctx)
    return rate, dropped


def cross_process(n: int, out: Path) -> tuple[float, int]:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), *sys.path[1:]]))
    proc = subprocess.Popen(
        [sys.executable, "-c", "from robotctl_ros.nodes.executables import recorder; "
         "recorder()", "--ros-args", "-p", f"output:={out}", "-p", f"topics:=[{TOPIC}]"],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("flood", context=ctx)
    pub = node.create_publisher(Float64MultiArray, TOPIC, n)
    deadline = time.monotonic() + 30
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.5)
    msg = Float64MultiArray(data=[0.0, 1.0, 2.0])
    for _ in range(n):
        pub.publish(msg)
    pub.wait_for_all_acked(Duration(seconds=60))
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=60)
    node.destroy_node()
    rclpy.try_shutdown(context=ctx)
    reader = open_reader(out)
    stamps = [t for _c, t, _d in reader.messages()]
    reader.close()
    span = (stamps[-1] - stamps[0]) * 1e-9 if len(stamps) > 1 else float("nan")
    return len(stamps) / span, n - len(stamps)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--messages", type=int, nargs="+", default=[5000, 20000],
                        help="burst sizes (the recorder's queue depth is 10000)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.messages:
            rate, dropped = in_process(n, Path(tmp) / f"in{n}")
            print(f"burst {n:6d}  recorder in-process     {rate:10.0f} msgs/s   dropped {dropped}")
            rate, dropped = cross_process(n, Path(tmp) / f"cross{n}")
            print(f"burst {n:6d}  recorder cross-process  {rate:10.0f} msgs/s   dropped {dropped}")


if __name__ == "__main__":
    main()
