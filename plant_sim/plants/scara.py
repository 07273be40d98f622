"""The true 3-link SCARA of seed 000: rigid dynamics plus friction and disturbance.

    M(q) q̈ + C(q, q̇) q̇ + G + f(q̇, t) + τ1(t) = u                          (models file A.1)
    f_i = F_v,i q̇_i + F_c,i sgn(q̇_i) + F_t,i sin(ω_f t)     (RECONSTRUCTED: 12, 0.2, 3, 3)
    τ1,i = D_i sin(ω_d t)                                    (RECONSTRUCTED: 5, 2)

State x = [q1, q2, q3, q̇1, q̇2, q̇3] (rad, rad, m, rad/s, rad/s, m/s); input u [N·m, N·m, N].
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from plant_sim.plants.base import PLANTS, Plant
from robotctl_ros.models.scara import ScaraModel, ScaraModelParams
from robotctl_ros.params import REQUIRED, spec


@dataclass(frozen=True)
class ScaraFriction:
    """f_i(q̇_i, t) = viscous_i q̇_i + coulomb_i sgn(q̇_i) + time_amplitude_i sin(time_omega t)."""

    viscous: tuple[float, ...] = spec(REQUIRED, "viscous coefficient F_v",
                                      unit="N·m·s/rad (N·s/m for joint 3)", low=0.0, size=3)
    coulomb: tuple[float, ...] = spec(REQUIRED, "Coulomb level F_c",
                                      unit="N·m (N for joint 3)", low=0.0, size=3)
    time_amplitude: tuple[float, ...] = spec(REQUIRED, "amplitude of the time term F_t",
                                             unit="N·m (N for joint 3)", size=3)
    time_omega: float = spec(REQUIRED, "angular frequency of the time term", unit="rad/s")


@dataclass(frozen=True)
class ScaraDisturbance:
    """τ1,i(t) = amplitude_i sin(omega t)."""

    amplitude: tuple[float, ...] = spec(REQUIRED, "disturbance amplitude",
                                        unit="N·m (N for joint 3)", size=3)
    omega: float = spec(REQUIRED, "disturbance angular frequency", unit="rad/s")


@dataclass(frozen=True)
class ScaraPlantParams:
    joint_names: tuple[str, ...] = spec(REQUIRED,
                                        "joint names, in state order", size=3)
    model: ScaraModelParams = spec(ScaraModelParams, "true inertial parameters")
    friction: ScaraFriction = spec(ScaraFriction, "friction f(q̇, t)")
    disturbance: ScaraDisturbance = spec(ScaraDisturbance, "external disturbance τ1(t)")
    q0: tuple[float, ...] = spec(REQUIRED, "initial joint positions",
                                 unit="rad, rad, m", size=3)
    dq0: tuple[float, ...] = spec(REQUIRED, "initial joint velocities",
                                  unit="rad/s, rad/s, m/s", size=3)


@PLANTS.register("scara")
class ScaraPlant(Plant):
    """True SCARA dynamics (model + friction + disturbance), effort input."""

    Params = ScaraPlantParams

    def __init__(self, params: ScaraPlantParams):
        super().__init__(params)
        self.model = ScaraModel(params.model)
        fr, di = params.friction, params.disturbance
        self._fv = np.array(fr.viscous)
        self._fc = np.array(fr.coulomb)
        self._ft = np.array(fr.time_amplitude)
        self._wf = fr.time_omega
        self._da = np.array(di.amplitude)
        self._wd = di.omega

    def initial_state(self) -> np.ndarray:
        return np.concatenate([self.params.q0, self.params.dq0]).astype(float)

    def friction(self, t: float, dq: np.ndarray) -> np.ndarray:
        """f(q̇, t) [N·m, N·m, N]."""
        return self._fv * dq + self._fc * np.sign(dq) + self._ft * math.sin(self._wf * t)

    def disturbance(self, t: float) -> np.ndarray:
        """τ1(t) [N·m, N·m, N]."""
        return self._da * math.sin(self._wd * t)

    def derivative(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        q, dq = x[:3], x[3:]
        tau = u - self.friction(t, dq) - self.disturbance(t)
        out = np.empty(6)
        out[:3] = dq
        out[3:] = self.model.forward_dynamics(q, dq, tau)
        return out

    def measure(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return x[:3].copy(), x[3:].copy()
