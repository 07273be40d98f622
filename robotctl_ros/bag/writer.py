"""BagWriter: a rosbag2 MCAP bag that refuses to overwrite and can be flushed on demand."""
from __future__ import annotations

from pathlib import Path

from rosbags.interfaces import Qos
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
BAG_VERSION = 8  # rosbag2 metadata version: read by Jazzy's ros2 bag and by rosbags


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
        """Append one CDR-serialized message received or produced at ``t_ns``."""
        self._writer.write(self._connections[topic], t_ns, data)
        self.counts[topic] += 1

    def flush(self) -> None:
        """Close the pending chunk and hand it to the OS (rosbags has no public flush; this is
        the one place that touches its MCAP storage object)."""
        storage = self._writer.storage
        if storage.chunk.bio.tell():
            storage.close_chunk()
        storage.bio.flush()

    def close(self) -> None:
        """Write the summary and metadata.yaml; the bag is complete."""
        self._writer.close()
