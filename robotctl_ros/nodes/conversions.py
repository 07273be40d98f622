"""Incoming messages -> arrays (copying only, no math) and the shared QoS of the contract (the
nodes publish serialized templates, :class:`robotctl_ros.bag.cdr.Templates`)."""
from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from sensor_msgs.msg import JointState

from robotctl_ros.errors import RobotctlError

#: depth of every contract topic (reliable, volatile, keep-last)
QOS_DEPTH = 100


class StateError(RobotctlError, ValueError):
    """An incoming JointState is unusable (missing joints, wrong sizes, non-finite values)."""


def command_publishers(node, topic: str) -> list[tuple[str, bytes]]:
    """(node name, GID) of every publisher the graph shows on ``topic`` (a command topic)."""
    return [(info.node_name, bytes(info.endpoint_gid))
            for info in node.get_publishers_info_by_topic(topic)]


def stamp_ns(t: Time) -> int:
    return t.sec * 1_000_000_000 + t.nanosec


class JointStateReader:
    """Reads q, q̇ of ``joint_names`` from JointState messages, matching joints by name (the
    publisher's order and its other joints do not matter)."""

    def __init__(self, joint_names, topic: str, need_velocity: bool = True):
        self.joint_names = tuple(joint_names)
        self.topic = topic
        self.need_velocity = need_velocity
        self._names: list[str] | None = None
        self._idx: list[int] = []

    def check_names(self, names: list[str]) -> None:
        """The message's joints have every joint of ``joint_names`` once, else StateError."""
        missing = [j for j in self.joint_names if j not in names]
        if missing:
            raise StateError(f"{self.topic}: joints {missing} missing (message has {names})")
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise StateError(f"{self.topic}: joints {repeated} named more than once "
                             f"(message has {names})")

    def _index(self, names: list[str]) -> list[int]:
        if names != self._names:
            self.check_names(names)
            self._names, self._idx = list(names), [names.index(j) for j in self.joint_names]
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
