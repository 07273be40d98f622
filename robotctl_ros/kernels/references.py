"""References, one sample each: ``sample(t, p, qd, dqd, ddqd)`` (joint or task coordinates)."""
from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def hold_sample(t, p, qd, dqd, ddqd):
    """Zero offsets from the posture at the first sample (a relative reference: the safety
    layer adds that posture, :func:`robotctl_ros.kernels.safety.approach`); p unused."""
    qd[:] = 0.0
    dqd[:] = 0.0
    ddqd[:] = 0.0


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


@njit(cache=True)
def task_circle_sample(t, p, qd, dqd, ddqd):
    """x_d = [c_x + ρ sin ωt, c_y - ρ cos ωt, c_z, φ] and its derivatives (task coordinates);
    p = [c (3), ρ, ω, φ (3)]."""
    rho, w = p[3], p[4]
    s, c = math.sin(w * t), math.cos(w * t)
    qd[0], qd[1], qd[2] = p[0] + rho * s, p[1] - rho * c, p[2]
    for i in range(3):
        qd[3 + i] = p[5 + i]
    dqd[:] = 0.0
    ddqd[:] = 0.0
    dqd[0], dqd[1] = rho * w * c, rho * w * s
    ddqd[0], ddqd[1] = -rho * w * w * s, rho * w * w * c


@njit(cache=True)
def task_line_sample(t, p, qd, dqd, ddqd):
    """x_c = start + (end - start) s(τ), s = 10τ³ - 15τ⁴ + 6τ⁵, τ = clip((t - t0)/T, 0, 1), and
    its derivatives; p = [t0, T, start (k), end - start (k)]."""
    k = qd.size
    t0, T = p[0], p[1]
    tau = min(max((t - t0) / T, 0.0), 1.0)
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)
    ds = 30 * tau**2 * (1 - tau) ** 2 / T
    dds = 60 * tau * (1 - tau) * (1 - 2 * tau) / T**2
    for i in range(k):
        d = p[2 + k + i]
        qd[i] = p[2 + i] + d * s
        dqd[i] = d * ds
        ddqd[i] = d * dds
