"""Fast CDR (little-endian, XCDR1) encoders for the contract's message types.

The offline runner writes seven messages per sample; rosbags' generic pure-Python serialiser
made that the dominant cost. These encoders produce the same bytes (``test_cdr.py`` compares
them with ``rosbags`` on random messages) for: builtin_interfaces/Time inside rosgraph_msgs/Clock,
std_msgs/Header, sensor_msgs/JointState, geometry_msgs/WrenchStamped, std_msgs/Float64MultiArray
(its layout empty, or one dimension whose label names the joints: :func:`joint_label`), and
visualization_msgs/MarkerArray of :class:`MarkerSpec` (no per-point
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
        self.arrays: list[int] = []   # where each sequence<double>'s values start (payload)
        self.sizes: list[int] = []    # and how many there are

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
        self.arrays.append(self.size + (-self.size % 8))   # (no padding when empty)
        self.sizes.append(arr.size)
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
    return _joint_state(t_ns, names, position, velocity, effort, frame_id).bytes()


def _joint_state(t_ns, names, position, velocity, effort, frame_id) -> _Buffer:
    b = _Buffer()
    b.header(t_ns, frame_id)
    b.u32(len(names))
    for name in names:
        b.string(name)
    b.doubles(position)
    b.doubles(velocity)
    b.doubles(effort)
    return b


def _wrench_stamped(t_ns: int, wrench, frame_id: str) -> _Buffer:
    b = _Buffer()
    b.header(t_ns, frame_id)
    b._pad(8)
    b.arrays.append(b.size)
    b.sizes.append(6)
    b.raw(np.ascontiguousarray(wrench, dtype="<f8").tobytes(), 8)
    return b


def wrench_stamped(t_ns: int, wrench, frame_id: str) -> bytes:
    return _wrench_stamped(t_ns, wrench, frame_id).bytes()


#: how a command's ``layout.dim[0].label`` lists the joints its values are for, in order
JOINT_LABEL_SEPARATOR = ","


def joint_label(joint_names) -> str:
    """The label of a command's one layout dimension: its joints in order, comma-separated
    (``joint1,joint2,joint3``); forward_command_controller ignores the layout, plant_sim and the
    example driver refuse a command labelled in another order than theirs."""
    return JOINT_LABEL_SEPARATOR.join(joint_names)


def _float64_multi_array(data, label: str = "") -> _Buffer:
    """std_msgs/Float64MultiArray: with ``label``, one layout dimension (label, size = stride =
    the values' count); without, an empty layout."""
    b = _Buffer()
    n = len(data)
    if label:
        b.u32(1)  # layout.dim: one MultiArrayDimension
        b.string(label)
        b.u32(n)  # size
        b.u32(n)  # stride
    else:
        b.u32(0)  # layout.dim: empty
    b.u32(0)  # layout.data_offset
    b.doubles(data)
    return b


def float64_multi_array(data, label: str = "") -> bytes:
    return _float64_multi_array(data, label).bytes()


# -- in bulk: N messages of one fixed layout (the same names and array sizes) at once --------

def _block(template: _Buffer, stamps_ns: np.ndarray | None,
           arrays: list[np.ndarray]) -> np.ndarray:
    """(N, size) uint8: the template's bytes per row, stamp and double arrays filled in."""
    data = template.bytes()
    n = len(arrays[0]) if arrays else len(stamps_ns)
    out = np.tile(np.frombuffer(data, np.uint8), (n, 1))
    base = len(_ENCAPSULATION)
    if stamps_ns is not None:
        sec, nsec = np.divmod(np.asarray(stamps_ns, np.int64), 1_000_000_000)
        out[:, base:base + 4] = sec.astype("<i4").view(np.uint8).reshape(n, 4)
        out[:, base + 4:base + 8] = nsec.astype("<u4").view(np.uint8).reshape(n, 4)
    for start, values in zip(template.arrays, arrays, strict=True):
        values = np.ascontiguousarray(values, dtype="<f8").reshape(n, -1)
        if values.shape[1]:
            at = base + start
            out[:, at:at + 8 * values.shape[1]] = values.view(np.uint8)
    return out


def joint_state_block(stamps_ns, names, position, velocity=None, effort=None,
                      frame_id: str = "") -> np.ndarray:
    """N sensor_msgs/JointState at once: position, velocity, effort (N, ·) or None (empty)."""
    n = len(stamps_ns)
    arrays = [np.zeros((n, 0)) if a is None else np.asarray(a) for a in (position, velocity,
                                                                         effort)]
    template = _joint_state(0, names, *(np.zeros(a.shape[1]) for a in arrays), frame_id)
    return _block(template, stamps_ns, arrays)


def wrench_stamped_block(stamps_ns, wrench, frame_id: str) -> np.ndarray:
    """N geometry_msgs/WrenchStamped at once, wrench (N, 6)."""
    return _block(_wrench_stamped(0, np.zeros(6), frame_id), stamps_ns, [wrench])


def float64_multi_array_block(data, label: str = "") -> np.ndarray:
    """N std_msgs/Float64MultiArray at once, data (N, k), each with ``label`` (or none)."""
    data = np.asarray(data)
    return _block(_float64_multi_array(np.zeros(data.shape[1]), label), None, [data])


def clock_block(stamps_ns) -> np.ndarray:
    """N rosgraph_msgs/Clock at once."""
    n = len(stamps_ns)
    out = np.zeros((n, len(_ENCAPSULATION) + 8), np.uint8)
    out[:, :4] = np.frombuffer(_ENCAPSULATION, np.uint8)
    sec, nsec = np.divmod(np.asarray(stamps_ns, np.int64), 1_000_000_000)
    out[:, 4:8] = sec.astype("<i4").view(np.uint8).reshape(n, 4)
    out[:, 8:12] = nsec.astype("<u4").view(np.uint8).reshape(n, 4)
    return out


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


# -- one message of a fixed layout, from a template: for loops that publish serialized ----------

class Layout:
    """One message layout (names and array sizes fixed), encoded by writing the stamp and the
    doubles into a copy of a template: a few µs, where building and converting an rclpy message
    costs tens (a deadline loop publishes the bytes)."""

    def __init__(self, template: _Buffer, stamped: bool = True):
        self._data = bytearray(template.bytes())
        at = [len(_ENCAPSULATION) + a for a in template.arrays]
        #: each sequence's doubles, a view into the message (little-endian float64)
        self._views = [np.frombuffer(self._data, "<f8", n, a) if n else np.empty(0)
                       for a, n in zip(at, template.sizes, strict=True)]
        self._stamped = stamped

    def encode(self, t_ns: int, *arrays) -> bytes:
        """The message with stamp ``t_ns`` (ignored if unstamped) and ``arrays`` (one per
        sequence of the template, of its size)."""
        data = self._data
        if self._stamped:
            _TIME.pack_into(data, len(_ENCAPSULATION), *divmod(t_ns, 1_000_000_000))
        for view, values in zip(self._views, arrays, strict=True):
            if len(values) != view.size:
                raise ValueError(f"{len(values)} values for a sequence of {view.size}")
            view[:] = values
        return bytes(data)


def joint_state_layout(names, n_position: int, n_velocity: int, n_effort: int,
                       frame_id: str = "") -> Layout:
    z = np.zeros
    return Layout(_joint_state(0, names, z(n_position), z(n_velocity), z(n_effort), frame_id))


def wrench_stamped_layout(frame_id: str) -> Layout:
    return Layout(_wrench_stamped(0, np.zeros(6), frame_id))


def float64_multi_array_layout(n: int, label: str = "") -> Layout:
    return Layout(_float64_multi_array(np.zeros(n), label), stamped=False)


class Templates:
    """The serialized messages one node publishes, each from a :class:`Layout` made at its
    first use (and again if its sizes change): what the nodes publish every sample."""

    def __init__(self):
        self._layouts: dict[str, tuple[tuple, Layout]] = {}

    def joint_state(self, key: str, names, t_ns: int, position, velocity=None, effort=None,
                    frame_id: str = "") -> bytes:
        """A sensor_msgs/JointState (velocity, effort: None for empty)."""
        arrays = [() if a is None else a for a in (position, velocity, effort)]
        sizes = tuple(len(a) for a in arrays)
        entry = self._layouts.get(key)
        if entry is None or entry[0] != sizes:
            entry = self._layouts[key] = (sizes, joint_state_layout(names, *sizes, frame_id))
        return entry[1].encode(t_ns, *arrays)

    def wrench(self, t_ns: int, wrench, frame_id: str) -> bytes:
        entry = self._layouts.get("wrench")
        if entry is None or entry[0] != frame_id:
            entry = self._layouts["wrench"] = (frame_id, wrench_stamped_layout(frame_id))
        return entry[1].encode(t_ns, wrench)

    def command(self, u, label: str = "") -> bytes:
        """A std_msgs/Float64MultiArray of ``u``, labelled ``label`` (:func:`joint_label`)."""
        entry = self._layouts.get("command")
        if entry is None or entry[0] != (len(u), label):
            entry = self._layouts["command"] = ((len(u), label),
                                                float64_multi_array_layout(len(u), label))
        return entry[1].encode(0, u)


# -- a node's messages for its compiled step: templates in one buffer --------------------------

def clock_template() -> _Buffer:
    """rosgraph_msgs/Clock (its time at the place of a header's stamp)."""
    b = _Buffer()
    b.raw(_TIME.pack(0, 0), 4)
    return b


def joint_state_template(names, n_position: int, n_velocity: int, n_effort: int,
                         frame_id: str = "") -> _Buffer:
    z = np.zeros
    return _joint_state(0, names, z(n_position), z(n_velocity), z(n_effort), frame_id)


def wrench_stamped_template(frame_id: str) -> _Buffer:
    return _wrench_stamped(0, np.zeros(6), frame_id)


def float64_multi_array_template(n: int, label: str = "") -> _Buffer:
    return _float64_multi_array(np.zeros(n), label)


class Outbox:
    """A node's per-sample messages for its compiled step
    (:mod:`robotctl_ros.kernels.cdr`): the templates laid out once in one buffer, each
    starting 4 bytes before an 8-byte boundary (so its doubles are aligned float64 of the
    buffer), with the table of where each one's stamp and double sequences are; the step
    writes the values in place, :meth:`message` copies one out."""

    def __init__(self, templates: list[_Buffer | None], stamped: list[bool]):
        """``templates``: one per message the step writes (None: a message this node does not
        have, kept so the indices stay the step's); ``stamped``: whether each carries a
        header stamp (or a Clock's time) at its start."""
        from robotctl_ros.kernels.cdr import LAYOUT_WIDTH, SEQ, SIZE, STAMP, START
        self.layout = np.full((len(templates), LAYOUT_WIDTH), -1, np.int64)
        self.layout[:, SEQ + 1::2] = 0
        at, parts = 4, []
        for m, (t, stamp) in enumerate(zip(templates, stamped, strict=True)):
            if t is None:
                continue
            data = t.bytes()
            self.layout[m, START], self.layout[m, SIZE] = at, len(data)
            if stamp:
                self.layout[m, STAMP] = (at + 4) // 4
            for j, (start, count) in enumerate(zip(t.arrays, t.sizes, strict=True)):
                self.layout[m, SEQ + 2 * j] = (at + 4 + start) // 8
                self.layout[m, SEQ + 2 * j + 1] = count
            parts.append((at, data))
            at += len(data) + (-(at + len(data) - 4) % 8)
        self.buffer = np.zeros(at + -at % 8, np.uint8)
        for start, data in parts:
            self.buffer[start:start + len(data)] = np.frombuffer(data, np.uint8)
        self.f64 = self.buffer.view(np.float64)
        self.i32 = self.buffer.view(np.int32)
        #: what a step takes: (bytes, float64 view, int32 view, layout)
        self.box = (self.buffer, self.f64, self.i32, self.layout)

    def view(self, m: int) -> np.ndarray:
        """Message m's bytes in the buffer (a view: what the step writes next changes it)."""
        start, size = self.layout[m, 0], self.layout[m, 1]
        return self.buffer[start:start + size]

    def message(self, m: int) -> bytes:
        """Message m as it stands, copied out (what a publisher takes)."""
        return self.view(m).tobytes()


def joint_state_names(raw) -> list[str]:
    """The ``name`` list of a serialized sensor_msgs/JointState (a ValueError if it is not
    one)."""
    data = bytes(raw)
    at = 16 + _U32.unpack_from(data, 12)[0]
    at += -(at - 4) % 4
    count, at = _U32.unpack_from(data, at)[0], at + 4
    names = []
    for _ in range(count):
        at += -(at - 4) % 4
        size = _U32.unpack_from(data, at)[0]
        names.append(data[at + 4:at + 3 + size].decode())
        at += 4 + size
    return names


def wrench_of(raw) -> tuple[int, np.ndarray]:
    """(stamp [ns], (fx, fy, fz, tx, ty, tz)) of a serialized geometry_msgs/WrenchStamped (a
    ValueError if it is not one)."""
    data = bytes(raw)
    at = 16 + _U32.unpack_from(data, 12)[0]
    at += -(at - 4) % 8
    if at + 48 > len(data):
        raise ValueError("not a geometry_msgs/WrenchStamped: too short")
    return stamp_ns(data), np.frombuffer(data, "<f8", 6, at).copy()
