"""Telemetry of the in-process control loop, handed to a helper process (pure: no ROS).

Publishing costs tens to hundreds of µs per message here, and a process's DDS threads then
compete with its loop for the CPU, so the loop does not publish: per telemetry sample it writes
one row of numbers into a shared-memory ring (a few µs) and the telemetry process
(:mod:`robotctl_ros.nodes.telemetry_node`) serializes and publishes the contract messages, the
way ros2_control hands its state to a non-realtime publisher thread.

A row is :class:`TelemetryFields`' layout: the sample index k (the stamp is epoch + k·T), what
to do with it (publish the contract messages, draw a robot_markers frame), then what the sample
read and commanded. The ring (:class:`TelemetryRing`): a
header of int64 (rows written, epoch [ns], period [ns], closed, rows lost, readers) and
``slots`` rows; the writer fills a row, then publishes the new count under the counter's lock
(its release orders the row before the count on any CPU), the reader takes the count under the
lock, then the rows. A reader more than ``slots`` rows behind loses the oldest, counted in the
header, never silently.
"""
from __future__ import annotations

from dataclasses import dataclass
from multiprocessing import shared_memory

import numpy as np

#: header entries
COUNT, EPOCH, PERIOD, CLOSED, LOST, READERS = range(6)
HEADER = 8
#: what a row asks for
TELEMETRY, FRAME = 1, 2


@dataclass(frozen=True)
class TelemetryFields:
    """The row layout of one loop: widths of each field, from what the arm and the law give."""

    n: int                  # joints
    velocity: bool          # joint_states carries q̇
    wrench: bool            # a wrench is measured
    truth: int              # ground-truth coordinates (0: not a simulator)
    outputs: int            # plant outputs
    observer: bool          # an observer's rate estimate
    reference: int          # reference coordinates
    signals: int            # law signals

    def widths(self) -> list[tuple[str, int]]:
        n = self.n
        return [("k", 1), ("flags", 1), ("q", n), ("dq", n if self.velocity else 0),
                ("effort", n), ("wrench", 6 if self.wrench else 0), ("truth_q", self.truth),
                ("truth_dq", self.truth), ("u_applied", n if self.truth else 0),
                ("outputs", self.outputs), ("dq_est", n if self.observer else 0),
                ("u", n), ("qd", self.reference), ("dqd", self.reference),
                ("signals", self.signals)]

    def slices(self) -> dict[str, slice]:
        out, at = {}, 0
        for name, width in self.widths():
            out[name] = slice(at, at + width)
            at += width
        return out

    @property
    def width(self) -> int:
        return sum(w for _, w in self.widths())

    def row(self, k: int, flags: int, s) -> np.ndarray:
        """The row of sample k from a :class:`~robotctl_ros.hardware.cycle.CycleSample`;
        ``flags``: :data:`TELEMETRY` (publish the contract messages) | :data:`FRAME` (draw)."""
        parts = [(k, float(flags)), s.q, s.dq if self.velocity else (), s.effort,
                 s.wrench if self.wrench else ()]
        if self.truth:
            parts += [s.truth[1], s.truth[2], s.truth[3]]
        parts += [s.outputs if self.outputs else (), s.dq_est if self.observer else (), s.u,
                  s.out.desired.q, s.out.desired.dq, s.out.signals]
        return np.concatenate([np.asarray(p, dtype=float) for p in parts])


class TelemetryRing:
    """Rows from the loop to the telemetry process through shared memory."""

    def __init__(self, shm: shared_memory.SharedMemory, width: int, slots: int, lock,
                 owner: bool):
        self.shm, self.width, self.slots, self.lock, self.owner = shm, width, slots, lock, owner
        self.header = np.ndarray((HEADER,), np.int64, shm.buf, 0)
        self.rows = np.ndarray((slots, width), np.float64, shm.buf, HEADER * 8)
        self.taken = 0

    @classmethod
    def create(cls, width: int, slots: int, period_ns: int, lock):
        """A new ring (``lock``: a multiprocessing lock both processes share)."""
        shm = shared_memory.SharedMemory(create=True, size=HEADER * 8 + slots * width * 8)
        ring = cls(shm, width, slots, lock, True)
        ring.header[:] = 0
        ring.header[PERIOD] = period_ns
        return ring

    @classmethod
    def attach(cls, name: str, width: int, slots: int, lock):
        """The ring ``name`` created by another process (which alone unlinks it)."""
        try:
            shm = shared_memory.SharedMemory(name=name, track=False)      # Python >= 3.13
        except TypeError:     # (older: registered again with the resource tracker a spawned
            shm = shared_memory.SharedMemory(name=name)   # process shares with its parent,
        return cls(shm, width, slots, lock, False)        # which unlinks it once)

    # -- the loop's side ------------------------------------------------------------------
    def start(self, epoch_ns: int) -> None:
        """The stamp of sample 0 (wall clock [ns]), before the first row."""
        self.header[EPOCH] = epoch_ns

    def put(self, row: np.ndarray) -> None:
        i = int(self.header[COUNT])
        self.rows[i % self.slots] = row
        with self.lock:
            self.header[COUNT] = i + 1

    def put_taken(self, k: int, flags: int, source: np.ndarray, index: np.ndarray) -> None:
        """A row of sample k made of ``source[index]`` (a record row's telemetry columns,
        gathered straight into the slot)."""
        i = int(self.header[COUNT])
        slot = self.rows[i % self.slots]
        slot[0], slot[1] = k, flags
        np.take(source, index, out=slot[2:])
        with self.lock:
            self.header[COUNT] = i + 1

    def close(self) -> None:
        """No more rows: the reader drains what is left and stops."""
        with self.lock:
            self.header[CLOSED] = 1

    def release(self) -> None:
        self.header = self.rows = None
        self.shm.close()
        if self.owner:
            self.shm.unlink()

    # -- the telemetry process's side -----------------------------------------------------
    def take(self) -> tuple[np.ndarray, bool]:
        """(the rows written since the last take, oldest first; whether the writer closed);
        rows overwritten before they were taken are counted in the header's LOST."""
        with self.lock:
            count, closed = int(self.header[COUNT]), bool(self.header[CLOSED])
        start = max(self.taken, count - self.slots)
        if start > self.taken:
            self.header[LOST] += start - self.taken
        rows = self.rows[np.arange(start, count) % self.slots]    # (a copy)
        with self.lock:
            now = int(self.header[COUNT])
        torn = min(max(0, now - self.slots - start), len(rows))  # overwritten while copied
        if torn:
            self.header[LOST] += torn
            rows = rows[torn:]
        self.taken = count
        return rows, closed
