"""BagWriter: a rosbag2 MCAP bag that refuses to overwrite and can be flushed on demand."""
from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np
from rosbags.interfaces import Qos
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
BAG_VERSION = 8  # rosbag2 metadata version: read by Jazzy's ros2 bag and by rosbags
#: where a chunk record's uncompressed_crc stands after the record's start (MCAP spec)
CHUNK_CRC_AT = 1 + 8 + 8 + 8 + 8
#: an MCAP message record's head: opcode, length, channel, sequence, log and publish time
_MESSAGE = struct.Struct("<BQHIQQ")


class BagError(RuntimeError):
    """A bag cannot be written or read; the message says which bag, what is wrong, what to do."""


class BagWriter:
    """Serialized messages to a new bag directory ``path``.

    Records are buffered into MCAP chunks; :meth:`flush` closes the pending chunk and pushes it
    to the OS, so after a SIGKILL everything up to the last flush can be recovered
    (``robotctl bag recover``). Chunks also close by themselves at 1 MiB (rosbags).
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f"bag {self.path} already exists; refusing to overwrite it (choose "
                           f"another output or remove it)")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._writer = Writer(self.path, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        storage = self._writer.storage
        close_chunk = storage.close_chunk
        storage.close_chunk = lambda: self._close_chunk_with_crc(close_chunk)
        self._connections: dict[str, object] = {}
        self.counts: dict[str, int] = {}

    def add_topic(self, topic: str, msgtype: str, qos: list[Qos]) -> None:
        """Register ``topic`` (absolute name) with its type and the QoS its publishers offer."""
        if topic in self._connections:
            return
        if msgtype not in TYPESTORE.types:
            raise BagError(f"{topic}: message type {msgtype} unknown to the Jazzy typestore")
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, typestore=TYPESTORE, offered_qos_profiles=qos)
        self.counts[topic] = 0

    def write(self, topic: str, t_ns: int, data: bytes | memoryview) -> None:
        """Append one CDR-serialized message received or produced at ``t_ns``: the MCAP
        message record rosbags' ``Writer.write`` appends, packed in one go (a recorder at
        10 kHz calls this tens of thousands of times a second)."""
        cid = self._connections[topic].id
        storage = self._writer.storage
        chunk = storage.chunk
        bio = chunk.bio
        chunk.msgs[cid].append((t_ns, bio.tell()))
        bio.write(_MESSAGE.pack(0x05, 22 + len(data), cid, 0, t_ns, t_ns))
        bio.write(data)
        if t_ns < chunk.message_start_time:
            chunk.message_start_time = t_ns
        if t_ns > chunk.message_end_time:
            chunk.message_end_time = t_ns
        storage.channel_stats[cid] += 1
        self._writer.counts[cid] += 1
        self.counts[topic] += 1
        if bio.tell() > 2**20:
            self._settle_times()
            storage.close_chunk()

    def write_batch(self, records: list[tuple[str, int, bytes]]) -> None:
        """Append messages (topic, log time [ns], CDR bytes) in this order: what
        :meth:`write` appends for each, packed with one join per chunk (a recorder that takes
        its messages in process collects them and writes them here at each flush)."""
        storage, pack, ids = self._writer.storage, _MESSAGE.pack, self._ids()
        start = 0
        while start < len(records):
            chunk = storage.chunk
            at = base = chunk.bio.tell()
            end, parts, index = start, [], []
            while end < len(records) and at - base < 2**20:
                topic, t_ns, data = records[end]
                index.append((ids[topic], t_ns, at))
                parts.append(pack(0x05, 22 + len(data), ids[topic], 0, t_ns, t_ns))
                parts.append(data)
                at += 31 + len(data)
                end += 1
            chunk.bio.write(b"".join(parts))
            self._index(chunk, index, records[start:end])
            start = end
            if chunk.bio.tell() > 2**20:
                self._settle_times()
                storage.close_chunk()

    def _ids(self) -> dict[str, int]:
        return {topic: conn.id for topic, conn in self._connections.items()}

    def _index(self, chunk, index: list[tuple[int, int, int]], records) -> None:
        """The chunk's message index, counts and times of records just appended to it."""
        storage, writer = self._writer.storage, self._writer
        for cid, t_ns, at in index:
            chunk.msgs[cid].append((t_ns, at))
            storage.channel_stats[cid] += 1
            writer.counts[cid] += 1
        for topic, _, _ in records:
            self.counts[topic] += 1
        times = [t for _, t, _ in index]
        chunk.message_start_time = min(chunk.message_start_time, *times)
        chunk.message_end_time = max(chunk.message_end_time, *times)

    def _settle_times(self) -> None:
        """The bag's first and last times, from the pending chunk's (what rosbags keeps per
        write; :meth:`write` leaves it to here)."""
        storage, writer, chunk = self._writer.storage, self._writer, self._writer.storage.chunk
        if not chunk.bio.tell():
            return
        storage.message_start_time = min(storage.message_start_time, chunk.message_start_time)
        storage.message_end_time = max(storage.message_end_time, chunk.message_end_time)
        writer.min_timestamp = min(writer.min_timestamp, chunk.message_start_time)
        writer.max_timestamp = max(writer.max_timestamp, chunk.message_end_time)

    def write_rows(self, stamps_ns: np.ndarray, messages: list[tuple[str, np.ndarray]]) -> None:
        """Append N samples at once: row k of each (topic, (N, size) uint8 CDR payloads) is a
        message at ``stamps_ns[k]``, written in the given topic order per sample, as N × len
        :meth:`write` calls would (same MCAP records, chunks of about 1 MiB), but built with
        numpy. Touches rosbags' MCAP storage object, like :meth:`flush`."""
        stamps = np.ascontiguousarray(stamps_ns, dtype=np.int64)
        n = len(stamps)
        if n == 0:
            return
        # MCAP message record: opcode, length (u64), channel (u16), sequence (u32), log and
        # publish time (u64 each), data
        sizes = [31 + data.shape[1] for _, data in messages]
        width = sum(sizes)
        rows = np.empty((n, width), np.uint8)
        stamp_bytes = stamps.astype("<u8").view(np.uint8).reshape(n, 8)
        starts, col = [], 0
        for (topic, data), size in zip(messages, sizes, strict=True):
            if data.shape[0] != n:
                raise ValueError(f"{topic}: {data.shape[0]} messages for {n} stamps")
            conn = self._connections[topic]
            rows[:, col] = 0x05
            rows[:, col + 1:col + 9] = np.frombuffer((size - 9).to_bytes(8, "little"), np.uint8)
            rows[:, col + 9:col + 11] = np.frombuffer(conn.id.to_bytes(2, "little"), np.uint8)
            rows[:, col + 11:col + 15] = 0
            rows[:, col + 15:col + 23] = stamp_bytes
            rows[:, col + 23:col + 31] = stamp_bytes
            rows[:, col + 31:col + size] = data
            starts.append(col)
            col += size
        storage, writer = self._writer.storage, self._writer
        per_chunk = max(1, 2**20 // width)
        stamp_list = stamps.tolist()
        for a in range(0, n, per_chunk):
            b = min(n, a + per_chunk)
            chunk = storage.chunk
            base = chunk.bio.tell()
            chunk.bio.write(rows[a:b].tobytes())
            offsets = base + np.arange(b - a, dtype=np.int64) * width
            for (topic, _), start in zip(messages, starts, strict=True):
                cid = self._connections[topic].id
                chunk.msgs[cid].extend(zip(stamp_list[a:b], (offsets + start).tolist(),
                                           strict=True))
                storage.channel_stats[cid] += b - a
                writer.counts[cid] += b - a
            lo, hi = min(stamp_list[a:b]), max(stamp_list[a:b])
            chunk.message_start_time = min(chunk.message_start_time, lo)
            chunk.message_end_time = max(chunk.message_end_time, hi)
            storage.message_start_time = min(storage.message_start_time, lo)
            storage.message_end_time = max(storage.message_end_time, hi)
            writer.min_timestamp = min(writer.min_timestamp, lo)
            writer.max_timestamp = max(writer.max_timestamp, hi)
            if chunk.bio.tell() > 2**20:
                storage.close_chunk()
        for topic, _ in messages:
            self.counts[topic] += n

    def _close_chunk_with_crc(self, close_chunk) -> None:
        """rosbags' chunk, with the CRC-32 of its uncompressed records that MCAP provides for
        and rosbags leaves 0: written into the chunk record's ``uncompressed_crc`` field (9
        bytes of opcode and length, then start, end and size, 8 bytes each), so a reader can
        tell a damaged chunk (:func:`robotctl_ros.bag.integrity.check_chunks`)."""
        storage = self._writer.storage
        crc = zlib.crc32(storage.chunk.bio.getbuffer())
        start = storage.bio.tell()
        close_chunk()
        end = storage.bio.tell()
        storage.bio.seek(start + CHUNK_CRC_AT)
        storage.bio.write(crc.to_bytes(4, "little"))
        storage.bio.seek(end)

    def flush(self) -> None:
        """Close the pending chunk and hand it to the OS (rosbags has no public flush; this is
        the one place that touches its MCAP storage object)."""
        storage = self._writer.storage
        if storage.chunk.bio.tell():
            self._settle_times()
            storage.close_chunk()
        storage.bio.flush()

    def close(self) -> None:
        """Write the summary and metadata.yaml; the bag is complete."""
        self._settle_times()
        self._writer.close()
