"""References, one sample each: ``sample(t, p, qd, dqd, ddqd)`` (joint or task coordinates)."""
from __future__ import annotations

import math

from numba import njit

from robotctl_ros.kernels.layout import ParamField, ParamLayout

HOLD = ParamLayout("hold")
SINUSOID = ParamLayout(
    "sinusoid",
    ParamField("offset", "joint", "c, the centre of the motion [rad, m]"),
    ParamField("amplitude", "joint", "A [rad, m]"),
    ParamField("omega", "joint", "ω [rad/s]"),
    ParamField("phase", "joint", "φ [rad]"))
TASK_CIRCLE = ParamLayout(
    "task_circle",
    ParamField("centre", 3, "the circle's centre c [m]"),
    ParamField("radius", 1, "ρ [m]"),
    ParamField("omega", 1, "ω [rad/s]"),
    ParamField("orientation", 3, "the tool's orientation φ held [rad]"))
TASK_LINE = ParamLayout(
    "task_line",
    ParamField("t0", 1, "the motion starts at t0 [s]"),
    ParamField("T", 1, "and lasts T [s]"),
    ParamField("start", "any", "the start of each coordinate moved (k) [m, rad]"),
    ParamField("delta", "any", "end - start (k) [m, rad]"))
_SIN_B, _SIN_J = SINUSOID.base, SINUSOID.per_joint
_CIRCLE, _LINE = TASK_CIRCLE.offsets, TASK_LINE.at


@njit(cache=True)
def hold_sample(t, p, qd, dqd, ddqd):
    """Zero offsets from the posture at the first sample (a relative reference: the safety
    layer adds that posture, :func:`robotctl_ros.kernels.safety.approach`); p unused."""
    qd[:] = 0.0
    dqd[:] = 0.0
    ddqd[:] = 0.0


@njit(cache=True)
def sinusoid_sample(t, p, qd, dqd, ddqd):
    """q_d,i = c_i + A_i sin(ω_i t + φ_i) and its derivatives; p: :data:`SINUSOID`."""
    B, J, n = _SIN_B, _SIN_J, qd.size
    oc, oa = B.offset + J.offset * n, B.amplitude + J.amplitude * n
    ow, oph = B.omega + J.omega * n, B.phase + J.phase * n
    for i in range(n):
        c, a, w, ph = p[oc + i], p[oa + i], p[ow + i], p[oph + i]
        arg = w * t + ph
        s, co = math.sin(arg), math.cos(arg)
        qd[i] = c + a * s
        dqd[i] = a * w * co
        ddqd[i] = -a * w * w * s


@njit(cache=True)
def task_circle_sample(t, p, qd, dqd, ddqd):
    """x_d = [c_x + ρ sin ωt, c_y - ρ cos ωt, c_z, φ] and its derivatives (task coordinates);
    p: :data:`TASK_CIRCLE`."""
    O = _CIRCLE
    rho, w = p[O.radius], p[O.omega]
    s, c = math.sin(w * t), math.cos(w * t)
    qd[0], qd[1], qd[2] = p[O.centre] + rho * s, p[O.centre + 1] - rho * c, p[O.centre + 2]
    for i in range(3):
        qd[3 + i] = p[O.orientation + i]
    dqd[:] = 0.0
    ddqd[:] = 0.0
    dqd[0], dqd[1] = rho * w * c, rho * w * s
    ddqd[0], ddqd[1] = -rho * w * w * s, rho * w * w * c


@njit(cache=True)
def task_line_sample(t, p, qd, dqd, ddqd):
    """x_c = start + (end - start) s(τ), s = 10τ³ - 15τ⁴ + 6τ⁵, τ = clip((t - t0)/T, 0, 1), and
    its derivatives; p: :data:`TASK_LINE` (k coordinates)."""
    F = _LINE
    k = qd.size
    t0, T = p[int(p[F.t0])], p[int(p[F.T])]
    start, delta = int(p[F.start]), int(p[F.delta])
    tau = min(max((t - t0) / T, 0.0), 1.0)
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)
    ds = 30 * tau**2 * (1 - tau) ** 2 / T
    dds = 60 * tau * (1 - tau) * (1 - 2 * tau) / T**2
    for i in range(k):
        d = p[delta + i]
        qd[i] = p[start + i] + d * s
        dqd[i] = d * ds
        ddqd[i] = d * dds


VIA_POINTS = ParamLayout(
    "joint_via_points",
    ParamField("times", "any", "the via points' times t_0 < .. < t_k [s]"),
    ParamField("coefficients", "any", "per segment s and joint i the quintic's c_0..c_5 in "
                                      "τ = t - t_s (segment-major, then joint) [rad, m]"))
_VIA = VIA_POINTS.at


@njit(cache=True)
def via_points_sample(t, p, qd, dqd, ddqd):
    """q_d(t) on the quintic segment holding t (held at the first and last via point outside
    [t_0, t_k]), its rate and acceleration; p: :data:`VIA_POINTS`."""
    F = _VIA
    n = qd.size
    times, coef = int(p[F.times]), int(p[F.coefficients])
    k = int(p[F.times + 1]) - times - 1          # segments
    s, hi = 0, k - 1          # (the last segment starting at or before t: bisection)
    while s < hi:
        mid = (s + hi + 1) // 2
        if t >= p[times + mid]:
            s = mid
        else:
            hi = mid - 1
    tau = min(max(t - p[times + s], 0.0), p[times + s + 1] - p[times + s])
    moving = p[times] <= t <= p[times + k]
    for i in range(n):
        c = coef + 6 * (n * s + i)
        c0, c1, c2, c3, c4, c5 = p[c], p[c + 1], p[c + 2], p[c + 3], p[c + 4], p[c + 5]
        qd[i] = c0 + tau * (c1 + tau * (c2 + tau * (c3 + tau * (c4 + tau * c5))))
        if moving:
            dqd[i] = c1 + tau * (2 * c2 + tau * (3 * c3 + tau * (4 * c4 + tau * 5 * c5)))
            ddqd[i] = 2 * c2 + tau * (6 * c3 + tau * (12 * c4 + tau * 20 * c5))
        else:
            dqd[i] = 0.0
            ddqd[i] = 0.0


FOURIER = ParamLayout(
    "fourier",
    ParamField("omega_f", 1, "ω_f, the base frequency: the motion repeats every 2π/ω_f [rad/s]"),
    ParamField("offset", "joint", "q_i0, the centre of each joint's motion [rad, m]"),
    ParamField("coefficients", "any", "a_il then b_il (joint-major, l = 1..L) of the "
                                      "velocity's series [rad/s, m/s]"))
_FB, _FJ = FOURIER.base, FOURIER.per_joint


@njit(cache=True)
def fourier_sample(t, p, qd, dqd, ddqd):
    """The finite Fourier series of excitation (Swevers et al. 1997): per joint
    q_d,i = q_i0 + Σ_l (a_il sin(l ω_f t) - b_il cos(l ω_f t)) / (l ω_f), its rate
    Σ_l a_il cos + b_il sin and acceleration; p: :data:`FOURIER`."""
    n = qd.size
    w = p[_FB.omega_f]
    oc = _FB.offset + _FJ.offset * n
    oa = _FB.coefficients + _FJ.coefficients * n
    L = (p.size - oa) // (2 * n)
    ob = oa + n * L
    for i in range(n):
        q, dq, ddq = p[oc + i], 0.0, 0.0
        for m in range(L):
            wl = (m + 1) * w
            s, c = math.sin(wl * t), math.cos(wl * t)
            a, b = p[oa + i * L + m], p[ob + i * L + m]
            q += (a * s - b * c) / wl
            dq += a * c + b * s
            ddq += wl * (b * c - a * s)
        qd[i], dqd[i], ddqd[i] = q, dq, ddq
