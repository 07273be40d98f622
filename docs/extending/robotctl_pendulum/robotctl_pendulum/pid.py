"""PID per joint, e = q_d - q:

    u = K_p e + K_i ∫e dt + K_d (q̇_d - q̇)

with the integral advanced by the sample period T (forward Euler) and held within ±i_max
(anti-windup). The law state is the integral (one value per joint).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robotctl_ros.control import ControlLaw, Measured, StateField, StateLayout
from robotctl_ros.params import REQUIRED, spec
from robotctl_ros.reference import Desired


@dataclass(frozen=True)
class PidParams:
    kp: tuple[float, ...] = spec(REQUIRED, "proportional gain per joint", unit="N·m/rad",
                                 low=0.0, per="joint")
    ki: tuple[float, ...] = spec(REQUIRED, "integral gain per joint", unit="N·m/(rad·s)",
                                 low=0.0, per="joint")
    kd: tuple[float, ...] = spec(REQUIRED, "derivative gain per joint", unit="N·m·s/rad",
                                 low=0.0, per="joint")
    i_max: tuple[float, ...] = spec(REQUIRED, "bound on |∫e dt| per joint (anti-windup)",
                                    unit="rad·s", low=0.0, per="joint")


class Pid(ControlLaw):
    Params = PidParams
    signal_names = ("e", "integral")
    state_layout = StateLayout(
        StateField("integral", "joint", "∫e dt per joint (rad·s), within ±i_max"))

    def step(self, t: float, state: np.ndarray, measured: Measured,
             desired: Desired) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        p = self.params
        e = np.asarray(desired.q, float) - measured.q
        integral = np.clip(state + self.Ts * e, -np.array(p.i_max), np.array(p.i_max))
        u = (np.array(p.kp) * e + np.array(p.ki) * integral
             + np.array(p.kd) * (np.asarray(desired.dq, float) - measured.dq))
        return integral, u, np.concatenate([e, integral])
