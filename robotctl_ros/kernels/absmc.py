"""Adaptive backstepping sliding-mode control of the flexible link (seed 002, eq. 15-43; the
equations are written out in ``robotctl_ros.control.absmc``), QF and BLF forms, and the
regressor W of eq. (13) (``robotctl_ros.models.flexible_link.regressor``).

p: :data:`ABSMC`, P = len(ϑ); work: W ((n) × P, row-major) and α, α̇, s, z1, ż1, a, v
(n each). A sample with |z1_i| ≥ kb_i (BLF) returns status 1: the law is undefined there.
"""
from __future__ import annotations

import math

from numba import njit

from robotctl_ros.kernels.layout import ParamField, ParamLayout

ABSMC = ParamLayout(
    "absmc",
    ParamField("form", 1, "the Lyapunov form: 0 quadratic (QF), 1 barrier (BLF)"),
    ParamField("cancel_coupling", 1, "1: add -z1/(kb² - z1²) to U (BLF only)"),
    ParamField("Delta", 1, "boundary-layer width Δ of sat(s/Δ) [unit of s]"),
    ParamField("sigma", 1, "σ-modification of the adaptation [1]"),
    ParamField("Ts", 1, "sample period T_s [s]"),
    ParamField("c1", "joint", "backstepping gain c1 [1/s]"),
    ParamField("lam", "joint", "sliding-surface slope λ [1/s]"),
    ParamField("k", "joint", "proportional reaching gain k"),
    ParamField("eta", "joint", "switching gain η"),
    ParamField("mask", "joint", "1 on an actuated coordinate, 0 on a modal one"),
    ParamField("kb2", "joint", "the barrier's kb² per coordinate (ones for QF, unread)"),
    ParamField("Gamma", "any", "adaptation gains Γ (one per parameter of ϑ)"))
_B, _J = ABSMC.base, ABSMC.per_joint


@njit(cache=True)
def regressor(x1, x2, a, v, W):
    """W(x1, x2, a, v) with M a + V v + F + K = W ϑ, ϑ = [J_t, h_i, μ_q, b, d_ij (i ≤ j), k_i]
    (docs/models/flexible_arms.md A.3.2, any N = len(x1) - 1); W is (1 + N, P), overwritten."""
    N = x1.size - 1
    width = W.shape[1]
    W[:, :] = 0.0
    dth = x2[0]
    W[0, 0] = a[0]
    mu = 1 + N
    s1 = 0.0
    for i in range(N):
        s1 += x1[1 + i] * v[1 + i]
    s2 = 0.0
    for i in range(N):
        s2 += x1[1 + i] * (x1[1 + i] * a[0] + x2[1 + i] * v[0])
    W[0, mu] = dth * s1 + s2
    W[0, mu + 1] = dth
    col = mu + 2
    for i in range(N):
        W[0, 1 + i] = a[1 + i]
        W[1 + i, 1 + i] = a[0]
        W[1 + i, mu] = a[1 + i] - dth * x1[1 + i] * v[0]
        W[1 + i, width - N + i] = x1[1 + i]
        for j in range(i, N):
            W[1 + i, col] = x2[1 + j]
            if j != i:
                W[1 + j, col] = x2[1 + i]
            col += 1


@njit(cache=True)
def absmc_step(t, z, q, dq, effort, wrench, qd, dqd, ddqd, p, work, z_next, u, signals):
    """One sample of U = W ϑ̂ - η Δ sat(s/Δ) - k s (- Δ_b z1), τ = mask U,
    ϑ̂_{k+1} = ϑ̂_k - Ts Γ (Wᵀ s + σ ϑ̂_k); signals z1, s, ϑ̂, ||ϑ̂||."""
    B, J, n = _B, _J, q.size
    gamma = p[B.Gamma + J.Gamma * n:]
    P = gamma.size
    blf, cancel = p[B.form] != 0.0, p[B.cancel_coupling] != 0.0
    delta, sigma, ts = p[B.Delta], p[B.sigma], p[B.Ts]
    oc, ol, ok, oe = B.c1 + J.c1 * n, B.lam + J.lam * n, B.k + J.k * n, B.eta + J.eta * n
    om, ob = B.mask + J.mask * n, B.kb2 + J.kb2 * n
    c, lam, k, eta = p[oc:oc + n], p[ol:ol + n], p[ok:ok + n], p[oe:oe + n]
    mask, kb2 = p[om:om + n], p[ob:ob + n]
    W = work[:n * P].reshape((n, P))
    b = n * P
    alpha, dalpha, s = work[b:b + n], work[b + n:b + 2 * n], work[b + 2 * n:b + 3 * n]
    z1, dz1 = work[b + 3 * n:b + 4 * n], work[b + 4 * n:b + 5 * n]
    a, v = work[b + 5 * n:b + 6 * n], work[b + 6 * n:b + 7 * n]
    for i in range(n):
        z1[i] = q[i] - qd[i]
        dz1[i] = dq[i] - dqd[i]
    for i in range(n):
        if blf:
            room = kb2[i] - z1[i] * z1[i]
            if room <= 0.0:
                return 1
            alpha[i] = dqd[i] - c[i] * z1[i] * room
            dalpha[i] = ddqd[i] - c[i] * (kb2[i] - 3.0 * z1[i] * z1[i]) * dz1[i]
        else:
            alpha[i] = dqd[i] - c[i] * z1[i]
            dalpha[i] = ddqd[i] - c[i] * dz1[i]
    for i in range(n):
        s[i] = lam[i] * z1[i] + dq[i] - alpha[i]
        a[i] = dalpha[i] - lam[i] * dz1[i]
        v[i] = alpha[i] - lam[i] * z1[i]
    regressor(q, dq, a, v, W)
    for i in range(n):
        wt = 0.0
        for j in range(P):
            wt += W[i, j] * z[j]
        U = wt - eta[i] * (delta * min(max(s[i] / delta, -1.0), 1.0)) - k[i] * s[i]
        if blf and cancel:
            U = U - z1[i] / (kb2[i] - z1[i] * z1[i])
        u[i] = mask[i] * U
    norm2 = 0.0
    for j in range(P):
        ws = 0.0
        for i in range(n):
            ws += W[i, j] * s[i]
        z_next[j] = z[j] - ts * gamma[j] * (ws + sigma * z[j])
        norm2 += z[j] * z[j]
    for i in range(n):
        signals[i] = z1[i]
        signals[n + i] = s[i]
    for j in range(P):
        signals[2 * n + j] = z[j]
    signals[2 * n + P] = math.sqrt(norm2)
    return 0
