"""Recorder parameters (the ``recorder`` node section of a scenario)."""
from __future__ import annotations

from dataclasses import dataclass

from robotctl_ros.bag.contract import CONTRACT_TOPICS
from robotctl_ros.params import REQUIRED, spec


@dataclass(frozen=True)
class RecorderParams:
    output: str = spec(REQUIRED, "bag directory to create (must not exist)")
    topics: tuple[str, ...] = spec(tuple(CONTRACT_TOPICS), "topics to record (relative names "
                                   "resolve in the node's namespace)", min_size=1)
    flush_period_s: float = spec(0.2, "closed MCAP chunks are flushed to disk at least this "
                                 "often (what survives a SIGKILL)", unit="s", low=0.0,
                                 strict_low=True)
    drain_s: float = spec(0.3, "after SIGINT/SIGTERM keep recording until no message arrived "
                          "for this long (at most 5 s), then close the bag", unit="s", low=0.0)
    depth: int = spec(10000, "subscription queue depth (keep-last, reliable)", low=1)
    rings: tuple[str, ...] = spec((), "shared-memory rings the nodes hand their per-sample "
                                  "telemetry to (robotctl run --mode realtime names them): "
                                  "their topics are taken from there, not subscribed")
    take_period_s: float = spec(0.01, "how often the rings are emptied into the bag",
                                unit="s", low=0.0, strict_low=True)
    scenario: str = spec("", "with rings: the scenario (params file) whose plant the "
                         "recorder draws the robot_markers frames of, from the ring's ground "
                         "truth (the plant node then draws none); empty: no frames")
