"""Quality-of-service parameters of the managed nodes' topics (pure schemas; the rclpy profiles
are made from them in :mod:`robotctl_ros.nodes.conversions`).

Defaults are the ones that match any peer: a **best-effort subscription** receives from reliable
and best-effort publishers alike (a driver publishing ``joint_states`` with the sensor-data
profile, or the simulator's reliable one), and a **reliable publisher** reaches reliable and
best-effort subscriptions alike. History is keep-last ``depth``, durability volatile.
"""
from __future__ import annotations

from dataclasses import dataclass

from robotctl_ros.params import spec

RELIABILITY = ("reliable", "best_effort")


@dataclass(frozen=True)
class TopicQos:
    """A publisher's profile."""

    reliability: str = spec("reliable", "reliable (matches every subscription) or best_effort",
                            choices=RELIABILITY)
    depth: int = spec(100, "keep-last history depth", low=1, high=10000)


@dataclass(frozen=True)
class InputQos(TopicQos):
    """A subscription's profile."""

    reliability: str = spec("best_effort", "best_effort (matches reliable and best-effort "
                            "publishers, e.g. a driver's sensor-data profile) or reliable "
                            "(matches reliable publishers only)", choices=RELIABILITY)


@dataclass(frozen=True)
class SensorQos(TopicQos):
    """A sensor stream's publisher (a driver's joint_states)."""

    reliability: str = spec("best_effort", "best_effort (the sensor-data convention: a late "
                            "sample is worth nothing) or reliable", choices=RELIABILITY)


@dataclass(frozen=True)
class ControllerQos:
    state: InputQos = spec(InputQos, "joint_states (and wrench) subscriptions")
    command: TopicQos = spec(TopicQos, "commands/<effort|voltage> publisher")
    telemetry: TopicQos = spec(TopicQos, "reference and controller/state publishers")
    trajectory: TopicQos = spec(TopicQos, "~/joint_trajectory subscription and "
                                "controller/trajectory publisher (reference kind trajectory)")


@dataclass(frozen=True)
class ObserverQos:
    state: InputQos = spec(InputQos, "joint_states subscription")
    estimate: TopicQos = spec(TopicQos, "observer/joint_states publisher")
