"""The controller's safety layer around any law, one sample each: the measured state against its
soft limits, the reference's approach from the measured posture, the command against the
actuator limits. Every loop calls these (the controller node and the in-process loop through
:class:`robotctl_ros.control.loop.ControlLoop`, the compiled loop inline), so they agree bit for
bit.

Packed limits ``pc``: :data:`SAFETY` (:func:`robotctl_ros.control.limits.pack`), an absent
limit as +inf (lower: -inf).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from robotctl_ros.kernels.layout import ParamField, ParamLayout

SAFETY = ParamLayout(
    "safety",
    ParamField("effort", "joint", "|u| limit [N·m, N or V] (inf: none)"),
    ParamField("effort_rate", "joint", "|u̇| limit [N·m/s, N/s or V/s] (inf: none)"),
    ParamField("lower", "joint", "soft lower position limit, margin included [rad, m]"),
    ParamField("upper", "joint", "soft upper position limit, margin included [rad, m]"),
    ParamField("velocity", "joint", "soft |q̇| limit [rad/s, m/s] (inf: none)"),
    ParamField("approach_s", 1, "the reference's approach from the first posture [s] (0: "
                                "none)"),
    ParamField("relative", 1, "1: the reference gives offsets from the first posture (hold)"),
    ParamField("limited_signal", 1, "1: the law's signals end with the count of limited "
                                    "command entries"))
_B, _J = SAFETY.base, SAFETY.per_joint


@njit(cache=True, nogil=True, inline="always")
def safety_parts(pc, n):
    """(state_limited, from_posture, limited_signal): which parts of the layer a run of n
    joints has (soft state limits; a reference from the first posture; command limits,
    counted in the last signal)."""
    state_limited = False
    for i in range(_B.lower + _J.lower * n, _B.approach_s + _J.approach_s * n):
        if np.isfinite(pc[i]):
            state_limited = True
    from_posture = (pc[_B.approach_s + _J.approach_s * n] > 0.0
                    or pc[_B.relative + _J.relative * n] != 0.0)
    return state_limited, from_posture, pc[_B.limited_signal + _J.limited_signal * n] != 0.0


@njit(cache=True, nogil=True)
def state_beyond_limits(q, dq, pc):
    """0 if the measured q [rad, m] is within [lower, upper] and |q̇| within velocity for every
    joint; else i + 1 (joint i's position) or n + i + 1 (joint i's velocity), the first found.
    A non-finite rate (no rate sensors) is not checked."""
    n = q.size
    lower, upper = _B.lower + _J.lower * n, _B.upper + _J.upper * n
    velocity = _B.velocity + _J.velocity * n
    for i in range(n):
        if not pc[lower + i] <= q[i] <= pc[upper + i]:
            return i + 1
    for i in range(n):
        v = dq[i]
        if math.isfinite(v) and abs(v) > pc[velocity + i]:
            return n + i + 1
    return 0


@njit(cache=True, nogil=True)
def approach(t, pc, q0, qd, dqd, ddqd):
    """The reference sample (q_d, q̇_d, q̈_d, in place) as the controller tracks it, from the
    posture q0 at the first sample: offsets from q0 for a relative reference; then, for
    t < T = approach_s, the minimum-jerk blend q0 + s(τ)(q_d − q0), s = 10τ³ − 15τ⁴ + 6τ⁵,
    τ = t/T, with its first and second derivatives (so q, q̇, q̈ start at q0, 0, 0 and join
    the trajectory continuously at T). Joint-space references only."""
    n = q0.size
    if pc[_B.relative + _J.relative * n] != 0.0:
        for i in range(n):
            qd[i] = q0[i] + qd[i]
    big_t = pc[_B.approach_s + _J.approach_s * n]
    if big_t > 0.0 and t < big_t:
        tau = t / big_t
        s = tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau))
        ds = tau * tau * (30.0 + tau * (-60.0 + 30.0 * tau)) / big_t
        dds = tau * (60.0 + tau * (-180.0 + 120.0 * tau)) / (big_t * big_t)
        for i in range(n):
            e = qd[i] - q0[i]
            ddqd[i] = dds * e + 2.0 * ds * dqd[i] + s * ddqd[i]
            dqd[i] = ds * e + s * dqd[i]
            qd[i] = q0[i] + s * e


@njit(cache=True, nogil=True)
def limit_command(u, u_prev, pc, period):
    """The law's command u (in place) within the actuator limits: its change since the last
    command u_prev within ±effort_rate·T (effort_rate in N·m/s, N/s or V/s), then
    |u_i| ≤ effort [N·m, N or V];
    returns how many entries were changed. Entries that are not finite are left for the
    caller's check (a command that cannot be represented is an error, not a saturation)."""
    n = u.size
    effort, rate = _B.effort + _J.effort * n, _B.effort_rate + _J.effort_rate * n
    changed = 0
    for i in range(n):
        v = u[i]
        if not math.isfinite(v):
            continue
        step = pc[rate + i] * period
        d = v - u_prev[i]
        if d > step:
            v = u_prev[i] + step
        elif d < -step:
            v = u_prev[i] - step
        lim = pc[effort + i]
        if v > lim:
            v = lim
        elif v < -lim:
            v = -lim
        if v != u[i]:
            changed += 1
            u[i] = v
    return changed
