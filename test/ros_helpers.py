"""Test helpers for DDS: bounded spinning (never hang: every wait has a deadline), and rclpy
messages built for publishing into the nodes under test."""
from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import rclpy
from builtin_interfaces.msg import Time
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from robotctl_ros.nodes.spin import make_executor

# The plant's overload guard off, for tests whose one thread spins the plant beside other nodes
# (a node's construction stalls the plant's ticks; the guard has its own tests).
NO_OVERLOAD_GUARD = ("-p", "plant_sim:realtime.max_consecutive_misses:=0",
                     "-p", "plant_sim:realtime.max_miss_share:=1.0")


class RosHarness:
    """A private rclpy Context and executor; nodes added with :meth:`add` are torn down."""

    def __init__(self, args: list[str] | None = None):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, args=args)
        self.executor = make_executor(self.context)
        self.nodes = []

    def add(self, node):
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin_until(self, cond: Callable[[], bool], timeout_s: float = 10.0) -> bool:
        deadline = time.monotonic() + timeout_s
        while not cond():
            if time.monotonic() > deadline:
                return False
            self.executor.spin_once(timeout_sec=0.02)
        return True

    def spin_for(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.01)

    def close(self) -> None:
        self.executor.shutdown()
        for node in self.nodes:
            node.destroy_node()
        rclpy.try_shutdown(context=self.context)


# -- rclpy messages for tests that publish into nodes ---------------------------------------

def _set_stamp(t: Time, t_ns: int) -> None:
    t.sec, t.nanosec = divmod(t_ns, 1_000_000_000)


def joint_state_msg(t_ns: int, names, position, velocity=None, effort=None,
                    frame_id: str = "") -> JointState:
    """A new JointState."""
    msg = JointState()
    msg.header.frame_id = frame_id
    msg.name = list(names)
    _set_stamp(msg.header.stamp, t_ns)
    msg.position = np.asarray(position, dtype=float).tolist()
    if velocity is not None:
        msg.velocity = np.asarray(velocity, dtype=float).tolist()
    if effort is not None:
        msg.effort = np.asarray(effort, dtype=float).tolist()
    return msg


def clock_msg(t_ns: int) -> Clock:
    """A new /clock message at ``t_ns``."""
    msg = Clock()
    _set_stamp(msg.clock, t_ns)
    return msg


def wrench_msg(t_ns: int, w, frame_id: str) -> WrenchStamped:
    """A new WrenchStamped: force and torque ``w`` (6) in ``frame_id``."""
    msg = WrenchStamped()
    _set_stamp(msg.header.stamp, t_ns)
    msg.header.frame_id = frame_id
    f, tq = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z, tq.x, tq.y, tq.z = (float(v) for v in w)
    return msg


def plant_rig(params_file, *extra: str):
    """A lockstep plant node (not started) and a fake controller that records the plant's
    ``joint_states`` and publishes ``commands/effort``, discovered: (harness, plant, fake node,
    states received, command publisher)."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from robotctl_ros.nodes.plant_node import PlantNode
    h = RosHarness(["--ros-args", "--params-file", str(params_file),
                    "-p", "plant_sim:autostart:=false", *extra])
    plant = h.add(PlantNode(context=h.context))
    fake = h.add(Node("fake_controller", context=h.context))
    states: list = []
    fake.create_subscription(JointState, "joint_states", states.append, 100)
    pub = fake.create_publisher(Float64MultiArray, "commands/effort", 100)
    assert h.spin_until(lambda: pub.get_subscription_count() > 0 and
                        plant.pub_state.get_subscription_count() > 0)
    return h, plant, fake, states, pub
