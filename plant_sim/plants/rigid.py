"""Rigid arms driven by joint torques, with friction and an external disturbance:

    M(q) q̈ + C(q, q̇) q̇ + G(q) + f(q̇, t) + τ_d(t) = u
    f_i = F_v,i q̇_i + F_c,i sgn(q̇_i) + F_t,i sin(ω_f t)     (seed 000: 12, 0.2, 3, 3)
    τ_d,i = D_i sin(ω_d t)                                   (seed 000: 5, 2)

State x = [q, q̇]; input u [N·m, N for a prismatic joint]. The rigid-body model is the same
class the controllers use as their nominal model, built here from the plant's (true) values.
Registered plants: ``scara`` (seed 000) and ``planar3`` (seed 001).
"""
from __future__ import annotations

from dataclasses import dataclass, make_dataclass
from typing import ClassVar

import numpy as np

from plant_sim.plants.base import Plant, Skeleton
from robotctl_ros.kernels.rigid import (
    PLANAR3_PLANT,
    SCARA_PLANT,
    joint_sensors,
    planar3_derivative,
    scara_derivative,
)
from robotctl_ros.models.planar3 import Planar3Model, Planar3Params
from robotctl_ros.models.scara import ScaraModel, ScaraModelParams
from robotctl_ros.params import REQUIRED, ParameterError, spec


@dataclass(frozen=True)
class JointFriction:
    """f_i(q̇_i, t) = viscous_i q̇_i + coulomb_i sgn(q̇_i) + time_amplitude_i sin(time_omega t)."""

    viscous: tuple[float, ...] = spec(REQUIRED, "viscous coefficient F_v",
                                      unit="N·m·s/rad (N·s/m prismatic)", low=0.0)
    coulomb: tuple[float, ...] = spec(REQUIRED, "Coulomb level F_c", unit="N·m (N prismatic)",
                                      low=0.0)
    time_amplitude: tuple[float, ...] = spec(REQUIRED, "amplitude of the time term F_t",
                                             unit="N·m (N prismatic)")
    time_omega: float = spec(REQUIRED, "angular frequency of the time term", unit="rad/s")


@dataclass(frozen=True)
class SinusoidalDisturbance:
    """τ_d,i(t) = amplitude_i sin(omega t)."""

    amplitude: tuple[float, ...] = spec(REQUIRED, "disturbance amplitude",
                                        unit="N·m (N prismatic)")
    omega: float = spec(REQUIRED, "disturbance angular frequency", unit="rad/s")


class RigidArmPlant(Plant):
    """True rigid-arm dynamics (model + friction + disturbance), effort input."""

    Model: ClassVar[type]
    sensors_kernel = staticmethod(joint_sensors)

    def __init__(self, params):
        super().__init__(params)
        for name in ("q0", "dq0", "friction.viscous", "friction.coulomb",
                     "friction.time_amplitude", "disturbance.amplitude"):
            value = params
            for part in name.split("."):
                value = getattr(value, part)
            if len(value) != self.n:
                raise ParameterError(f"plant.{name}", f"expected {self.n} values (one per "
                                     f"joint), got {len(value)}")
        self.model = self.Model(params.model)
        fr, di = params.friction, params.disturbance
        self._fv, self._fc = np.array(fr.viscous), np.array(fr.coulomb)
        self._ft, self._wf = np.array(fr.time_amplitude), fr.time_omega
        self._da, self._wd = np.array(di.amplitude), di.omega
        self._packed = self.param_layout.pack(model=self.model.pack(), F_v=self._fv,
                                              F_c=self._fc, F_t=self._ft, omega_f=self._wf,
                                              D=self._da, omega_d=self._wd)

    def initial_state(self) -> np.ndarray:
        return np.concatenate([self.params.q0, self.params.dq0]).astype(float)

    def skeleton(self, q: np.ndarray) -> Skeleton:
        """The model's joint points: base, joints, end effector."""
        points = self.model.joint_points(q)
        return Skeleton(points, tuple(range(len(points) - 1)))

    def measure(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return x[:self.n].copy(), x[self.n:].copy()


def _plant_params(name: str, model_params: type, joints: int) -> type:
    """The parameter schema of a rigid arm whose model takes ``model_params``."""
    return make_dataclass(f"{name}PlantParams", [
        ("joint_names", tuple[str, ...], spec(REQUIRED, "joint names, in state order",
                                              size=joints, unique=True)),
        ("model", model_params, spec(model_params, "true rigid-body parameters")),
        ("friction", JointFriction, spec(JointFriction, "friction f(q̇, t)")),
        ("disturbance", SinusoidalDisturbance, spec(SinusoidalDisturbance,
                                                    "external disturbance τ_d(t)")),
        ("q0", tuple[float, ...], spec(REQUIRED, "initial joint positions", unit="rad or m")),
        ("dq0", tuple[float, ...], spec(REQUIRED, "initial joint velocities",
                                        unit="rad/s or m/s")),
    ], frozen=True)


class ScaraPlant(RigidArmPlant):
    """3-link SCARA of seed 000 (RRP)."""
    kind = "scara"

    Model = ScaraModel
    derivative_kernel = staticmethod(scara_derivative)
    param_layout = SCARA_PLANT
    Params = _plant_params("Scara", ScaraModelParams, 3)


class Planar3Plant(RigidArmPlant):
    """3-DOF planar RRR arm of seed 001 in a vertical plane."""
    kind = "planar3"

    Model = Planar3Model
    derivative_kernel = staticmethod(planar3_derivative)
    param_layout = PLANAR3_PLANT
    Params = _plant_params("Planar3", Planar3Params, 3)
