"""Fast CDR (little-endian, XCDR1) encoders for the contract's message types.

The offline runner writes seven messages per sample; rosbags' generic pure-Python serialiser
made that the dominant cost. These encoders produce the same bytes (``test_cdr.py`` compares
them with ``rosbags`` on random messages) for: builtin_interfaces/Time inside rosgraph_msgs/Clock,
std_msgs/Header, sensor_msgs/JointState, geometry_msgs/WrenchStamped, std_msgs/Float64MultiArray
(with an empty layout).
"""
from __future__ import annotations

import struct

import numpy as np

_ENCAPSULATION = b"\x00\x01\x00\x00"  # CDR_LE
_U32 = struct.Struct("<I")
_TIME = struct.Struct("<iI")


class _Buffer:
    """Appends CDR fields, aligning each to its size relative to the payload start."""

    def __init__(self):
        self.parts: list[bytes] = []
        self.size = 0

    def _pad(self, align: int) -> None:
        pad = -self.size % align
        if pad:
            self.parts.append(b"\x00" * pad)
            self.size += pad

    def raw(self, data: bytes, align: int) -> None:
        self._pad(align)
        self.parts.append(data)
        self.size += len(data)

    def u32(self, value: int) -> None:
        self.raw(_U32.pack(value), 4)

    def string(self, text: str) -> None:
        data = text.encode() + b"\x00"
        self.u32(len(data))
        self.raw(data, 1)

    def doubles(self, values) -> None:
        """sequence<double>: count, then the values aligned to 8."""
        arr = np.ascontiguousarray(values, dtype="<f8")
        self.u32(arr.size)
        if arr.size:
            self.raw(arr.tobytes(), 8)

    def header(self, t_ns: int, frame_id: str) -> None:
        self.raw(_TIME.pack(*divmod(t_ns, 1_000_000_000)), 4)
        self.string(frame_id)

    def bytes(self) -> bytes:
        return _ENCAPSULATION + b"".join(self.parts)


def clock(t_ns: int) -> bytes:
    return _ENCAPSULATION + _TIME.pack(*divmod(t_ns, 1_000_000_000))


def joint_state(t_ns: int, names, position, velocity=(), effort=(), frame_id: str = "") -> bytes:
    b = _Buffer()
    b.header(t_ns, frame_id)
    b.u32(len(names))
    for name in names:
        b.string(name)
    b.doubles(position)
    b.doubles(velocity)
    b.doubles(effort)
    return b.bytes()


def wrench_stamped(t_ns: int, wrench, frame_id: str) -> bytes:
    b = _Buffer()
    b.header(t_ns, frame_id)
    b.raw(np.ascontiguousarray(wrench, dtype="<f8").tobytes(), 8)
    return b.bytes()


def float64_multi_array(data) -> bytes:
    b = _Buffer()
    b.u32(0)  # layout.dim: empty
    b.u32(0)  # layout.data_offset
    b.doubles(data)
    return b.bytes()
