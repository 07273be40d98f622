"""``hold``: q_d = q(t0), q̇_d = q̈_d = 0, the posture the controller measured at its first
sample after activation (the power-on checklist's "hold where it stands" before any motion).
A relative reference: the controller's safety layer adds the posture."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robotctl_ros.kernels.references import hold_sample
from robotctl_ros.reference.base import Reference


@dataclass(frozen=True)
class HoldParams:
    """No parameters: the posture is measured."""


class Hold(Reference):
    kind = "hold"
    Params = HoldParams
    sample_kernel = staticmethod(hold_sample)
    relative = True

    def pack(self) -> np.ndarray:
        """Nothing (kernel ``hold_sample``)."""
        return np.zeros(0)
