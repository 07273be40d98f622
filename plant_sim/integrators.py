"""Fixed-step integration with a zero-order-held input."""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

Derivative = Callable[[float, np.ndarray, np.ndarray], np.ndarray]


def rk4_zoh(f: Derivative, t: float, x: np.ndarray, u: np.ndarray, period: float,
            substeps: int) -> np.ndarray:
    """Integrate ẋ = f(t, x, u) over [t, t + period] with ``substeps`` classical RK4 steps.

    ``u`` is held constant over the period (zero-order hold, as a sampled controller applies it).
    """
    h = period / substeps
    for i in range(substeps):
        ti = t + i * h
        k1 = f(ti, x, u)
        k2 = f(ti + 0.5 * h, x + (0.5 * h) * k1, u)
        k3 = f(ti + 0.5 * h, x + (0.5 * h) * k2, u)
        k4 = f(ti + h, x + h * k3, u)
        x = x + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
    return x
