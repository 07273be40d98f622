"""Test helpers for DDS: bounded spinning (never hang: every wait has a deadline), and rclpy
messages built for publishing into the nodes under test."""
from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import rclpy
from builtin_interfaces.msg import Time
from geometry_msgs.msg import WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from robotctl_ros.nodes.spin import make_executor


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
    return fill_joint_state(msg, t_ns, position, velocity, effort)


def fill_joint_state(msg: JointState, t_ns: int, position, velocity=None,
                     effort=None) -> JointState:
    """Set stamp and arrays of an existing JointState (names and frame stay)."""
    _set_stamp(msg.header.stamp, t_ns)
    msg.position = np.asarray(position, dtype=float).tolist()
    if velocity is not None:
        msg.velocity = np.asarray(velocity, dtype=float).tolist()
    if effort is not None:
        msg.effort = np.asarray(effort, dtype=float).tolist()
    return msg


class Outbox:
    """Reusable outgoing messages of one node: each publish refills one preallocated message
    (rclpy serialises during publish(), so reuse is safe) instead of building headers, stamps
    and arrays anew every sample."""

    def __init__(self):
        self._joint_states: dict[str, JointState] = {}
        self._wrench = WrenchStamped()
        self._clock = Clock()
        self._command = Float64MultiArray()

    def joint_state(self, key: str, names, frame_id: str = "") -> JointState:
        msg = self._joint_states.get(key)
        if msg is None:
            msg = self._joint_states[key] = JointState()
            msg.name = list(names)
            msg.header.frame_id = frame_id
        return msg

    def clock(self, t_ns: int) -> Clock:
        _set_stamp(self._clock.clock, t_ns)
        return self._clock

    def wrench(self, t_ns: int, w, frame_id: str) -> WrenchStamped:
        msg = self._wrench
        _set_stamp(msg.header.stamp, t_ns)
        msg.header.frame_id = frame_id
        f, tq = msg.wrench.force, msg.wrench.torque
        f.x, f.y, f.z, tq.x, tq.y, tq.z = (float(v) for v in w)
        return msg

    def command(self, u) -> Float64MultiArray:
        self._command.data = np.asarray(u, dtype=float).tolist()
        return self._command

    @property
    def command_msg(self) -> Float64MultiArray:
        """The command message as last filled."""
        return self._command
