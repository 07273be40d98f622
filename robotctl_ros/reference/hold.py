"""``hold``: q_d = q(t0), q̇_d = q̈_d = 0, the posture the controller measured at its first
sample after activation (the power-on checklist's "hold where it stands" before any motion).
A relative reference: the controller's safety layer adds the posture."""
from __future__ import annotations

from dataclasses import dataclass

from robotctl_ros.kernels.references import HOLD, hold_sample
from robotctl_ros.reference.base import Reference


@dataclass(frozen=True)
class HoldParams:
    """No parameters: the posture is measured."""


class Hold(Reference):
    kind = "hold"
    Params = HoldParams
    sample_kernel = staticmethod(hold_sample)
    param_layout = HOLD
    relative = True

    _packed = HOLD.pack()          # (nothing: kernel ``hold_sample``)
