"""Rebuild a readable bag from what reached disk of a killed recorder.

A recorder killed with SIGKILL leaves an MCAP file without summary and no metadata.yaml. The
MCAP records written up to the last flush are complete; they are scanned in order (schemas,
channels and messages, inside chunks), the scan stops at the first truncated record, and a new,
complete bag is written next to the original, which is left untouched. A chunk whose CRC fails
(a bit flipped on disk) is left out, named with its time range, and the scan goes on.
"""
from __future__ import annotations

import shutil
from pathlib import Path

from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import StreamReader

from robotctl_ros.bag.contract import parse_qos
from robotctl_ros.bag.integrity import DamagedChunk, chunk_records
from robotctl_ros.bag.writer import BagError, BagWriter


def recover(path: str | Path, out: str | Path | None = None
            ) -> tuple[Path, dict[str, int], str, list[DamagedChunk]]:
    """Write ``out`` (default ``<path>.recovered``) from the MCAP file(s) in ``path``: every
    chunk whose CRC holds; a damaged one is left out and named.

    Returns the new bag's path, its message count per topic, where the scan stopped, and the
    chunks left out.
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
    damaged: list[DamagedChunk] = []
    for file in files:
        with file.open("rb") as stream:
            try:
                for record in _records(stream, file.name, damaged):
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
    return out, dict(writer.counts), stopped, damaged


def _records(stream, file: str, damaged: list[DamagedChunk]):
    """The file's records in order, those of each chunk whose CRC holds (the damaged ones
    appended to ``damaged``)."""
    index = 0
    for record in StreamReader(stream, skip_magic=False, emit_chunks=True).records:
        if isinstance(record, Chunk):
            index += 1
            inner, bad = chunk_records(record, file, index)
            if bad is not None:
                damaged.append(bad)
            yield from inner
        else:
            yield record
