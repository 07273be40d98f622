"""Telemetry handed from a node's process to the recorder's through shared memory (pure: no ROS):
what keeps the recorder off the control path of a run with one process per node. The node's
per-sample step writes its messages' bytes into a :class:`MessageRing` in the same compiled call
(:mod:`robotctl_ros.kernels.ring`: a few hundred ns, never a wait); the recorder takes them every
few milliseconds and writes them to the bag, with the log times the node gave them (its clock
at the handover). No DDS message and no callback in the recorder per sample.

A ring is a POSIX shared-memory segment that the launcher creates and unlinks (it outlives the
nodes, so nothing is lost when one exits first): the header, the *manifest* (which topics the
writer puts on which channel, their types and the QoS its publishers offer, as JSON, written
once by the writer) and the records. ``robotctl run`` names each node's ring in its parameters
(``<node>.telemetry.ring``) and the recorder's (``recorder.rings``); a node started without
one publishes its telemetry on DDS, as it does for any outside subscriber.
"""
from __future__ import annotations

import json
import struct
from multiprocessing import resource_tracker, shared_memory

import numpy as np

from robotctl_ros.errors import RobotctlError
from robotctl_ros.kernels.ring import (
    CAPACITY,
    CLOSED,
    HEADER,
    LOST,
    READY,
    RECORDS,
    ring_put,
    ring_take,
)

#: bytes of the manifest area (a length, then JSON)
MANIFEST = 16384
#: the default capacity of a ring's record area: 20 s of a 7-joint arm's telemetry at 1 kHz
CAPACITY_BYTES = 64 * 2**20
#: records one take copies out at most
TAKE_RECORDS = 65536
_LEN = struct.Struct("<I")
#: the rings this process made (and will unlink)
_CREATED: set[str] = set()


def no_ring() -> tuple[np.ndarray, np.ndarray]:
    """What a step takes for a ring where it has none (a capacity of 0: nothing handed)."""
    return np.zeros(HEADER, np.int64), np.zeros(0, np.uint8)


class RingError(RobotctlError, RuntimeError):
    """A ring cannot be made or opened (the message names it and says what to do)."""


class MessageRing:
    """One writer's ring of serialized messages (:mod:`robotctl_ros.kernels.ring`)."""

    def __init__(self, shm: shared_memory.SharedMemory, owner: bool):
        self.shm, self.owner, self.name = shm, owner, shm.name
        self.header = np.ndarray((HEADER,), np.int64, shm.buf, 0)
        capacity = shm.size - HEADER * 8 - MANIFEST
        self.area = np.ndarray((capacity,), np.uint8, shm.buf, HEADER * 8 + MANIFEST)
        self._manifest = np.ndarray((MANIFEST,), np.uint8, shm.buf, HEADER * 8)
        self.channels: dict[str, int] = {}
        #: what a step takes: (header, record area)
        self.ring = (self.header, self.area)
        self._out = self._index = None

    @classmethod
    def create(cls, name: str, capacity: int = CAPACITY_BYTES) -> MessageRing:
        """A new ring ``name`` (the launcher's: it alone unlinks it, :meth:`release`)."""
        capacity -= capacity % 8
        try:
            shm = shared_memory.SharedMemory(name=name, create=True,
                                             size=HEADER * 8 + MANIFEST + capacity)
        except FileExistsError:
            raise RingError(f"telemetry ring {name} exists already (another run, or one that "
                            f"was killed: remove /dev/shm/{name})") from None
        _CREATED.add(shm._name)
        ring = cls(shm, True)
        ring.header[:] = 0
        ring.header[CAPACITY] = capacity
        return ring

    @classmethod
    def attach(cls, name: str) -> MessageRing:
        """The ring ``name`` the launcher made (a RingError if there is none)."""
        try:
            shm = shared_memory.SharedMemory(name=name)
        except FileNotFoundError:
            raise RingError(f"telemetry ring {name}: no such shared memory (robotctl run "
                            f"makes it; a node started by hand has none: leave "
                            f"telemetry.ring empty)") from None
        if shm._name not in _CREATED:   # (the launcher unlinks it; this process's tracker
            resource_tracker.unregister(shm._name, "shared_memory")   # must not)
        return cls(shm, False)

    # -- the writer's side ----------------------------------------------------------------
    def declare(self, topics: list[tuple[str, str, dict]]) -> None:
        """The writer's topics (absolute name, message type, offered QoS as a dict), on
        channels 0, 1, ...: the manifest the recorder reads."""
        text = json.dumps([list(t) for t in topics]).encode()
        if len(text) + 4 > MANIFEST:
            raise RingError(f"telemetry ring {self.name}: {len(topics)} topics do not fit its "
                            f"manifest ({MANIFEST} bytes)")
        self._manifest[4:4 + len(text)] = np.frombuffer(text, np.uint8)
        self._manifest[:4] = np.frombuffer(_LEN.pack(len(text)), np.uint8)
        self.channels = {name: i for i, (name, _, _) in enumerate(topics)}

    def put(self, topic: str, log_ns: int, data) -> bool:
        """One message (bytes) from Python (the compiled steps put theirs themselves)."""
        raw = np.frombuffer(data, np.uint8)
        return bool(ring_put(self.header, self.area, self.channels[topic], log_ns, raw, 0,
                             raw.size))

    def close(self) -> None:
        """No more records: the recorder takes what is left and stops waiting for more."""
        self.header[CLOSED] = 1

    # -- the recorder's side --------------------------------------------------------------
    def manifest(self) -> list[tuple[str, str, dict]] | None:
        """The writer's topics, or None before it declared them."""
        size = _LEN.unpack(bytes(self._manifest[:4]))[0]
        if not size:
            return None
        return [tuple(t) for t in json.loads(bytes(self._manifest[4:4 + size]))]

    def take(self) -> list[tuple[int, int, bytes]]:
        """The records written since the last take: (channel, log time [ns], bytes)."""
        if self._out is None:
            self._out = np.empty(self.area.size, np.uint8)
            self._index = np.empty((TAKE_RECORDS, 4), np.int64)
        out, index = self._out, self._index
        records = []
        while True:
            count = ring_take(self.header, self.area, out, index)
            records += [(int(c), int(t), out[s:s + n].tobytes()) for c, t, s, n in index[:count]]
            if count < len(index):
                return records

    @property
    def closed(self) -> bool:
        return bool(self.header[CLOSED])

    @property
    def ready(self) -> bool:
        """Whether the reader has attached and listens (what a writer may wait for)."""
        return bool(self.header[READY])

    def set_ready(self) -> None:
        self.header[READY] = 1

    @property
    def lost(self) -> int:
        """Records the writer dropped because the ring was full."""
        return int(self.header[LOST])

    @property
    def records(self) -> int:
        return int(self.header[RECORDS])

    def release(self) -> None:
        self.header = self.area = self._manifest = self.ring = None
        self.shm.close()
        if self.owner:
            self.shm.unlink()
            _CREATED.discard(self.shm._name)
