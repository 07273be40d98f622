"""Control laws: a scenario's ``law.kind`` selects one, by its name in the entry-point group
``robotctl_ros.laws`` (:mod:`robotctl_ros.registry`)."""
from __future__ import annotations

from robotctl_ros.control.base import LAWS, ControlLaw, ControlLawError, Measured
from robotctl_ros.control.state import StateField, StateLayout

__all__ = ["LAWS", "ControlLaw", "ControlLawError", "Measured", "StateField", "StateLayout"]
