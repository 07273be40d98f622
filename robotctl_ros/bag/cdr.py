"""Fast CDR (little-endian, XCDR1) encoders for the contract's message types.

The offline runner writes seven messages per sample; rosbags' generic pure-Python serialiser
made that the dominant cost. These encoders produce the same bytes (``test_cdr.py`` compares
them with ``rosbags`` on random messages) for: builtin_interfaces/Time inside rosgraph_msgs/Clock,
std_msgs/Header, sensor_msgs/JointState, geometry_msgs/WrenchStamped, std_msgs/Float64MultiArray
(with an empty layout), and visualization_msgs/MarkerArray of :class:`MarkerSpec` (no per-point
colours, textures, UV coordinates, text or meshes).
"""
from __future__ import annotations

import struct
from typing import NamedTuple

import numpy as np

_ENCAPSULATION = b"\x00\x01\x00\x00"  # CDR_LE
_U32 = struct.Struct("<I")
_TIME = struct.Struct("<iI")
_I32X3 = struct.Struct("<iii")
_F32X4 = struct.Struct("<ffff")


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


def stamp_ns(data: bytes) -> int:
    """The header stamp [ns] of a serialized message that starts with a std_msgs/Header."""
    sec, nanosec = _TIME.unpack_from(data, len(_ENCAPSULATION))
    return sec * 1_000_000_000 + nanosec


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


class MarkerSpec(NamedTuple):
    """One visualization_msgs/Marker (action ADD, id 0, no lifetime), frame and stamp given by
    the array."""

    ns: str
    type: int
    points: np.ndarray                  # (k, 3) [m]
    scale: tuple[float, float, float]
    color: tuple[float, float, float, float]
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)


def marker_array(t_ns: int, frame_id: str, markers: list[MarkerSpec]) -> bytes:
    b = _Buffer()
    b.u32(len(markers))
    for m in markers:
        b.header(t_ns, frame_id)
        b.string(m.ns)
        b.raw(_I32X3.pack(0, m.type, 0), 4)                   # id, type, action ADD
        b.raw(np.array([*m.position, 0.0, 0.0, 0.0, 1.0, *m.scale], "<f8").tobytes(), 8)
        b.raw(_F32X4.pack(*m.color), 4)
        b.raw(_TIME.pack(0, 0), 4)                            # lifetime: forever
        b.raw(b"\x00", 1)                                     # frame_locked
        points = np.ascontiguousarray(m.points, dtype="<f8").reshape(-1, 3)
        b.u32(len(points))
        if len(points):
            b.raw(points.tobytes(), 8)
        b.u32(0)                                              # colors
        b.string("")                                          # texture_resource
        b.header(0, "")                                       # texture: header, format, data
        b.string("")
        b.u32(0)
        b.u32(0)                                              # uv_coordinates
        b.string("")                                          # text
        b.string("")                                          # mesh_resource
        b.string("")                                          # mesh_file: filename, data
        b.u32(0)
        b.raw(b"\x00", 1)                                     # mesh_use_embedded_materials
    return b.bytes()
