"""The observer node (``flexible_observer``): hub and modal rates from positions and torque.

Subscribes to ``joint_states`` (positions of ``joint_names`` and the applied effort, i.e. the
command held over the period that ended at the stamp); for each new stamp advances the pure
:class:`~robotctl_ros.observers.flexible_link.FlexibleLinkObserver` and publishes
``observer/joint_states``: the measured positions, the estimated rates x̂2 as velocity, the
applied effort, same stamp. A controller that needs rates has its ``joint_states`` remapped to
``observer/joint_states``. A re-sent stamp (lockstep discovery) is answered with the same
estimate; an earlier stamp is ignored; a message with missing or non-finite positions or effort,
or older than ``state_timeout_s``, is refused with an error naming the topic and nothing is
published for it (the estimate is not advanced).
"""
from __future__ import annotations

from rclpy.node import Node
from sensor_msgs.msg import JointState

from robotctl_ros.nodes.conversions import (
    QOS_DEPTH,
    JointStateReader,
    Outbox,
    StateError,
    fill_joint_state,
)
from robotctl_ros.nodes.ros_params import declare_validated, override_values
from robotctl_ros.nodes.spin import run_node
from robotctl_ros.observers.flexible_link import parse_observer_node
from robotctl_ros.scenario import OBSERVER_NODE, ROS_BUILTIN


class ObserverNode(Node):
    def __init__(self, **node_kwargs):
        node_kwargs.setdefault("node_name", OBSERVER_NODE)
        super().__init__(**node_kwargs)
        self.observer = parse_observer_node(override_values(self), self.get_name(),
                                            ROS_BUILTIN)
        declare_validated(self, self.observer.params)
        self.joint_names = self.observer.joint_names
        self._reader = JointStateReader(self.joint_names, "joint_states", need_velocity=False)
        self._timeout_ns = round(self.observer.params.state_timeout_s * 1e9)
        self._last_ns = -1
        self._outbox = Outbox()
        self.rejected = 0
        self.last_rejection = ""
        self.pub = self.create_publisher(JointState, "observer/joint_states", QOS_DEPTH)
        self.create_subscription(JointState, "joint_states", self._on_state, QOS_DEPTH)
        self.get_logger().info(f"observing {list(self.joint_names)} on joint_states")

    def _refuse(self, problem: str) -> None:
        self.rejected += 1
        self.last_rejection = problem
        self.get_logger().error(problem, throttle_duration_sec=1.0)

    def _on_state(self, msg: JointState) -> None:
        try:
            t_ns, q, _ = self._reader.read(msg)
            u = self._reader.effort(msg)
        except StateError as err:
            self._refuse(f"{err}; estimate not advanced, nothing published")
            return
        if t_ns < self._last_ns:
            return  # out of order: the estimate has moved past it
        age_ns = self.get_clock().now().nanoseconds - t_ns
        if age_ns > self._timeout_ns:
            self._refuse(f"joint_states: stale sample (stamp {t_ns * 1e-9:.6f} s is "
                         f"{age_ns * 1e-9:.3f} s old > state_timeout_s); nothing published")
            return
        x_hat = self.observer.step(t_ns, q, u[0])
        self._last_ns = t_ns
        self.pub.publish(fill_joint_state(self._outbox.joint_state("estimate", self.joint_names),
                                          t_ns, q, x_hat[self.observer.n:], u))


def main(args=None) -> None:
    run_node(ObserverNode, args)
