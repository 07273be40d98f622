"""Control laws: a scenario's ``law.kind`` selects one of these classes."""
from __future__ import annotations

# importing the modules registers the laws
from robotctl_ros.control import (  # noqa: F401
    absmc,
    flexible_impedance,
    fs_impedance,
    ismc,
    pd,
    rbfnn_fuzzy_smc,
    smc,
    voltage_impedance,
)
from robotctl_ros.control.base import LAWS, ControlLaw, Measured

__all__ = ["LAWS", "ControlLaw", "Measured"]
