"""Desired trajectories: a scenario's ``reference.kind`` selects one, by its name in the
entry-point group ``robotctl_ros.references`` (:mod:`robotctl_ros.registry`)."""
from __future__ import annotations

from robotctl_ros.reference.base import REFERENCES, Desired, Reference

__all__ = ["REFERENCES", "Desired", "Reference"]
