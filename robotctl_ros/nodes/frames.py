"""The robot_markers frames of a run whose plant hands its telemetry to the recorder's ring: drawn
by the recorder from what it takes (the plant's ground truth and wrench, the controller's
reference), off every deadline, a frame per ``markers.rate_hz`` of the plant's samples, each
with the reference of its own sample (:class:`plant_sim.protocol.FramePairing`), as the plant
node draws them in lockstep (a frame costs a millisecond of Python: too much for a 1 kHz tick);
written to the bag and published on ``robot_markers`` for live viewers."""
from __future__ import annotations

import numpy as np
from rclpy.node import Node
from visualization_msgs.msg import MarkerArray

from plant_sim.protocol import FramePairing
from robotctl_ros.bag import cdr
from robotctl_ros.bag.contract import CONTRACT_QOS
from robotctl_ros.scenario import load_scenario
from robotctl_ros.visual.markers import RobotScene

TOPIC = "/robot_markers"


class FrameDrawer:
    """The frames of the scenario ``path``'s plant, from the records the recorder takes."""

    def __init__(self, node: Node, path: str, record):
        """``record(topic, t_ns, data)``: where a frame goes (the recorder's bag)."""
        sim, plant = load_scenario(path).plant()
        self.scene = RobotScene(plant, sim.markers, round(sim.period_s * 1e9))
        self.enabled = self.scene.enabled
        self.period_ns = round(sim.period_s * 1e9)
        self.n, self.record = plant.n, record
        self.frames = FramePairing()
        self._epoch: int | None = None
        self._wrench = np.zeros(6)
        self._log_ns = 0
        if self.enabled:
            RobotScene(plant, sim.markers, self.period_ns).frame(      # (loaded: on a scene
                0, plant.initial_state()[:plant.n], np.zeros(6), None)  # thrown away)
            self.pub = node.create_publisher(MarkerArray, "robot_markers", 10)

    def topic(self):
        """(name, type, QoS) of the frames' topic in the bag."""
        return TOPIC, "visualization_msgs/msg/MarkerArray", CONTRACT_QOS

    def take(self, topic: str, t_ns: int, data: bytes) -> None:
        """One record the recorder took (log time ``t_ns``), in log-time order."""
        if not self.enabled:
            return
        if topic == "/wrench":
            self._wrench = cdr.wrench_of(data)[1]
        elif topic == "/ground_truth/joint_states":
            self._truth(t_ns, data)
        elif topic == "/reference" and self.frames.pending:
            frame = self.frames.reference(cdr.stamp_ns(data))
            if frame is not None:
                self._draw(frame, (cdr.joint_state_names(data), joint_positions(data)))

    def _truth(self, t_ns: int, data: bytes) -> None:
        """A ground-truth sample: due a frame every ``every`` samples from the first."""
        stamp = cdr.stamp_ns(data)
        if self._epoch is None:
            self._epoch = stamp
        k = round((stamp - self._epoch) / self.period_ns)
        if not self.scene.due(k):
            return
        self._log_ns = t_ns
        q = joint_positions(data)[:self.n]
        unanswered = self.frames.due(k, stamp, q, self._wrench.copy())
        if unanswered is not None:
            self._draw(unanswered, None)

    def flush(self) -> None:
        """The frame still waiting for its reference, drawn without it (the run's end)."""
        frame = self.frames.flush()
        if frame is not None:
            self._draw(frame, None)

    def _draw(self, frame, reference) -> None:
        t_ns, q, wrench = frame
        data = self.scene.frame(t_ns, q, wrench, reference)
        self.record(TOPIC, self._log_ns, data)
        self.pub.publish(data)


def joint_positions(data: bytes) -> np.ndarray:
    """The ``position`` of a serialized sensor_msgs/JointState."""
    raw = bytes(data)
    names = cdr.joint_state_names(raw)
    at = _after_names(raw, len(names))
    at += -(at - 4) % 4
    count = int.from_bytes(raw[at:at + 4], "little")
    at += 4
    at += -(at - 4) % 8
    return np.frombuffer(raw, "<f8", count, at).copy()


def _after_names(raw: bytes, count: int) -> int:
    """Where a JointState's name sequence of ``count`` names ends."""
    at = 16 + int.from_bytes(raw[12:16], "little")
    at += -(at - 4) % 4
    at += 4
    for _ in range(count):
        at += -(at - 4) % 4
        at += 4 + int.from_bytes(raw[at:at + 4], "little")
    return at
