"""The voltage-based impedance controller of seed 003's reference [1] (the baseline it
criticises; models file puma_pmdc.md 3.2). Target B_r (ẋ - ẋ_d) + K_r (x - x_d) = -F_e
(M_R = 0), law (seed eq. 9):

    v = R I_a + L İ_a + K_b r⁻¹ J_a⁻¹(q) [ẋ_d - B_r⁻¹ F_e + B_r⁻¹ K_r (x_d - x)]

Substituted into the armature equation it cancels v (seed eq. 11-12: the "infinite-gain
loop"), so it cannot be evaluated as written: İ_a must come from somewhere. Here, as the models
file proposes, from the backward difference of the measured currents over the sample period,
İ_a ≈ (I_a(t_k) - I_a(t_k-1)) / T_s (I_a(t_-1) = I_a(0)), with the nominal R, L, K_b, r equal
to the true ones. The amplifier clamps the result at v_max.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robotctl_ros.control.base import LAWS, ControlLaw
from robotctl_ros.models.pmdc import PmdcDrives, PmdcParams
from robotctl_ros.params import REQUIRED, require_size, spec


@dataclass(frozen=True)
class VoltageImpedanceParams:
    B_r: tuple[float, ...] = spec(REQUIRED, "target damping, diagonal", unit="N·s/m",
                                  low=0.0, strict_low=True, size=6)
    K_r: tuple[float, ...] = spec(REQUIRED, "target stiffness, diagonal", unit="N/m",
                                  low=0.0, size=6)
    motors: PmdcParams = spec(PmdcParams, "the motor values the law assumes (R, L, K_b, r are "
                              "used)")


@LAWS.register("voltage_impedance")
class VoltageImpedance(ControlLaw):
    Params = VoltageImpedanceParams
    output = "voltage"
    needs_model = True
    needs_effort = True       # the armature currents I_a [A]
    needs_wrench = True
    scalar_signal_names = ("dI_est_norm",)

    def __init__(self, params: VoltageImpedanceParams, joint_names, period_s, section="law",
                 model=None):
        super().__init__(params, joint_names, period_s, section, model)
        require_size("joint_names", self.joint_names, 6, "task axis")
        self.drives = PmdcDrives(params.motors, self.n, f"{section}.motors")
        self._Br, self._Kr = np.array(params.B_r), np.array(params.K_r)

    def initial_state(self):
        return None  # the previous current sample; I_a(t_-1) = I_a(0)

    def step(self, t, state, measured, desired):
        d = self.drives
        I = measured.effort
        dI = (I - (I if state is None else state)) / self.Ts
        x, J_a = self.model.analytical_jacobian(measured.q)
        w = desired.dq + (-measured.wrench + self._Kr * (desired.q - x)) / self._Br
        v = d.R * I + d.L * dI + d.emf_per_rate * np.linalg.solve(J_a, w)
        return I.copy(), v, np.array([np.linalg.norm(dI)])
