"""The plant node's visual outputs: ``robot_markers``, a frame of the arm every
``markers.every`` samples (:class:`robotctl_ros.visual.markers.RobotScene` draws it), paired
with the controller's reference of the same sample (:class:`plant_sim.protocol.FramePairing`),
so that every runner draws the same reference point whatever order the messages arrive in; and
a URDF arm's ``robot_description`` (std_msgs/String, transient local: RViz's and Foxglove's
robot model find it there, as from a robot_state_publisher).
"""
from __future__ import annotations

import numpy as np
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from plant_sim.protocol import FramePairing
from robotctl_ros.bag import cdr
from robotctl_ros.nodes.conversions import QOS_DEPTH
from robotctl_ros.nodes.handover import Handover
from robotctl_ros.visual.markers import RobotScene


class MarkerOutput:
    """The frames of one plant node (nothing is created when markers are off)."""

    def __init__(self, node: Node, plant, params, period_ns: int,
                 handover: Handover | None = None, draw: bool = True):
        """``draw``: draw the frames here (a plant that hands its telemetry to the recorder's
        ring leaves them to the recorder, :mod:`robotctl_ros.nodes.frames`)."""
        self.scene = RobotScene(plant, params, period_ns)
        self.frames = FramePairing()     # a due frame waits for its sample's reference
        self.enabled = self.scene.enabled and draw
        self.description = None
        if plant.robot_description is not None:
            latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                                 reliability=ReliabilityPolicy.RELIABLE)
            self.description = node.create_publisher(String, "robot_description", latched)
            self.description.publish(String(data=plant.robot_description))
        if self.enabled:
            # (the first frame loads the drawing's kernels: now, on a scene thrown away)
            RobotScene(plant, params, period_ns).frame(0, plant.initial_state()[:plant.n],
                                                       np.zeros(6), None)
            self._pub = node.create_publisher(MarkerArray, "robot_markers", 10)
            sub = node.create_subscription(JointState, "reference", self._on_reference,
                                           QOS_DEPTH, raw=True)  # decoded only when due a frame
            if handover is not None:
                handover.shadow(sub, self._on_reference)

    def adopt(self, plant) -> None:
        """Draw the plant of changed values from now on."""
        self.scene.plant = plant

    def due(self, k: int) -> bool:
        """Whether sample k gets a frame (then :meth:`sample` it)."""
        return self.enabled and self.scene.due(k)

    def sample(self, k: int, stamp_ns: int, q, wrench) -> None:
        """Sample k, due a frame, was published with pose ``q`` [rad, m] and ``wrench`` [N,
        N·m]: held for its reference (the previous frame drawn without one if its reference
        never came)."""
        unanswered = self.frames.due(k, stamp_ns, q, wrench)
        if unanswered is not None:
            self._publish(unanswered, None)

    def flush(self) -> None:
        """Publish the frame still waiting for its reference without it (a run's end, for a
        sample whose reference the controller does not publish: decimated telemetry)."""
        frame = self.frames.flush()
        if frame is not None:
            self._publish(frame, None)

    def _on_reference(self, raw: bytes) -> None:
        """The controller's reference of a sample that is due a frame completes it. Its stamp
        is read from the CDR header; only that sample is deserialised."""
        if not self.frames.pending:
            return
        frame = self.frames.reference(cdr.stamp_ns(raw))
        if frame is not None:
            msg = deserialize_message(raw, JointState)
            self._publish(frame, (msg.name, msg.position))

    def _publish(self, frame: tuple, reference) -> None:
        t_ns, q, wrench = frame
        self._pub.publish(self.scene.frame(t_ns, q, wrench, reference))
