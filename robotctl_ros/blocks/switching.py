"""Switching functions of sliding-mode control, element-wise on arrays.

- ``sgn(s)``: 1, 0, -1 (seed 000, eq. (5): the classical corrective term, which chatters);
- ``shifted_sigmoid(s, a) = 2 / (1 + exp(-a s)) - 1 = tanh(a s / 2)`` (seed 000, the
  replacement for sgn; ``a`` is the slope, 1/(unit of s));
- ``sat(s / Φ)``: the boundary-layer saturation of seed 001, eq. (3.48).
"""
from __future__ import annotations

import numpy as np


def sgn(s: np.ndarray) -> np.ndarray:
    """Signum with sgn(0) = 0."""
    return np.sign(s)


def shifted_sigmoid(s: np.ndarray, a: np.ndarray | float) -> np.ndarray:
    """2/(1+exp(-a s)) - 1, computed as tanh(a s / 2) (identical, and overflow-free)."""
    return np.tanh(0.5 * a * s)


def sat(x: np.ndarray) -> np.ndarray:
    """Saturation: x clipped to [-1, 1] (minimum/maximum: same values as np.clip, a third of
    its per-call cost on small arrays)."""
    return np.minimum(np.maximum(x, -1.0), 1.0)
