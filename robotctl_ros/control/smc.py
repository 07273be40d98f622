"""Conventional sliding-mode control with sign switching (seed 000, eq. (5)): the baseline.

u = -K sgn(s), s = ė + λ e. Fixed gain K: large K chatters, small K reaches slowly.
"""
from __future__ import annotations

from dataclasses import dataclass

from robotctl_ros.control.base import ControlLaw
from robotctl_ros.kernels.sliding import SMC, smc_step
from robotctl_ros.params import REQUIRED, spec


@dataclass(frozen=True)
class SmcParams:
    lam: tuple[float, ...] = spec(REQUIRED, "sliding-surface slope λ per joint",
                                  unit="1/s", low=0.0, strict_low=True, min_size=1, per="joint",
                                  symbol="λ, seed 000")
    k: tuple[float, ...] = spec(REQUIRED, "switching gain K per joint",
                                unit="N·m or N", low=0.0, min_size=1, per="joint",
                                symbol="K, seed 000")


class SignSmc(ControlLaw):
    kind = "smc"
    Params = SmcParams
    signal_names = ("s",)
    step_kernel = staticmethod(smc_step)
    param_layout = SMC

    def __init__(self, params: SmcParams, joint_names, period_s, section="law", model=None):
        super().__init__(params, joint_names, period_s, section, model)
        self._packed = SMC.pack(self.n, lam=params.lam, k=params.k)
