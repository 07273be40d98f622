"""Joint-space references, one sample each: ``sample(t, p, qd, dqd, ddqd)``."""
from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def sinusoid_sample(t, p, qd, dqd, ddqd):
    """q_d,i = c_i + A_i sin(ω_i t + φ_i) and its derivatives; p = [c, A, ω, φ] (n each)."""
    n = qd.size
    for i in range(n):
        c, a, w, ph = p[i], p[n + i], p[2 * n + i], p[3 * n + i]
        arg = w * t + ph
        s, co = math.sin(arg), math.cos(arg)
        qd[i] = c + a * s
        dqd[i] = a * w * co
        ddqd[i] = -a * w * w * s
