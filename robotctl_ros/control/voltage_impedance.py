"""The voltage-based impedance controller of seed 003's reference [1] (the baseline it
criticises; docs/models/puma_pmdc.md 3.2). Target B_r (ẋ - ẋ_d) + K_r (x - x_d) = -F_e
(M_R = 0), law (seed eq. 9):

    v = R I_a + L İ_a + K_b r⁻¹ J_a⁻¹(q) [ẋ_d - B_r⁻¹ F_e + B_r⁻¹ K_r (x_d - x)]

Substituted into the armature equation it cancels v (seed eq. 11-12: the "infinite-gain
loop"), so it cannot be evaluated as written: İ_a must come from somewhere. Here, as the
reconstruction proposes (docs/models/puma_pmdc.md 3.2), from the backward difference of the
measured currents over the sample period, İ_a ≈ (I_a(t_k) - I_a(t_k-1)) / T_s
(I_a(t_-1) = I_a(0)), with the nominal R, L, K_b, r equal to the true ones. The amplifier
clamps the result at v_max. The sample is the kernel
``robotctl_ros.kernels.task_impedance.voltage_impedance_step``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from robotctl_ros.control.base import ControlLaw
from robotctl_ros.control.state import StateField, StateLayout
from robotctl_ros.kernels.task_impedance import (
    KINEMATICS_WORK,
    VOLTAGE_IMPEDANCE,
    voltage_impedance_step,
)
from robotctl_ros.models.pmdc import PmdcDrives, PmdcParams
from robotctl_ros.models.puma560 import Puma560Model
from robotctl_ros.params import REQUIRED, require_size, spec


@dataclass(frozen=True)
class VoltageImpedanceParams:
    #: keys of an earlier release, refused naming the new one
    RENAMED: ClassVar[dict[str, str]] = {"B_r": "D_d", "K_r": "K_d"}
    D_d: tuple[float, ...] = spec(REQUIRED, "target damping D_d (seed 003: B_r), diagonal",
                                  unit="N·s/m",
                                  low=0.0, strict_low=True, size=6, symbol="B_r, seed 003")
    K_d: tuple[float, ...] = spec(REQUIRED, "target stiffness K_d (seed 003: K_r), diagonal",
                                  unit="N/m",
                                  low=0.0, size=6, symbol="K_r, seed 003")
    motors: PmdcParams = spec(PmdcParams, "the motor values the law assumes (R, L, K_b, r are "
                              "used)")


class VoltageImpedance(ControlLaw):
    kind = "voltage_impedance"
    Params = VoltageImpedanceParams
    output = "voltage"
    model_type = Puma560Model
    reads = frozenset({"effort", "wrench"})   # the armature currents I_a [A]; the wrench
    scalar_signal_names = ("dI_est_norm",)
    step_kernel = staticmethod(voltage_impedance_step)
    param_layout = VOLTAGE_IMPEDANCE
    state_layout = StateLayout(
        StateField("started", 1, "0 before the first sample, then 1"),
        StateField("I_a_prev", "joint", "the armature currents of the sample before [A] "
                                        "(I_a(t_-1) = I_a(0))"))
    work_size = KINEMATICS_WORK + 6

    def __init__(self, params: VoltageImpedanceParams, joint_names, period_s, section="law",
                 model=None):
        super().__init__(params, joint_names, period_s, section, model)
        require_size("joint_names", self.joint_names, 6, "task axis")
        d = PmdcDrives(params.motors, self.n, f"{section}.motors")
        self._packed = VOLTAGE_IMPEDANCE.pack(model=model.pack(), Ts=period_s, D_d=params.D_d,
                                              K_d=params.K_d, R=d.R, L=d.L, emf=d.emf_per_rate)

    def failure(self, status, measured, desired) -> str:
        return (f"law 'voltage_impedance': J_a(q) is singular at q = "
                f"{np.round(measured.q, 6).tolist()} rad (a kinematic singularity)")
