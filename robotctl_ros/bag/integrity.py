"""Chunk checksums of a bag's MCAP file(s): every chunk this package writes carries the CRC-32
of its records (:class:`~robotctl_ros.bag.writer.BagWriter`), so a bit flipped on disk inside a
chunk is found, named with its time range, instead of being read back as data."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from mcap.exceptions import McapError
from mcap.records import Chunk
from mcap.stream_reader import CRCValidationError, StreamReader, breakup_chunk


@dataclass(frozen=True)
class DamagedChunk:
    """One chunk whose records fail their CRC (or cannot be read)."""

    file: str
    index: int          # 1-based, in file order
    start_ns: int       # the chunk's message log times
    end_ns: int
    problem: str

    def __str__(self) -> str:
        return (f"{self.file}: chunk {self.index} (messages {self.start_ns * 1e-9:.6f}-"
                f"{self.end_ns * 1e-9:.6f} s) {self.problem}")


def chunk_records(chunk: Chunk, file: str, index: int) -> tuple[list, DamagedChunk | None]:
    """The records inside ``chunk`` if its CRC holds (a chunk written without one, CRC 0, is
    taken as it is), else ([], what is wrong)."""
    try:
        return breakup_chunk(chunk, validate_crc=True), None
    except CRCValidationError:
        problem = "fails its CRC: damaged on disk"
    except (McapError, ValueError, KeyError, EOFError) as err:    # a mangled chunk body
        problem = f"cannot be decoded ({type(err).__name__}: {err})"
    return [], DamagedChunk(file, index, chunk.message_start_time, chunk.message_end_time,
                            problem)


def check_chunks(files: list[Path]) -> list[DamagedChunk]:
    """Every damaged chunk of these MCAP files (a file whose record structure breaks ends its
    scan there: the reader's own error then names it)."""
    damaged = []
    for file in files:
        index = 0
        with file.open("rb") as stream:
            try:
                for record in StreamReader(stream, skip_magic=False, emit_chunks=True).records:
                    if isinstance(record, Chunk):
                        index += 1
                        bad = chunk_records(record, file.name, index)[1]
                        if bad is not None:
                            damaged.append(bad)
            except (McapError, ValueError, EOFError):
                continue
    return damaged
