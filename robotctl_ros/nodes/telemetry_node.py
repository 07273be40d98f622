"""The in-process loop's telemetry process: a node ``<loop>_telemetry`` that takes the loop's
rows from shared memory (:mod:`robotctl_ros.hardware.telemetry`) every 2 ms, serializes each
contract message from a template (:class:`robotctl_ros.bag.cdr.Layout`) and publishes it, and
draws the robot_markers frames. Started by the loop node (:func:`start`), on the CPUs the loop
does not use; it ends when the loop closes the ring (after publishing what is left and waiting
for the readers' acknowledgements) or when the loop's process dies."""
from __future__ import annotations

import ctypes
import ctypes.util
import multiprocessing
import os
import signal
import time
from dataclasses import dataclass

import numpy as np
import rclpy
from geometry_msgs.msg import WrenchStamped
from rclpy.duration import Duration
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from visualization_msgs.msg import MarkerArray

from robotctl_ros.bag import cdr
from robotctl_ros.hardware.telemetry import (
    FRAME,
    READERS,
    TELEMETRY,
    TelemetryFields,
    TelemetryRing,
)
from robotctl_ros.nodes.conversions import QOS_DEPTH

POLL_S = 0.002
ACK_S = 2.0          # at the end: how long the readers may take to acknowledge
PR_SET_PDEATHSIG = 1


@dataclass(frozen=True)
class TelemetrySpec:
    """What the telemetry process publishes (picklable: handed over at its start)."""

    node: str
    namespace: str
    fields: TelemetryFields
    joint_names: tuple[str, ...]
    command_kind: str
    wrench_frame: str
    truth_names: tuple[str, ...]
    output_labels: tuple[str, ...]
    observer_joints: tuple[str, ...]
    reference_names: tuple[str, ...]
    signal_labels: tuple[str, ...]
    scenario: str          # for the frames: its plant and markers (a simulated arm)
    cpus: tuple[int, ...]  # where to run (empty: anywhere)


def spec_of(cycle, node: str, namespace: str, scenario: str,
            cpus: tuple[int, ...]) -> TelemetrySpec:
    """What the telemetry process of the in-process loop's ``cycle`` publishes: its arm's
    joints, sensors and truth, its observer's, its law's reference and signals."""
    hw, loop, observer = cycle.arm, cycle.loop, cycle.observer
    truth_names = tuple(hw.truth()[0]) if hw.has_truth else ()
    fields = TelemetryFields(len(hw.joint_names), hw.velocity_sensors, hw.wrench_sensor,
                             len(truth_names), len(hw.output_labels), observer is not None,
                             len(loop.reference_names), len(loop.signal_labels))
    return TelemetrySpec(node, namespace, fields, tuple(hw.joint_names), hw.command_kind,
                         hw.wrench_frame, truth_names, tuple(hw.output_labels),
                         tuple(observer.joint_names) if observer is not None else (),
                         tuple(loop.reference_names), tuple(loop.signal_labels), scenario,
                         cpus)


def start(spec: TelemetrySpec, ring: TelemetryRing) -> multiprocessing.Process:
    """The telemetry process for ``ring`` (spawned: a fresh interpreter with its own rclpy)."""
    ctx = multiprocessing.get_context("spawn")
    proc = ctx.Process(target=_main, args=(spec, ring.shm.name, ring.width, ring.slots,
                                           ring.lock), name=spec.node, daemon=True)
    proc.start()
    return proc


class TelemetryPublisher:
    def __init__(self, node, spec: TelemetrySpec):
        self.spec, f = spec, spec.fields
        self.c = f.slices()
        pub = node.create_publisher
        js = JointState
        self.topics = [("state", pub(js, "joint_states", QOS_DEPTH), spec.joint_names,
                        ("q", "dq", "effort"))]
        self.wrench = (pub(WrenchStamped, "wrench", QOS_DEPTH), cdr.wrench_stamped_layout(
            spec.wrench_frame)) if f.wrench else None
        if f.truth:
            self.topics.append(("truth", pub(js, "ground_truth/joint_states", QOS_DEPTH),
                                spec.truth_names, ("truth_q", "truth_dq", "u_applied")))
        if f.outputs:
            self.topics.append(("outputs", pub(js, "plant/outputs", QOS_DEPTH),
                                spec.output_labels, ("outputs", None, None)))
        if f.observer:
            self.topics.append(("observer", pub(js, "observer/joint_states", QOS_DEPTH),
                                spec.observer_joints, ("q", "dq_est", "effort")))
        self.command = (pub(Float64MultiArray, f"telemetry/commands/{spec.command_kind}",
                            QOS_DEPTH), cdr.float64_multi_array_layout(
                                f.n, cdr.joint_label(spec.joint_names)))
        self.after = [("reference", pub(js, "reference", QOS_DEPTH), spec.reference_names,
                       ("qd", "dqd", None)),
                      ("signals", pub(js, "controller/state", QOS_DEPTH), spec.signal_labels,
                       ("signals", None, None))]
        self.layouts = {key: cdr.joint_state_layout(names, *(
            0 if col is None else self.c[col].stop - self.c[col].start for col in cols))
            for key, _, names, cols in self.topics + self.after}
        self.scene = self.pub_markers = None
        if spec.scenario:
            from robotctl_ros.scenario import load_scenario
            from robotctl_ros.visual.markers import RobotScene
            sim_params, plant = load_scenario(spec.scenario).plant()
            scene = RobotScene(plant, sim_params.markers, 1)
            if scene.enabled:
                self.scene, self.pub_markers = scene, pub(MarkerArray, "robot_markers", 10)
        self.pub_state = self.topics[0][1]

    def readers(self) -> int:
        """The fewest subscriptions matched on joint_states, the commands, reference and
        controller/state (the topics every recorder of the loop takes: sample 0 waits for all
        of them, not joint_states alone, or a loaded machine's later discovery of the others
        loses their first messages)."""
        pubs = (self.pub_state, self.command[0], *(pub for _, pub, _, _ in self.after))
        return min(pub.get_subscription_count() for pub in pubs)

    def publish(self, row: np.ndarray, epoch_ns: int, period_ns: int) -> None:
        c = self.c
        stamp = epoch_ns + int(row[0]) * period_ns
        flags = int(row[1])
        if flags & TELEMETRY:
            self._joint_states(self.topics, row, stamp)
            if self.wrench is not None:
                self.wrench[0].publish(self.wrench[1].encode(stamp, row[c["wrench"]]))
            self.command[0].publish(self.command[1].encode(stamp, row[c["u"]]))
            self._joint_states(self.after, row, stamp)
        if flags & FRAME and self.scene is not None:
            n = self.spec.fields.n
            wrench = row[c["wrench"]] if self.wrench is not None else np.zeros(6)
            self.pub_markers.publish(self.scene.frame(
                stamp, row[c["truth_q"]][:n], wrench,
                (self.spec.reference_names, row[c["qd"]])))

    def _joint_states(self, topics, row, stamp) -> None:
        c = self.c
        for key, pub, _, cols in topics:
            pub.publish(self.layouts[key].encode(stamp, *(
                () if col is None else row[c[col]] for col in cols)))

    def wait_acked(self, node) -> None:
        for pub in node.publishers:
            pub.wait_for_all_acked(Duration(seconds=ACK_S))


def _main(spec: TelemetrySpec, name: str, width: int, slots: int, lock) -> None:
    if spec.cpus:
        os.sched_setaffinity(0, spec.cpus)
    libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
    libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)       # the loop's process died: stop
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, signal.SIG_IGN)      # (the loop closes the ring)
    ring = TelemetryRing.attach(name, width, slots, lock)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(spec.node, namespace=spec.namespace)
    try:
        out = TelemetryPublisher(node, spec)
        while not stop:
            rows, closed = ring.take()
            epoch, period = int(ring.header[1]), int(ring.header[2])
            for row in rows:
                out.publish(row, epoch, period)
            ring.header[READERS] = out.readers()
            if closed and not len(rows):
                break
            time.sleep(POLL_S)
        out.wait_acked(node)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        ring.release()
