"""Joint states into a node that acts on each sample (controller, observer): read by joint name,
refused if unusable or stale, every refusal counted and logged naming the topic and problem."""
from __future__ import annotations

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState

from robotctl_ros.nodes.conversions import JointStateReader, StateError


class Intake:
    def __init__(self, node: Node, joint_names, timeout_s: float, need_velocity: bool = True,
                 topic: str = "joint_states"):
        self.node = node
        self.topic = topic
        self.reader = JointStateReader(joint_names, topic, need_velocity)
        self.timeout_ns = round(timeout_s * 1e9)
        self.rejected = 0
        self.last_rejection = ""

    def refuse(self, problem: str) -> None:
        self.rejected += 1
        self.last_rejection = problem
        self.node.get_logger().error(problem, throttle_duration_sec=1.0)

    def read(self, msg: JointState, consequence: str) -> tuple[int, np.ndarray, np.ndarray] | None:
        """(stamp [ns], q, q̇) of a usable message, else None after refusing it."""
        try:
            return self.reader.read(msg)
        except StateError as err:
            self.refuse(f"{err}; {consequence}")
            return None

    def fresh(self, t_ns: int, consequence: str) -> bool:
        """Whether the stamp is within ``state_timeout_s`` of the node clock (sim or wall
        time); a stale one is refused."""
        age_ns = self.node.get_clock().now().nanoseconds - t_ns
        if age_ns > self.timeout_ns:
            self.refuse(f"{self.topic}: stale sample (stamp {t_ns * 1e-9:.6f} s is "
                        f"{age_ns * 1e-9:.3f} s old > state_timeout_s); {consequence}")
            return False
        return True


class IntakeNode(Node):
    """Base of the nodes that own an :class:`Intake` (``self.intake``): their refusal count
    and last reason, for tests and diagnostics."""

    intake: Intake

    @property
    def rejected(self) -> int:
        return self.intake.rejected

    @property
    def last_rejection(self) -> str:
        return self.intake.last_rejection
