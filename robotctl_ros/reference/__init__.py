"""Desired trajectories: a scenario's ``reference.kind`` selects one."""
from __future__ import annotations

from robotctl_ros.reference import planar_circle, sinusoid, task_circle  # noqa: F401 (register)
from robotctl_ros.reference.base import REFERENCES, Desired, Reference

__all__ = ["REFERENCES", "Desired", "Reference"]
