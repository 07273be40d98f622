"""BagWriter: a rosbag2 MCAP bag that refuses to overwrite and can be flushed on demand.

Written through the ``mcap`` library's public writer (it writes chunks with their CRCs, the
message and chunk indexes and the summary); this module adds what rosbag2 expects beside
them: the ``ros2`` profile, each type's ``ros2msg`` definition, each topic's offered QoS, the
``rosbag2`` metadata record and ``metadata.yaml`` (bag version 8, read by Jazzy's ``ros2 bag``
and by rosbags).
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import yaml
from mcap.writer import CompressionType, Writer
from rosbags.interfaces import Qos
from rosbags.typesys import Stores, get_typestore

from robotctl_ros.bag.contract import dump_qos
from robotctl_ros.errors import UsageError

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
BAG_VERSION = 8  # rosbag2 metadata version: read by Jazzy's ros2 bag and by rosbags
CHUNK_BYTES = 2**20  # a chunk closes once its records pass 1 MiB
LIBRARY = "robotctl_ros (mcap writer)"


class BagError(UsageError, RuntimeError):
    """A bag cannot be written or read; the message says which bag, what is wrong, what to do."""


class BagWriter:
    """Serialized messages to a new bag directory ``path``.

    Records are buffered into MCAP chunks; :meth:`flush` closes the pending chunk and pushes it
    to the OS, so after a SIGKILL everything up to the last flush can be recovered
    (``robotctl bag recover``). Chunks also close by themselves at :data:`CHUNK_BYTES`.
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f"bag {self.path} already exists; refusing to overwrite it (choose "
                           f"another output or remove it)")
        self.path.mkdir(parents=True)
        self._file = self.path / f"{self.path.name}.mcap"
        self._stream = self._file.open("wb")
        self._mcap = Writer(self._stream, chunk_size=CHUNK_BYTES,
                            compression=CompressionType.NONE, enable_crcs=True)
        self._mcap.start(profile="ros2", library=LIBRARY)
        self._schemas: dict[str, int] = {}
        self._ids: dict[str, int] = {}
        self._topics: dict[str, tuple[str, str]] = {}    # topic -> (type, offered QoS YAML)
        self.counts: dict[str, int] = {}
        self._first_ns, self._last_ns = None, None

    def add_topic(self, topic: str, msgtype: str, qos: list[Qos]) -> None:
        """Register ``topic`` (absolute name) with its type and the QoS its publishers offer."""
        if topic in self._ids:
            return
        if msgtype not in TYPESTORE.types:
            raise BagError(f"{topic}: message type {msgtype} unknown to the Jazzy typestore")
        if msgtype not in self._schemas:
            msgdef, _ = TYPESTORE.generate_msgdef(msgtype, ros_version=2)
            self._schemas[msgtype] = self._mcap.register_schema(
                msgtype, "ros2msg", msgdef.encode())
        offered = dump_qos(qos)
        self._ids[topic] = self._mcap.register_channel(
            topic, "cdr", self._schemas[msgtype], {"offered_qos_profiles": offered})
        self._topics[topic] = (msgtype, offered)
        self.counts[topic] = 0

    def write(self, topic: str, t_ns: int, data: bytes | memoryview) -> None:
        """Append one CDR-serialized message received or produced at ``t_ns`` [ns]."""
        self._mcap.add_message(self._ids[topic], t_ns, data, t_ns)
        self.counts[topic] += 1
        self._span(t_ns, t_ns)

    def write_batch(self, records: list[tuple[str, int, bytes]]) -> None:
        """Append messages (topic, log time [ns], CDR bytes) in this order, as :meth:`write`
        would one by one."""
        add, ids, counts = self._mcap.add_message, self._ids, self.counts
        for topic, t_ns, data in records:
            add(ids[topic], t_ns, data, t_ns)
            counts[topic] += 1
        if records:
            times = [t for _, t, _ in records]
            self._span(min(times), max(times))

    def write_rows(self, stamps_ns: np.ndarray, messages: list[tuple[str, np.ndarray]]) -> None:
        """Append N samples at once: row k of each (topic, (N, size) uint8 CDR payloads) is a
        message at ``stamps_ns[k]``, written in the given topic order per sample (what N × len
        :meth:`write` calls append)."""
        stamps = np.asarray(stamps_ns, dtype=np.int64).tolist()
        n = len(stamps)
        if n == 0:
            return
        columns = []
        for topic, data in messages:
            if data.shape[0] != n:
                raise ValueError(f"{topic}: {data.shape[0]} messages for {n} stamps")
            width = data.shape[1]
            raw = np.ascontiguousarray(data, dtype=np.uint8).tobytes()
            columns.append((self._ids[topic], [raw[k * width:(k + 1) * width]
                                               for k in range(n)]))
        add = self._mcap.add_message
        for k, t_ns in enumerate(stamps):
            for cid, rows in columns:
                add(cid, t_ns, rows[k], t_ns)
        for topic, _ in messages:
            self.counts[topic] += n
        self._span(min(stamps), max(stamps))

    def _span(self, first_ns: int, last_ns: int) -> None:
        """The bag's first and last log times, for metadata.yaml."""
        if self._first_ns is None:
            self._first_ns, self._last_ns = first_ns, last_ns
        else:
            self._first_ns = min(self._first_ns, first_ns)
            self._last_ns = max(self._last_ns, last_ns)

    def flush(self) -> None:
        """Close the pending chunk and hand it to the OS."""
        self._mcap.flush()

    def close(self) -> None:
        """Write the summary and metadata.yaml; the bag is complete."""
        info = self._bag_information()
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(
            info, default_flow_style=False)})
        self._mcap.finish()
        self._stream.close()
        staged = self.path / "metadata.yaml.tmp"
        staged.write_text(yaml.safe_dump({"rosbag2_bagfile_information": info},
                                         default_flow_style=False))
        os.replace(staged, self.path / "metadata.yaml")

    def _bag_information(self) -> dict:
        """rosbag2's ``rosbag2_bagfile_information`` (version 8) of what was written."""
        start = self._first_ns or 0
        duration = (self._last_ns - start) if self._first_ns is not None else 0
        total = sum(self.counts.values())
        topics = [{"message_count": self.counts[topic], "topic_metadata": {
            "name": topic, "type": msgtype, "serialization_format": "cdr",
            "offered_qos_profiles": offered,
            "type_description_hash": TYPESTORE.hash_rihs01(msgtype)}}
            for topic, (msgtype, offered) in self._topics.items()]
        return {"version": BAG_VERSION, "storage_identifier": "mcap",
                "relative_file_paths": [self._file.name],
                "duration": {"nanoseconds": duration},
                "starting_time": {"nanoseconds_since_epoch": start},
                "message_count": total, "topics_with_message_count": topics,
                "compression_format": "", "compression_mode": "", "ros_distro": "jazzy",
                "files": [{"path": self._file.name, "starting_time": {
                    "nanoseconds_since_epoch": start}, "duration": {"nanoseconds": duration},
                    "message_count": total}],
                "custom_data": {}}
