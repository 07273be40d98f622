"""CDR (little-endian, XCDR1) of the contract's fixed-layout messages, compiled: what the nodes'
per-sample steps (:mod:`robotctl_ros.kernels.steps`) read and write in the same call as the
law or the plant.

Writing: a node's messages are templates laid out once in one buffer (an *outbox*,
:class:`robotctl_ros.bag.cdr.Outbox`), each starting 4 bytes before an 8-byte boundary so that
its doubles (aligned to 8 from the payload, which follows the 4-byte encapsulation header) are
aligned float64 of the buffer: a step writes a message's stamp into the buffer's int32 view
and its values into its float64 view, at the indices of the ``layout`` table (a row per
message: :data:`START`, :data:`SIZE`, :data:`STAMP`, then (index, count) per double sequence
from :data:`SEQ`).

Reading: :func:`read_joint_state` parses a sensor_msgs/JointState from any bytes, every read
bounds-checked (a malformed message is refused, never read past its end), and takes the joints
by name through an index map the caller made for the message's name block (:data:`NEW_NAMES`
when the block is not the one it was made for); :func:`read_command` a
std_msgs/Float64MultiArray, its layout label compared with the receiver's.
"""
from __future__ import annotations

from enum import IntEnum

import numpy as np
from numba import njit

#: the columns of an outbox's layout table
START, SIZE, STAMP, SEQ = 0, 1, 2, 3
#: double sequences a layout row has room for (JointState: position, velocity, effort)
SEQUENCES = 3
LAYOUT_WIDTH = SEQ + 2 * SEQUENCES


class ReadStatus(IntEnum):
    """What :func:`read_joint_state` and :func:`read_command` found."""

    OK = 0
    MALFORMED = 1           # not a message of the type: its fields run past its end
    NEW_NAMES = 2           # its name block is not the one the index map was made for
    SIZES = 3               # names and positions (or velocities) differ in number
    NON_FINITE = 4          # a position or velocity (or a command value) is not finite
    NO_EFFORT = 5           # as many efforts as names are needed, and not given
    NON_FINITE_EFFORT = 6   # an effort is not finite
    LABEL = 7               # a command labelled for other joints (or another order)
    LENGTH = 8              # a command of another length than the receiver's joints
    BEYOND_BOUND = 9        # a command value beyond the receiver's bound (0: undriven)


@njit(cache=True, nogil=True)
def put_stamp(i32, layout, m, t_ns):
    """Message m's header stamp (or a Clock's time) := t_ns [ns] (nothing if unstamped)."""
    at = layout[m, STAMP]
    if at >= 0:
        sec = t_ns // 1_000_000_000
        i32[at] = sec
        i32[at + 1] = t_ns - sec * 1_000_000_000


@njit(cache=True, nogil=True)
def put_values(f64, layout, m, j, offset, values, count):
    """Entries offset, ..., offset + count - 1 of message m's double sequence j :=
    values[:count]."""
    at = layout[m, SEQ + 2 * j] + offset
    for i in range(count):
        f64[at + i] = values[i]


@njit(cache=True, nogil=True)
def _u32(raw, at):
    """The little-endian uint32 at raw[at], as an int64."""
    return (np.int64(raw[at]) | (np.int64(raw[at + 1]) << 8) | (np.int64(raw[at + 2]) << 16)
            | (np.int64(raw[at + 3]) << 24))


@njit(cache=True, nogil=True)
def _align(at, size):
    """``at`` rounded up to ``size`` from the payload's start (byte 4)."""
    return 4 + -(-(at - 4) // size) * size


@njit(cache=True, nogil=True)
def _double(raw, at, one, one_bytes):
    """The little-endian float64 at raw[at] (``one``: a float64[1], ``one_bytes`` its bytes)."""
    for b in range(8):
        one_bytes[b] = raw[at + b]
    return one[0]


@njit(cache=True, nogil=True)
def _sequence(raw, at):
    """(where a sequence<double>'s values start, their count, where it ends), or -1's."""
    at = _align(at, 4)
    if at + 4 > raw.size:
        return -1, -1, -1
    count = _u32(raw, at)
    at = _align(at + 4, 8) if count else at + 4
    end = at + 8 * count
    if end > raw.size:
        return -1, -1, -1
    return at, count, end


@njit(cache=True, nogil=True)
def stamp_of(raw):
    """The header stamp [ns] of a message that starts with a std_msgs/Header (-1: too short)."""
    if raw.size < 12:
        return -1
    sec = _u32(raw, 4)
    if sec >= 2**31:                    # (int32)
        sec -= 2**32
    return sec * 1_000_000_000 + _u32(raw, 8)


@njit(cache=True, nogil=True)
def name_block(raw):
    """(start, end) of a JointState's ``name`` sequence (count included), or (-1, -1)."""
    if raw.size < 16:
        return -1, -1
    at = 16 + _u32(raw, 12)                         # past the frame_id
    at = _align(at, 4)
    if at + 4 > raw.size:
        return -1, -1
    start = at
    count = _u32(raw, at)
    at += 4
    for _ in range(count):
        at = _align(at, 4)
        if at + 4 > raw.size:
            return -1, -1
        at += 4 + _u32(raw, at)
        if at > raw.size:
            return -1, -1
    return start, at


@njit(cache=True, nogil=True)
def read_joint_state(raw, names, index, need_velocity, need_effort, q, dq, effort, one,
                     one_bytes):
    """The joints of ``index`` (positions in the message, the receiver's order) from the
    JointState ``raw`` (uint8) into q, q̇ (NaN where the message carries no velocity) and the
    effort (where ``need_effort``); ``names``: the name block (uint8) ``index`` was made for.
    Its :class:`ReadStatus`; finiteness checked on q, on q̇ where ``need_velocity``, on the
    effort where ``need_effort``."""
    start, end = name_block(raw)
    if start < 0:
        return ReadStatus.MALFORMED
    if end - start != names.size:
        return ReadStatus.NEW_NAMES
    for i in range(names.size):
        if raw[start + i] != names[i]:
            return ReadStatus.NEW_NAMES
    count = _u32(raw, start)
    p_at, p_n, at = _sequence(raw, end)
    if p_at < 0:
        return ReadStatus.MALFORMED
    v_at, v_n, at = _sequence(raw, at)
    if v_at < 0:
        return ReadStatus.MALFORMED
    e_at, e_n, at = _sequence(raw, at)
    if e_at < 0:
        return ReadStatus.MALFORMED
    if p_n != count or (need_velocity and v_n != count) or (v_n != 0 and v_n != count):
        return ReadStatus.SIZES
    for j in range(index.size):
        i = index[j]
        q[j] = _double(raw, p_at + 8 * i, one, one_bytes)
        dq[j] = _double(raw, v_at + 8 * i, one, one_bytes) if v_n else np.nan
        if not np.isfinite(q[j]) or (need_velocity and not np.isfinite(dq[j])):
            return ReadStatus.NON_FINITE
    if need_effort:
        if e_n != count:
            return ReadStatus.NO_EFFORT
        for j in range(index.size):
            effort[j] = _double(raw, e_at + 8 * index[j], one, one_bytes)
            if not np.isfinite(effort[j]):
                return ReadStatus.NON_FINITE_EFFORT
    return ReadStatus.OK


@njit(cache=True, nogil=True)
def read_command(raw, label, bound, u, one, one_bytes):
    """The std_msgs/Float64MultiArray ``raw`` into u (the receiver's joints, in order): its
    layout's first label, if it has one, must be ``label`` (uint8: the receiver's joints,
    comma-separated), its values finite, as many as u, and |u_i| <= ``bound`` (0 on an
    undriven coordinate, inf: any). Its :class:`ReadStatus` (BEYOND_BOUND also for a
    non-zero value on an undriven coordinate: the caller's slow path says which)."""
    if raw.size < 8:
        return ReadStatus.MALFORMED
    dims = _u32(raw, 4)
    at = 8
    for d in range(dims):
        at = _align(at, 4)
        if at + 4 > raw.size:
            return ReadStatus.MALFORMED
        size = _u32(raw, at)
        if at + 4 + size > raw.size:
            return ReadStatus.MALFORMED
        if d == 0 and size > 1:                 # a label (its NUL included)
            if size - 1 != label.size:
                return ReadStatus.LABEL
            for i in range(label.size):
                if raw[at + 4 + i] != label[i]:
                    return ReadStatus.LABEL
        at = _align(at + 4 + size, 4) + 8        # past size and stride
        if at > raw.size:
            return ReadStatus.MALFORMED
    at = _align(at, 4) + 4                        # past data_offset
    d_at, d_n, _ = _sequence(raw, at)
    if d_at < 0:
        return ReadStatus.MALFORMED
    if d_n != u.size:
        return ReadStatus.LENGTH
    for i in range(u.size):
        u[i] = _double(raw, d_at + 8 * i, one, one_bytes)
        if not np.isfinite(u[i]):
            return ReadStatus.NON_FINITE
        if abs(u[i]) > bound[i]:
            return ReadStatus.BEYOND_BOUND
    return ReadStatus.OK
