"""Bags back into arrays: per-topic decoded messages, and the RunRecord of a run."""
from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.rosbag2 import Reader

from robotctl_ros.bag.writer import TYPESTORE, BagError
from robotctl_ros.record import RecordBuilder, RunRecord

RECOVER_HINT = "if the recorder was killed, `robotctl bag recover {path}` rebuilds it"


def open_reader(path: str | Path) -> Reader:
    """An open rosbags Reader, or a :class:`BagError` that says what is wrong with the bag."""
    path = Path(path)
    if not path.is_dir():
        raise BagError(f"bag {path}: not a bag directory (expected metadata.yaml + .mcap)")
    if not (path / "metadata.yaml").is_file():
        raise BagError(f"bag {path}: metadata.yaml is missing; "
                       + RECOVER_HINT.format(path=path))
    reader = Reader(path)
    try:
        reader.open()
    except Exception as err:  # ReaderError, or a failure deep inside a storage parser
        raise BagError(f"bag {path}: cannot be opened ({type(err).__name__}: {err}): its "
                       f"storage file is missing, truncated or corrupt, or metadata.yaml does "
                       f"not match it; " + RECOVER_HINT.format(path=path)) from None
    return reader


def read_topics(path: str | Path,
                progress: Callable[[int, int], None] | None = None) -> dict[str, list[Any]]:
    """``{topic: [decoded message, ...]}`` in log order; checks counts against metadata."""
    reader = open_reader(path)
    connections = list(reader.connections)
    out: dict[str, list[Any]] = {c.topic: [] for c in connections}
    total = reader.message_count
    done = 0
    try:
        for conn, _t, raw in reader.messages():
            out[conn.topic].append(TYPESTORE.deserialize_cdr(raw, conn.msgtype))
            done += 1
            if progress is not None and done % 20000 == 0:
                progress(done, total)
    except Exception as err:
        raise BagError(f"bag {path}: reading message {done + 1} of {total} failed "
                       f"({type(err).__name__}: {err}); the bag is truncated or corrupt; "
                       + RECOVER_HINT.format(path=path)) from None
    finally:
        reader.close()
    for conn in connections:
        if len(out[conn.topic]) != conn.msgcount:
            raise BagError(f"bag {path}: {conn.topic} has {len(out[conn.topic])} messages but "
                           f"metadata.yaml says {conn.msgcount}")
    return out


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def record_from_topics(topics: dict[str, list[Any]], path: str | Path = "") -> RunRecord:
    """The RunRecord of a bag's contract topics: sample k = the k-th distinct joint_states
    stamp; its command is the k-th command (lockstep pairing), its reference and signals those
    stamped k."""
    need = ["/joint_states", "/reference", "/controller/state"]
    cmd_topic = next((t for t in topics if t.startswith("/commands/")), None)
    missing = [t for t in need if not topics.get(t)] + ([] if cmd_topic else ["/commands/*"])
    if missing:
        raise BagError(f"bag {path}: no messages on {missing}; not a robotctl run bag")
    refs = {stamp_ns(m): m for m in topics["/reference"]}
    sigs = {stamp_ns(m): m for m in topics["/controller/state"]}
    states, seen = [], set()
    for m in topics["/joint_states"]:
        t = stamp_ns(m)
        if t not in seen:  # lockstep re-sends repeat a stamp
            seen.add(t)
            states.append(m)
    commands = topics[cmd_topic]
    n = min(len(states), len(commands))
    states = [s for s in states[:n] if stamp_ns(s) in refs and stamp_ns(s) in sigs]
    first_ref = topics["/reference"][0]
    joints = tuple(first_ref.name)
    labels = tuple(topics["/controller/state"][0].name)
    stamps = np.array([stamp_ns(s) for s in states])
    period_ns = int(np.median(np.diff(stamps))) if stamps.size > 1 else 0
    rec = RecordBuilder(joints, period_ns * 1e-9, labels, len(states))
    index: dict[tuple[str, ...], list[int]] = {}
    for k, s in enumerate(states):
        names = tuple(s.name)
        idx = index.get(names) or index.setdefault(names, [names.index(j) for j in joints])
        r, g = refs[stamps[k]], sigs[stamps[k]]
        rec.add(stamps[k] * 1e-9, s.position[idx], s.velocity[idx], commands[k].data,
                r.position, r.velocity, g.position)
    return rec.build()


def record_from_bag(path: str | Path) -> RunRecord:
    return record_from_topics(read_topics(path), path)
