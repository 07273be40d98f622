"""Switching functions of sliding-mode control, element-wise on arrays: ``sat(s / Φ)``, the
boundary-layer saturation of seed 001, eq. (3.48). (Seed 000's sgn and shifted sigmoid
tanh(a s / 2) are inside its laws' kernels, :mod:`robotctl_ros.kernels.sliding`.)
"""
from __future__ import annotations

import numpy as np


def sat(x: np.ndarray) -> np.ndarray:
    """Saturation: x clipped to [-1, 1] (minimum/maximum: same values as np.clip, a third of
    its per-call cost on small arrays)."""
    return np.minimum(np.maximum(x, -1.0), 1.0)
