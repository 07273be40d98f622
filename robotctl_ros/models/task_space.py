"""Task-space coordinates of a tool frame, shared by every arm (the PUMA's DH model, URDF
chains, MuJoCo scenes): the pose x = [p, φ_x, φ_y, φ_z] with R = Rz(φ_z) Ry(φ_y) Rx(φ_x)
(docs/models/puma_pmdc.md 1.2) and the map between ZYX Euler rates and angular velocity."""
from __future__ import annotations

import math

import numpy as np

#: the task coordinates' names: position [m], then ZYX Euler angles [rad]
TASK_COORDINATES = ("x", "y", "z", "phi_x", "phi_y", "phi_z")


def rpy_zyx(R: np.ndarray) -> np.ndarray:
    """[φ_x, φ_y, φ_z] with R = Rz(φ_z) Ry(φ_y) Rx(φ_x) (docs/models/puma_pmdc.md 1.2)."""
    return np.array([math.atan2(R[2, 1], R[2, 2]),
                     math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0])),
                     math.atan2(R[1, 0], R[0, 0])])


def euler_rate_matrix(phi: np.ndarray) -> np.ndarray:
    """T(φ) with ω = T(φ) φ̇ for the ZYX convention; singular at φ_y = ±π/2."""
    cy, sy = math.cos(phi[1]), math.sin(phi[1])
    cz, sz = math.cos(phi[2]), math.sin(phi[2])
    return np.array([[cy * cz, -sz, 0.0], [cy * sz, cz, 0.0], [-sy, 0.0, 1.0]])


def euler_rate_matrix_inverse(phi: np.ndarray) -> np.ndarray:
    """T(φ)⁻¹ in closed form (φ̇ = T⁻¹ ω)."""
    cy, sy = math.cos(phi[1]), math.sin(phi[1])
    cz, sz = math.cos(phi[2]), math.sin(phi[2])
    return np.array([[cz / cy, sz / cy, 0.0], [-sz, cz, 0.0],
                     [cz * sy / cy, sz * sy / cy, 1.0]])
