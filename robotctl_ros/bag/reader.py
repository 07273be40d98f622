"""Bags back into arrays: per-topic decoded messages, and the RunRecord of a run."""
from __future__ import annotations

from collections.abc import Callable, Collection
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.rosbag2 import Reader

from robotctl_ros.bag.integrity import check_chunks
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
    damaged = check_chunks(sorted(path.glob("*.mcap")))
    if damaged:
        raise BagError(f"bag {path}: {damaged[0]}" + (f" (and {len(damaged) - 1} more damaged "
                       f"chunks)" if len(damaged) > 1 else "") + f"; `robotctl bag recover "
                       f"{path}` writes a bag of the intact chunks")
    reader = Reader(path)
    try:
        reader.open()
    except Exception as err:  # ReaderError, or a failure deep inside a storage parser
        raise BagError(f"bag {path}: cannot be opened ({type(err).__name__}: {err}): its "
                       f"storage file is missing, truncated or corrupt, or metadata.yaml does "
                       f"not match it; " + RECOVER_HINT.format(path=path)) from None
    return reader


def read_topics(path: str | Path,
                progress: Callable[[int, int], None] | None = None,
                skip: Collection[str] = (),
                only: Collection[str] | None = None) -> dict[str, list[Any]]:
    """``{topic: [decoded message, ...]}`` in log order; checks counts against metadata.
    ``skip``: topics left out (not decoded); ``only``: these topics alone (where present)."""
    reader = open_reader(path)
    wanted = [c for c in reader.connections if c.topic not in skip
              and (only is None or c.topic in only)]
    out: dict[str, list[Any]] = {c.topic: [] for c in wanted}
    if not wanted:              # (rosbags reads every connection for an empty list)
        reader.close()
        return out
    done = 0
    total = sum(c.msgcount for c in wanted)
    try:
        for conn, _t, raw in reader.messages(connections=wanted):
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
    for conn in wanted:
        if len(out[conn.topic]) != conn.msgcount:
            raise BagError(f"bag {path}: {conn.topic} has {len(out[conn.topic])} messages but "
                           f"metadata.yaml says {conn.msgcount}")
    return out


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _by_stamp(messages: list[Any]) -> dict[int, Any]:
    return {stamp_ns(m): m for m in messages}


def _diagnostic(diagnostics: list[Any], key: str, fallback: int) -> int:
    """The first whole-number value of ``key`` on /diagnostics (the controller's
    ``time_origin_ns``: the stamp it took as t = 0, 0 in simulation; its ``telemetry_every``),
    ``fallback`` in a bag without it."""
    for msg in diagnostics:
        for status in msg.status:
            for kv in status.values:
                if kv.key == key and kv.value.isdigit():
                    return int(kv.value)
    return fallback


def time_origin_ns(topics: dict[str, list[Any]]) -> int:
    """The stamp a run's time counts from: the controller's time origin (its first answered
    sample's stamp, on /diagnostics), else the first reference's stamp."""
    refs = topics.get("/reference") or []
    return _diagnostic(topics.get("/diagnostics", []), "time_origin_ns",
                       stamp_ns(refs[0]) if refs else 0)


def record_from_topics(topics: dict[str, list[Any]], path: str | Path = "") -> RunRecord:
    """The RunRecord of a bag's contract topics: sample k = the k-th reference the controller
    published (one per answered state); its command is the k-th command, its true state,
    signals, plant outputs and observer estimate those with the reference's stamp. Without
    ground_truth/joint_states (a hardware run) the state is the measured one. Time is counted
    from the controller's time origin (a hardware run's wall-clock stamps start at 0 s)."""
    need = ["/joint_states", "/reference", "/controller/state"]
    cmd_topic = next((t for t in topics
                      if t.startswith(("/commands/", "/telemetry/commands/"))), None)
    missing = [t for t in need if not topics.get(t)] + ([] if cmd_topic else ["/commands/*"])
    if missing:
        raise BagError(f"bag {path}: no messages on {missing}; not a robotctl run bag")
    refs = _by_stamp(topics["/reference"])
    sigs = _by_stamp(topics["/controller/state"])
    truth = _by_stamp(topics.get("/ground_truth/joint_states") or topics["/joint_states"])
    outputs = _by_stamp(topics.get("/plant/outputs", []))
    estimates = _by_stamp(topics.get("/observer/joint_states", []))
    states, seen = [], set()
    for m in topics["/joint_states"]:
        t = stamp_ns(m)
        if t not in seen:  # lockstep re-sends repeat a stamp
            seen.add(t)
            states.append(m)
    wanted = [sigs, truth] + [d for d in (outputs, estimates) if d]
    # the controller publishes each answered sample's command, then (every telemetry_every
    # answered samples) its reference (stamped): the i-th reference belongs to command
    # i·telemetry_every, whatever samples went unanswered or were lost on the way (realtime,
    # hardware); a safe command at deactivation has none
    diagnostics = topics.get("/diagnostics", [])
    every = max(1, _diagnostic(diagnostics, "telemetry_every", 1))
    pairs = [(stamp_ns(r), c) for r, c in zip(topics["/reference"], topics[cmd_topic][::every],
                                              strict=False)
             if all(stamp_ns(r) in d for d in wanted)]
    joints = tuple(topics["/reference"][0].name)
    labels = tuple(topics["/controller/state"][0].name)
    out_labels = tuple(topics["/plant/outputs"][0].name) if outputs else ()
    origin = _diagnostic(diagnostics, "time_origin_ns", pairs[0][0] if pairs else 0)
    stamps = np.array([t for t, _ in pairs])
    period_ns = int(np.median(np.diff(stamps))) if stamps.size > 1 else 0
    rec = RecordBuilder(joints, period_ns * 1e-9, labels, len(states), out_labels,
                        bool(estimates), tuple(states[0].name) if states else ())
    index: dict[tuple[str, ...], list[int]] = {}

    def pick(msg, field: str) -> np.ndarray:
        names = tuple(msg.name)
        idx = index.get(names) or index.setdefault(names, [names.index(j) for j in joints])
        return getattr(msg, field)[idx]

    for stamp, command in pairs:
        g, r, c = truth[stamp], refs[stamp], sigs[stamp]
        rec.add((stamp - origin) * 1e-9, pick(g, "position"), pick(g, "velocity"), command.data,
                r.position, r.velocity, c.position,
                outputs[stamp].position if outputs else (),
                pick(estimates[stamp], "velocity") if estimates else None)
    return rec.build()


#: what a run's record and metrics never read (the sim clock, the contact wrench, rclpy's own
#: parameter events): left undecoded when a bag is read for them
NOT_ANALYSED = ("/clock", "/wrench", "/parameter_events")


def record_from_bag(path: str | Path) -> RunRecord:
    return record_from_topics(read_topics(path, skip=NOT_ANALYSED), path)
