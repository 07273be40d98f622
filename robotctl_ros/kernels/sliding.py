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
from robotctl_ros.kernels.layout import ParamField, ParamLayout, size

SMC = ParamLayout("smc", ParamField("lam", "joint", "sliding-surface slope λ [1/s]"),
                  ParamField("k", "joint", "switching gain K [N·m or N]"))
PD = ParamLayout("pd", ParamField("kp", "joint", "proportional gain [N·m/rad or N/m]"),
                 ParamField("kd", "joint", "derivative gain [N·m·s/rad or N·s/m]"))
RBFNN_FSMC = ParamLayout(
    "rbfnn_fuzzy_smc",
    ParamField("sigmoid_slope", 1, "slope of the shifted sigmoid h(s) [1/(unit of s)]"),
    ParamField("Ts_eta", 1, "the sample period times the learning rate, T_s η"),
    ParamField("M", 1, "fuzzy sets per joint, the size of α, σ, θ over n (packed: the kernel "
                       "then needs no integer division)"),
    ParamField("lam", "joint", "sliding-surface slope λ [1/s]"),
    ParamField("alpha", "any", "the fuzzy gain's input centres α (n × M, joint-major) "
                               "[unit of s]"),
    ParamField("sigma", "any", "their widths σ (n × M) [unit of s]"),
    ParamField("theta", "any", "the singletons θ of each rule (n × M) [N·m or N]"),
    ParamField("lo", "joint", "s clipped from below to lo [unit of s]"),
    ParamField("hi", "joint", "and from above to hi [unit of s]"),
    ParamField("c", "any", "the RBF centres c_j (J) [unit of s]"),
    ParamField("inv_two_sigma2", "any", "1/(2 σ_j²) of each centre (J)"))
# (the fields' header indices, module constants the kernels read)
RBFNN_FSMC_AT, _RBFNN_FSMC_LEAD = RBFNN_FSMC.at, RBFNN_FSMC.lead
_SMC_B, _SMC_J, _PD_B, _PD_J = SMC.base, SMC.per_joint, PD.base, PD.per_joint


@njit(cache=True)
def smc_step(t, z, q, dq, effort, wrench, qd, dqd, ddqd, p, work, z_next, u, signals):
    """u = -K sgn(s), s = (q̇ - q̇_d) + λ (q - q_d) (seed 000, eq. (5)); p: :data:`SMC`;
    signals: s."""
    n = q.size
    lam, K = _SMC_B.lam + _SMC_J.lam * n, _SMC_B.k + _SMC_J.k * n
    for i in range(n):
        signals[i] = (dq[i] - dqd[i]) + p[lam + i] * (q[i] - qd[i])
        u[i] = -p[K + i] * np.sign(signals[i])
    return 0


@njit(cache=True)
def rbfnn_fsmc_step(t, z, q, dq, effort, wrench, qd, dqd, ddqd, p, work, z_next, u, signals):
    """u = u_eq + u_c (seed 000, eq. (4)): u_c,i = -K_i(s_i) tanh(a s_i / 2) with the fuzzy gain
    K_i, u_eq = Wᵀ g(s) with W_k (hidden × n, z row-major), W_{k+1} = W_k - Ts η g sᵀ.

    p: :data:`RBFNN_FSMC` (J centres, M fuzzy sets per joint); work: g (J); signals: s, K,
    u_eq, u_c (n each), ||W||_F.
    """
    F, L = RBFNN_FSMC_AT, _RBFNN_FSMC_LEAD
    n, J = q.size, size(p, F.c)
    a, ts_eta, M, lam = p[L.sigmoid_slope], p[L.Ts_eta], int(p[L.M]), L.lam
    alpha, sigma, theta = int(p[F.alpha]), int(p[F.sigma]), int(p[F.theta])
    lo, hi, c, inv2s2 = int(p[F.lo]), int(p[F.hi]), int(p[F.c]), int(p[F.inv_two_sigma2])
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
    """u = -k_p (q - q_d) - k_v (q̇ - q̇_d) per coordinate; p: :data:`PD`."""
    n = q.size
    kp, kv = _PD_B.kp + _PD_J.kp * n, _PD_B.kd + _PD_J.kd * n
    for i in range(n):
        u[i] = -p[kp + i] * (q[i] - qd[i]) - p[kv + i] * (dq[i] - dqd[i])
    return 0
