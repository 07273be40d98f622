"""The laws of seed 000 and the PD baseline of seed 002, one sample each (equations in
``robotctl_ros.control.smc``, ``.rbfnn_fuzzy_smc`` and ``.pd``).

Every law kernel has the signature
``step(t, z, q, dq, effort, wrench, qd, dqd, ddqd, p, work, z_next, u, signals)``: law state
z (flat), measured q [rad, m], q̇, joint_states effort, wrench (fx..tz), desired q_d, q̇_d, q̈_d,
packed parameters p, a scratch array ``work`` (the law's ``work_size``); it writes the next
state, the command u and the signals and returns 0, or a law-specific non-zero status where
the law is undefined (the Python class says why: ``ControlLaw.failure``).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from robotctl_ros.kernels.blocks import rbf_hidden, singleton_fuzzy


@njit(cache=True)
def smc_step(t, z, q, dq, effort, wrench, qd, dqd, ddqd, p, work, z_next, u, signals):
    """u = -K sgn(s), s = (q̇ - q̇_d) + λ (q - q_d) (seed 000, eq. (5)); p = [λ (n), K (n)];
    signals: s."""
    n = q.size
    for i in range(n):
        signals[i] = (dq[i] - dqd[i]) + p[i] * (q[i] - qd[i])
        u[i] = -p[n + i] * np.sign(signals[i])
    return 0


@njit(cache=True)
def rbfnn_fsmc_step(t, z, q, dq, effort, wrench, qd, dqd, ddqd, p, work, z_next, u, signals):
    """u = u_eq + u_c (seed 000, eq. (4)): u_c,i = -K_i(s_i) tanh(a s_i / 2) with the fuzzy gain
    K_i, u_eq = Wᵀ g(s) with W_k (hidden × n, z row-major), W_{k+1} = W_k - Ts η g sᵀ.

    p = [n, J, M, a, Ts η, λ (n), α (n M), σ (n M), θ (n M), lo (n), hi (n), c (J),
    1/(2σ_j²) (J)]; work: g (J); signals: s, K, u_eq, u_c (n each), ||W||_F.
    """
    n, J, M = int(p[0]), int(p[1]), int(p[2])
    a, ts_eta = p[3], p[4]
    lam = 5
    alpha = lam + n
    sigma, theta = alpha + n * M, alpha + 2 * n * M
    lo = alpha + 3 * n * M
    hi = lo + n
    c = hi + n
    inv2s2 = c + J
    s, g = signals, work
    for i in range(n):
        s[i] = (dq[i] - dqd[i]) + p[lam + i] * (q[i] - qd[i])
    rbf_hidden(s, n, p, c, inv2s2, J, g)
    w2 = 0.0
    for k in range(n):
        K = singleton_fuzzy(s[k], p, alpha + k * M, sigma + k * M, theta + k * M, M,
                            p[lo + k], p[hi + k])
        u_c = -K * math.tanh(0.5 * a * s[k])
        u_eq = 0.0
        for j in range(J):
            u_eq += g[j] * z[j * n + k]
        signals[n + k] = K
        signals[2 * n + k] = u_eq
        signals[3 * n + k] = u_c
        u[k] = u_eq + u_c
    for j in range(J):
        for k in range(n):
            w = z[j * n + k]
            w2 += w * w
            z_next[j * n + k] = w - (ts_eta * g[j]) * s[k]
    signals[4 * n] = math.sqrt(w2)
    return 0


@njit(cache=True)
def pd_step(t, z, q, dq, effort, wrench, qd, dqd, ddqd, p, work, z_next, u, signals):
    """u = -k_p (q - q_d) - k_v (q̇ - q̇_d) per coordinate; p = [k_p (n), k_v (n)]."""
    n = q.size
    for i in range(n):
        u[i] = -p[i] * (q[i] - qd[i]) - p[n + i] * (dq[i] - dqd[i])
    return 0
