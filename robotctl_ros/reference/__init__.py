"""Desired trajectories: a scenario's ``reference.kind`` selects one."""
from __future__ import annotations

from robotctl_ros.reference import (  # noqa: F401 (register)
    planar_circle,
    sinusoid,
    task_circle,
    task_line,
)
from robotctl_ros.reference.base import REFERENCES, Desired, Reference

__all__ = ["REFERENCES", "Desired", "Reference"]
