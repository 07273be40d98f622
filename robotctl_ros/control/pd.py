"""PD baseline (seed 002, section V): τ = -k_p (θ - θd) - k_v (θ̇ - θ̇d), per coordinate.

Seed 002 uses k_p = 35 N·m/rad, k_v = 25 N·m·s/rad on the hub with the observer's hub rate and
no modal feedback (zero gains on the modal coordinates, whose command entries must be 0).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from robotctl_ros.control.base import ControlLaw
from robotctl_ros.kernels.sliding import PD, pd_step
from robotctl_ros.params import REQUIRED, spec


@dataclass(frozen=True)
class PdParams:
    #: keys of an earlier release, refused naming the new one
    RENAMED: ClassVar[dict[str, str]] = {"kv": "kd"}
    kp: tuple[float, ...] = spec(REQUIRED, "proportional gain per joint", unit="N·m/rad",
                                 low=0.0, min_size=1, per="joint",
                                 symbol="k_p, seed 002 (section V)")
    kd: tuple[float, ...] = spec(REQUIRED, "derivative gain k_v of seed 002, per joint",
                                 unit="N·m·s/rad",
                                 low=0.0, min_size=1, per="joint",
                                 symbol="k_v, seed 002 (section V)")


class Pd(ControlLaw):
    kind = "pd"
    Params = PdParams
    step_kernel = staticmethod(pd_step)
    param_layout = PD

    def __init__(self, params: PdParams, joint_names, period_s, section="law", model=None):
        super().__init__(params, joint_names, period_s, section, model)
        self._packed = PD.pack(self.n, kp=params.kp, kd=params.kd)
