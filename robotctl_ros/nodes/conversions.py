"""Message <-> array conversions (copying only, no math) and the shared QoS of the contract."""
from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

#: depth of every contract topic (reliable, volatile, keep-last)
QOS_DEPTH = 100


class StateError(ValueError):
    """An incoming JointState is unusable (missing joints, wrong sizes, non-finite values)."""


def stamp_ns(t: Time) -> int:
    return t.sec * 1_000_000_000 + t.nanosec


def _set_stamp(t: Time, t_ns: int) -> None:
    t.sec, t.nanosec = divmod(t_ns, 1_000_000_000)


def joint_state_msg(t_ns: int, names, position, velocity=None, effort=None,
                    frame_id: str = "") -> JointState:
    """A new JointState (tests and one-off messages; hot paths use :class:`Outbox`)."""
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


class JointStateReader:
    """Reads q, q̇ of ``joint_names`` from JointState messages, matching joints by name."""

    def __init__(self, joint_names, topic: str, need_velocity: bool = True):
        self.joint_names = tuple(joint_names)
        self.topic = topic
        self.need_velocity = need_velocity
        self._names: list[str] | None = None
        self._idx: list[int] = []
        #: the law's joints in the order the publisher lists them (None: the law's own order)
        self.publisher_order: np.ndarray | None = None

    def _index(self, names: list[str]) -> list[int]:
        if names != self._names:
            missing = [j for j in self.joint_names if j not in names]
            if missing:
                raise StateError(f"{self.topic}: joints {missing} missing (message has {names})")
            repeated = sorted({n for n in names if names.count(n) > 1})
            if repeated:
                raise StateError(f"{self.topic}: joints {repeated} named more than once "
                                 f"(message has {names})")
            self._names, self._idx = list(names), [names.index(j) for j in self.joint_names]
            order = np.argsort(self._idx)
            self.publisher_order = None if (order == np.arange(order.size)).all() else order
        return self._idx

    def read(self, msg: JointState) -> tuple[int, np.ndarray, np.ndarray]:
        """(stamp [ns], q, q̇) or :class:`StateError` naming the topic and problem."""
        idx = self._index(list(msg.name))
        n = len(msg.name)
        if len(msg.position) != n or (self.need_velocity and len(msg.velocity) != n):
            raise StateError(f"{self.topic}: {n} names but {len(msg.position)} positions and "
                             f"{len(msg.velocity)} velocities")
        q = np.asarray(msg.position)[idx]
        dq = np.asarray(msg.velocity)[idx] if len(msg.velocity) else np.full(len(idx), np.nan)
        if not np.isfinite(q).all() or (self.need_velocity and not np.isfinite(dq).all()):
            raise StateError(f"{self.topic}: non-finite position or velocity {q.tolist()}, "
                             f"{dq.tolist()}")
        return stamp_ns(msg.header.stamp), q, dq

    def effort(self, msg: JointState) -> np.ndarray:
        """The effort of ``joint_names`` in a message already :meth:`read`, or StateError."""
        if len(msg.effort) != len(msg.name):
            raise StateError(f"{self.topic}: {len(msg.name)} names but {len(msg.effort)} "
                             f"efforts (the applied input is needed)")
        u = np.asarray(msg.effort)[self._idx]
        if not np.isfinite(u).all():
            raise StateError(f"{self.topic}: non-finite effort {u.tolist()}")
        return u
