"""The controller's safety layer around any law, one sample each: the measured state against its
soft limits, the reference's approach from the measured posture, the command against the
actuator limits. Every loop calls these (the controller node and the in-process loop through
:class:`robotctl_ros.control.loop.ControlLoop`, the compiled loop inline), so they agree bit for
bit.

Packed limits ``pc`` (:func:`robotctl_ros.control.limits.pack`), n joints:
``[effort (n), effort_rate (n), lower (n), upper (n), velocity (n), approach_s, relative,
limited_signal]``, an absent limit as +inf (lower: -inf). ``relative``: the reference gives
offsets from the posture at the first sample (``hold``); ``limited_signal``: the law's signals
end with the count of limited command entries.
"""
from __future__ import annotations

import math

from numba import njit

#: where approach_s, relative and limited_signal stand after the five per-joint blocks
APPROACH_AT, RELATIVE_AT, LIMITED_AT = 0, 1, 2


@njit(cache=True, nogil=True)
def state_beyond_limits(q, dq, pc):
    """0 if the measured q [rad, m] is within [lower, upper] and |q̇| within velocity for every
    joint; else i + 1 (joint i's position) or n + i + 1 (joint i's velocity), the first found.
    A non-finite rate (no rate sensors) is not checked."""
    n = q.size
    for i in range(n):
        if not pc[2 * n + i] <= q[i] <= pc[3 * n + i]:
            return i + 1
    for i in range(n):
        v = dq[i]
        if math.isfinite(v) and abs(v) > pc[4 * n + i]:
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
    base = 5 * n
    if pc[base + RELATIVE_AT] != 0.0:
        for i in range(n):
            qd[i] = q0[i] + qd[i]
    big_t = pc[base + APPROACH_AT]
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
    changed = 0
    for i in range(n):
        v = u[i]
        if not math.isfinite(v):
            continue
        step = pc[n + i] * period
        d = v - u_prev[i]
        if d > step:
            v = u_prev[i] + step
        elif d < -step:
            v = u_prev[i] - step
        lim = pc[i]
        if v > lim:
            v = lim
        elif v < -lim:
            v = -lim
        if v != u[i]:
            changed += 1
            u[i] = v
    return changed
