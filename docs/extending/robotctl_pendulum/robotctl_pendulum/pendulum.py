"""A damped pendulum on one revolute joint, torque input:

    m l² θ̈ = u - b θ̇ - m g l sin θ        (θ from hanging straight down [rad])
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from plant_sim.plants import Plant
from plant_sim.plants.base import Skeleton
from robotctl_ros.params import REQUIRED, spec


@dataclass(frozen=True)
class PendulumModel:
    m: float = spec(REQUIRED, "bob mass", unit="kg", low=0.0, strict_low=True)
    l: float = spec(REQUIRED, "rod length, pivot to bob", unit="m", low=0.0, strict_low=True)
    b: float = spec(0.0, "viscous friction at the pivot", unit="N·m·s/rad", low=0.0)
    g: float = spec(9.81, "gravity acceleration", unit="m/s^2", low=0.0)


@dataclass(frozen=True)
class PendulumParams:
    joint_names: tuple[str, ...] = spec(REQUIRED, "the pivot's joint name", size=1)
    model: PendulumModel = spec(PendulumModel, "the true values")
    q0: tuple[float, ...] = spec((0.0,), "initial angle θ(0)", unit="rad", size=1)
    dq0: tuple[float, ...] = spec((0.0,), "initial rate θ̇(0)", unit="rad/s", size=1)


class Pendulum(Plant):
    """State x = [θ, θ̇]; joint_states carry θ, θ̇ and the torque applied."""

    Params = PendulumParams

    def initial_state(self) -> np.ndarray:
        return np.array([*self.params.q0, *self.params.dq0], dtype=float)

    def derivative(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        p = self.params.model
        ddq = (u[0] - p.b * x[1] - p.m * p.g * p.l * math.sin(x[0])) / (p.m * p.l * p.l)
        return np.array([x[1], ddq])

    def measure(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return x[:1].copy(), x[1:].copy()

    def skeleton(self, q: np.ndarray) -> Skeleton:
        """Pivot and bob, in the x-z plane [m]."""
        length = self.params.model.l
        points = np.array([[0.0, 0.0, 0.0],
                           [length * math.sin(q[0]), 0.0, -length * math.cos(q[0])]])
        return Skeleton(points, (0,))
