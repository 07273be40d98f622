"""``robotctl send-trajectory``: one ``trajectory_msgs/JointTrajectory`` (a file's, or a few
targets) to a running controller's ``<controller>/joint_trajectory``, as a planner sends it:
reliable, once a subscription is matched, acknowledged before it returns (every wait
bounded)."""
from __future__ import annotations

import time

import rclpy
from rclpy.duration import Duration
from trajectory_msgs.msg import JointTrajectory

from robotctl_ros.errors import RobotctlError, UsageError
from robotctl_ros.nodes.managed import qos_profile
from robotctl_ros.qos import TopicQos
from robotctl_ros.reference.joint_trajectory import TrajectoryMessage, make_message


class NoController(RobotctlError, RuntimeError):
    """Nobody subscribes to the trajectory topic within the wait."""


def targets(joint_names: list[str], points: list[str]) -> TrajectoryMessage:
    """The message of ``--point T:Q1,Q2,...`` arguments (T [s] from the start, one position
    [rad, m] per joint of ``joint_names``), positions only (linear segments)."""
    times, positions = [], []
    for i, text in enumerate(points):
        t, sep, q = text.partition(":")
        try:
            if not sep:
                raise ValueError
            times.append(float(t))
            positions.append([float(v) for v in q.split(",")])
        except ValueError:
            raise UsageError(f"--point {text!r} (#{i + 1}): expected T:Q1,Q2,... (seconds "
                             f"from the start, then one position per joint)") from None
    return make_message(0, list(joint_names), times, positions, [[] for _ in times],
                    [[] for _ in times])


def send(msg: TrajectoryMessage, controller: str = "/controller", timeout_s: float = 10.0,
         context=None) -> str:
    """Publish ``msg`` to ``<controller>/joint_trajectory`` once a subscription is matched
    (within ``timeout_s``) and wait (as long) for its acknowledgement; the topic's name.
    ``context``: an initialised rclpy Context (default: one made and shut down here)."""
    own = context is None
    if own:
        context = rclpy.Context()
        rclpy.init(context=context, args=[])
    node = rclpy.create_node("send_trajectory", context=context,
                             start_parameter_services=False)
    try:
        topic = f"{controller.rstrip('/')}/joint_trajectory"
        pub = node.create_publisher(JointTrajectory, topic, qos_profile(TopicQos(depth=10)))
        deadline = time.monotonic() + timeout_s
        while pub.get_subscription_count() == 0:
            if time.monotonic() > deadline:
                raise NoController(f"{topic}: no subscriber within {timeout_s:g} s (is the "
                                   f"controller running with reference.kind: trajectory, and "
                                   f"on this ROS_DOMAIN_ID?)")
            time.sleep(0.02)
        pub.publish(msg.to_cdr())
        if not pub.wait_for_all_acked(Duration(seconds=timeout_s)):
            raise NoController(f"{topic}: the trajectory was not acknowledged within "
                               f"{timeout_s:g} s")
        return topic
    finally:
        node.destroy_node()
        if own:
            rclpy.try_shutdown(context=context)
