"""The sliding surface shared by the sliding-mode laws of seed 000.

e = q - q_d, ė = q̇ - q̇_d, s = ė + λ e (one surface per joint, λ > 0 [1/s]).
"""
from __future__ import annotations

import numpy as np

from robotctl_ros.control.base import Measured
from robotctl_ros.reference import Desired


def sliding_surface(measured: Measured, desired: Desired, lam: np.ndarray) -> np.ndarray:
    """s = (q̇ - q̇_d) + λ (q - q_d), (n,)."""
    return (measured.dq - desired.dq) + lam * (measured.q - desired.q)
