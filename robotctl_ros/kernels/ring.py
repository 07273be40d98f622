"""A single-producer, single-consumer ring of serialized messages in shared memory, compiled:
what a node's per-sample step hands its telemetry to the recorder through
(:class:`robotctl_ros.bag.handoff.MessageRing`), in the same call, never blocking and never
waiting.

The ring is an int64 header (:data:`HEADER`: bytes written and taken, records lost, closed,
capacity) and a byte area. A record is (channel u32, size u32, log time i64 [ns], the
message, zeros to the next 8 bytes); one that would run past the end is preceded by a wrap
mark (channel :data:`WRAP`) and starts at 0. The writer puts the record, then (a release
fence) advances ``written``; the reader reads ``written`` (an acquire fence), copies the
records out, then advances ``taken``. A record that does not fit beside the untaken ones is
dropped and counted in ``lost``, never written over what the reader has not taken.
"""
from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.core.extending import intrinsic

#: header entries (int64); READY: the reader has attached and is listening
WRITTEN, TAKEN, LOST, CLOSED, CAPACITY, RECORDS, READY = range(7)
HEADER = 8
#: a record's head: channel, size, log time
RECORD_HEAD = 16
#: the channel of a wrap mark: the next record starts at 0
WRAP = 0xFFFFFFFF


@intrinsic
def fence(typingctx):
    """A sequentially consistent memory fence (stores before it are seen before those after
    it, on any CPU)."""
    def codegen(context, builder, signature, args):
        builder.fence("seq_cst")
        return context.get_dummy_value()
    return types.void(), codegen


@njit(cache=True, nogil=True)
def _put_u32(buf, at, value):
    for b in range(4):
        buf[at + b] = (value >> (8 * b)) & 0xFF


@njit(cache=True, nogil=True)
def _put_i64(buf, at, value):
    for b in range(8):
        buf[at + b] = (value >> (8 * b)) & 0xFF


@njit(cache=True, nogil=True)
def ring_put(header, area, channel, log_ns, data, start, size):
    """The record (channel, log_ns, data[start:start + size]) into the ring; False (and
    counted lost) if it does not fit beside the records not taken yet."""
    capacity = header[CAPACITY]
    if capacity == 0:
        return False
    need = RECORD_HEAD + size + (-size % 8)
    written = header[WRITTEN]
    at = written % capacity
    skip = capacity - at if at + need > capacity else 0
    fence()
    if written + skip + need - header[TAKEN] > capacity:
        header[LOST] += 1
        return False
    if skip:
        if skip >= 4:
            _put_u32(area, at, WRAP)
        at = 0
    _put_u32(area, at, channel)
    _put_u32(area, at + 4, size)
    _put_i64(area, at + 8, log_ns)
    for i in range(size):
        area[at + RECORD_HEAD + i] = data[start + i]
    for i in range(size, size + (-size % 8)):
        area[at + RECORD_HEAD + i] = 0
    fence()
    header[WRITTEN] = written + skip + need
    header[RECORDS] += 1
    return True


@njit(cache=True, nogil=True)
def _u32(buf, at):
    return (np.int64(buf[at]) | (np.int64(buf[at + 1]) << 8) | (np.int64(buf[at + 2]) << 16)
            | (np.int64(buf[at + 3]) << 24))


@njit(cache=True, nogil=True)
def ring_take(header, area, out, index):
    """The records written since the last take, copied to ``out`` (uint8, as large as the
    ring) with ``index`` rows (channel, log_ns, start in out, size) per record: how many (at
    most ``index.shape[0]``; the rest stays for the next take). ``taken`` advances past
    them."""
    fence()
    written, taken, capacity = header[WRITTEN], header[TAKEN], header[CAPACITY]
    count, used = 0, 0
    while taken < written and count < index.shape[0]:
        at = taken % capacity
        if capacity - at < RECORD_HEAD or _u32(area, at) == WRAP:
            taken += capacity - at
            continue
        size = _u32(area, at + 4)
        log_ns = np.int64(0)
        for b in range(8):
            log_ns |= np.int64(area[at + 8 + b]) << (8 * b)
        index[count, 0] = _u32(area, at)
        index[count, 1] = log_ns
        index[count, 2] = used
        index[count, 3] = size
        for i in range(size):
            out[used + i] = area[at + RECORD_HEAD + i]
        used += size
        count += 1
        taken += RECORD_HEAD + size + (-size % 8)
    fence()
    header[TAKEN] = taken
    return count
