"""Adaptive backstepping sliding-mode control of the flexible link (seed 002, eq. 15-43; the
equations are written out in ``robotctl_ros.control.absmc``), QF and BLF forms, and the
regressor W of eq. (13) (``robotctl_ros.models.flexible_link.regressor``).

p = [n, P, form (0 QF, 1 BLF), cancel_coupling, Δ, σ, Ts, c1 (n), λ (n), k (n), η (n), Γ (P),
mask (n), kb² (n)], P = len(ϑ); work: W ((n) × P, row-major) and α, α̇, s, z1, ż1, a, v
(n each). A sample with |z1_i| ≥ kb_i (BLF) returns status 1: the law is undefined there.
"""
from __future__ import annotations

import math

from numba import njit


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
    n, P = int(p[0]), int(p[1])
    blf, cancel = p[2] != 0.0, p[3] != 0.0
    delta, sigma, ts = p[4], p[5], p[6]
    o = 7
    c, lam, k, eta = p[o:o + n], p[o + n:o + 2 * n], p[o + 2 * n:o + 3 * n], \
        p[o + 3 * n:o + 4 * n]
    o += 4 * n
    gamma, mask, kb2 = p[o:o + P], p[o + P:o + P + n], p[o + P + n:o + P + 2 * n]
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
