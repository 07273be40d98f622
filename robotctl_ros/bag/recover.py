"""Rebuild a readable bag from what reached disk of a killed recorder.

A recorder killed with SIGKILL leaves an MCAP file without summary and no metadata.yaml. The
MCAP records written up to the last flush are complete; they are scanned in order (schemas,
channels and messages, inside chunks), the scan stops at the first truncated record, and a new,
complete bag is written next to the original, which is left untouched.
"""
from __future__ import annotations

import shutil
from pathlib import Path

from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from rosbags.rosbag2.metadata import parse_qos

from robotctl_ros.bag.writer import BagError, BagWriter


def recover(path: str | Path, out: str | Path | None = None) -> tuple[Path, dict[str, int], str]:
    """Write ``out`` (default ``<path>.recovered``) from the MCAP file(s) in ``path``.

    Returns the new bag's path, its message count per topic, and where the scan stopped.
    """
    path = Path(path)
    files = sorted(path.glob("*.mcap")) if path.is_dir() else []
    if not files:
        raise BagError(f"bag {path}: no .mcap file to recover")
    out = Path(out) if out is not None else path.with_name(path.name + ".recovered")
    writer = BagWriter(out)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    stopped = "end of file"
    for file in files:
        with file.open("rb") as stream:
            records = StreamReader(stream, skip_magic=False, emit_chunks=False).records
            try:
                for record in records:
                    if isinstance(record, Schema):
                        schemas[record.id] = record
                    elif isinstance(record, Channel):
                        channels[record.id] = record
                        qos = parse_qos(record.metadata.get("offered_qos_profiles", ""))
                        writer.add_topic(record.topic, schemas[record.schema_id].name, qos)
                    elif isinstance(record, Message):
                        writer.write(channels[record.channel_id].topic, record.log_time,
                                     record.data)
            except Exception as err:  # the first truncated or corrupt record ends the scan
                stopped = f"{file.name}: {type(err).__name__}: {err}"
    writer.close()
    if not writer.counts:          # not one schema, channel or message: not a bag's MCAP
        shutil.rmtree(out)
        raise BagError(f"bag {path}: nothing recoverable (scan stopped at: {stopped}); is it "
                       f"a bag's MCAP file?")
    return out, dict(writer.counts), stopped
