"""The planar RRR arm's kinematics (seed 001, eqs. 3.8-3.22; written out in
``robotctl_ros.models.planar3``), the task-space circle reference through them, the Mamdani
tuners and the integral sliding-mode laws (ISMC, AFISMC; ``robotctl_ros.control.ismc``).

Links ``L`` = (L1, L2, L3) [m]; θ [rad].
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from robotctl_ros.kernels.bind import slot, template
from robotctl_ros.kernels.layout import ParamField, ParamLayout, field, scalar, size

MAMDANI = ParamLayout(
    "mamdani",
    ParamField("hw1", 1, "half width of the first input's triangles"),
    ParamField("hw2", 1, "half width of the second input's (1 with one input)"),
    ParamField("c1", "any", "the first input's centres (M1)"),
    ParamField("c2", "any", "the second input's centres (M2; none with one input)"),
    ParamField("rules", "any", "output-set index of each rule (M1 × max(M2, 1), row-major)"),
    ParamField("y", "any", "the sampled output universe (P points)"),
    ParamField("sets", "any", "each output set's membership at each point (K × P)"),
    ParamField("first", "any", "the first point where each set is non-zero (K)"),
    ParamField("last", "any", "and the last (K)"))
ISMC = ParamLayout(
    "ismc",
    ParamField("adaptive", 1, "0: ISMC (fixed gains, sat switching); 1: AFISMC (tuners)"),
    ParamField("Ts", 1, "sample period T_s [s]"),
    ParamField("Phi", 1, "boundary layer Φ of sat(s/Φ) [rad/s]"),
    ParamField("kp_offset", 1, "K_p = kp_offset + kp_scale y_Kp (AFISMC) [1/s]"),
    ParamField("kp_scale", 1, "[1/s]"),
    ParamField("ki_offset", 1, "K_i = ki_offset + ki_scale y_Ki (AFISMC) [1/s²]"),
    ParamField("ki_scale", 1, "[1/s²]"),
    ParamField("model", "any", "the nominal model's packed vector (its inverse dynamics)"),
    ParamField("kp", "joint", "fixed K_p (ISMC) [1/s]"),
    ParamField("ki", "joint", "fixed K_i (ISMC) [1/s²]"),
    ParamField("ks", "joint", "K_s (ISMC), or K̄_s / y_max (AFISMC) [N·m]"),
    ParamField("kp_tuner", "any", "the K_p tuner (AFISMC only)", MAMDANI),
    ParamField("ki_tuner", "any", "the K_i tuner", MAMDANI),
    ParamField("ks_tuner", "any", "the K_s tuner", MAMDANI),
    ParamField("work_at", 1, "where the nominal model's scratch starts in the law's work"))
PLANAR_CIRCLE = ParamLayout(
    "planar_circle",
    ParamField("centre", 2, "the circle's centre (c_x, c_y) [m]"),
    ParamField("radius", 1, "r [m]"),
    ParamField("omega", 1, "ω [rad/s]"),
    ParamField("phi", 1, "the tool's orientation φ0 held [rad]"),
    ParamField("elbow", 1, "the inverse kinematics' branch: +1 or -1"),
    ParamField("L", 3, "the link lengths L1, L2, L3 [m]"))
MAMDANI_AT, ISMC_AT, _CIRCLE = MAMDANI.at, ISMC.at, PLANAR_CIRCLE.offsets


@njit(cache=True)
def solve3(A, b, out):
    """out = A⁻¹ b for a regular 3×3 A (Gaussian elimination with partial pivoting)."""
    M = np.empty((3, 4))
    for i in range(3):
        for j in range(3):
            M[i, j] = A[i, j]
        M[i, 3] = b[i]
    for col in range(3):
        piv = col
        for r in range(col + 1, 3):
            if abs(M[r, col]) > abs(M[piv, col]):
                piv = r
        if piv != col:
            for j in range(4):
                M[col, j], M[piv, j] = M[piv, j], M[col, j]
        for r in range(col + 1, 3):
            f = M[r, col] / M[col, col]
            for j in range(col, 4):
                M[r, j] -= f * M[col, j]
    for i in range(2, -1, -1):
        acc = M[i, 3]
        for j in range(i + 1, 3):
            acc -= M[i, j] * out[j]
        out[i] = acc / M[i, i]


@njit(cache=True)
def inverse_kinematics(L, X, Y, phi, elbow, th):
    """θ reaching (X, Y, φ) on the elbow branch (+1: θ2 in [0, π]), geometric method."""
    L1, L2, L3 = L[0], L[1], L[2]
    xw, yw = X - L3 * math.cos(phi), Y - L3 * math.sin(phi)
    c2 = (xw * xw + yw * yw - L1 * L1 - L2 * L2) / (2.0 * L1 * L2)
    t2 = math.atan2(elbow * math.sqrt(1.0 - c2 * c2), c2)
    t1 = math.atan2(yw, xw) - math.atan2(L2 * math.sin(t2), L1 + L2 * math.cos(t2))
    th[0], th[1], th[2] = t1, t2, phi - t1 - t2


@njit(cache=True)
def jacobian(L, th, J):
    """J(θ) = ∂(X, Y, φ)/∂θ (eqs. 3.13-3.15)."""
    a1, a12, a123 = th[0], th[0] + th[1], th[0] + th[1] + th[2]
    s3, c3 = L[2] * math.sin(a123), L[2] * math.cos(a123)
    s2, c2 = L[1] * math.sin(a12) + s3, L[1] * math.cos(a12) + c3
    s1, c1 = L[0] * math.sin(a1) + s2, L[0] * math.cos(a1) + c2
    J[0, 0], J[0, 1], J[0, 2] = -s1, -s2, -s3
    J[1, 0], J[1, 1], J[1, 2] = c1, c2, c3
    J[2, 0], J[2, 1], J[2, 2] = 1.0, 1.0, 1.0


@njit(cache=True)
def jacobian_dot_times(L, th, dth, v):
    """J̇(θ, θ̇) θ̇ (the task acceleration's velocity term), as (x, y, φ) components."""
    a0, w0 = th[0], dth[0]
    a1, w1 = a0 + th[1], w0 + dth[1]
    a2, w2 = a1 + th[2], w1 + dth[2]
    cx0, cx1, cx2 = L[0] * math.cos(a0) * w0, L[1] * math.cos(a1) * w1, L[2] * math.cos(a2) * w2
    sx0, sx1, sx2 = L[0] * math.sin(a0) * w0, L[1] * math.sin(a1) * w1, L[2] * math.sin(a2) * w2
    rx2, ry2 = -cx2, -sx2
    rx1, ry1 = -(cx2 + cx1), -(sx2 + sx1)
    rx0, ry0 = -((cx2 + cx1) + cx0), -((sx2 + sx1) + sx0)
    v[0] = rx0 * dth[0] + rx1 * dth[1] + rx2 * dth[2]
    v[1] = ry0 * dth[0] + ry1 * dth[1] + ry2 * dth[2]
    v[2] = 0.0


@njit(cache=True)
def circle_sample(t, p, qd, dqd, ddqd):
    """θ_d = IK(x_d), θ̇_d = J⁻¹ ẋ_d, θ̈_d = J⁻¹ (ẍ_d - J̇ θ̇_d) on the circle
    x_d = (cx + r cos ωt, cy + r sin ωt, φ0); p: :data:`PLANAR_CIRCLE`."""
    O = _CIRCLE
    cx, cy, r, w = p[O.centre], p[O.centre + 1], p[O.radius], p[O.omega]
    phi, elbow = p[O.phi], p[O.elbow]
    L = p[O.L:O.L + 3]
    c, s = math.cos(w * t), math.sin(w * t)
    inverse_kinematics(L, cx + r * c, cy + r * s, phi, elbow, qd)
    J = np.empty((3, 3))
    jacobian(L, qd, J)
    dx = np.empty(3)
    dx[0], dx[1], dx[2] = -r * w * s, r * w * c, 0.0
    solve3(J, dx, dqd)
    jacobian_dot_times(L, qd, dqd, dx)
    ddx = np.empty(3)
    ddx[0] = -r * w * w * c - dx[0]
    ddx[1] = -r * w * w * s - dx[1]
    ddx[2] = 0.0 - dx[2]
    solve3(J, ddx, ddqd)


@njit(cache=True)
def triangles(x, p, co, M, hw, mu, mo):
    """Memberships of x, clipped to [c_0, c_M-1], in the M triangles at c = p[co:co + M] with
    feet hw away, into mu[mo:mo + M]."""
    xc = min(max(x, p[co]), p[co + M - 1])
    for m in range(M):
        mu[mo + m] = max(0.0, 1.0 - abs(xc - p[co + m]) / hw)


@njit(cache=True)
def mamdani(x1, x2, p, work, wo):
    """One channel of a Mamdani system: rule strengths min(μ1, μ2) (one input: μ1), grouped by
    output set (max), min implication, max aggregation over the sampled universe y, centroid.
    p: :data:`MAMDANI` (M1, M2 input sets, M2 = 0 with one input; K output sets sampled at P
    points); work[wo:]: at least M1 + M2 + 2K + P entries. Skipping what is zero is exact
    (every term of the max is ≥ 0, and a zero adds nothing to the centroid's sums): the sets
    that do not fire, and the points outside the supports of those that do."""
    F = MAMDANI_AT
    M1, M2, K, P = size(p, F.c1), size(p, F.c2), size(p, F.first), size(p, F.y)
    c1, c2, ro, yo = int(p[F.c1]), int(p[F.c2]), int(p[F.rules]), int(p[F.y])
    so, fo, la = int(p[F.sets]), int(p[F.first]), int(p[F.last])
    mu1, mu2 = wo, wo + M1
    strength, used = wo + M1 + M2, wo + M1 + M2 + K
    triangles(x1, p, c1, M1, scalar(p, F.hw1), work, mu1)
    if M2:
        triangles(x2, p, c2, M2, scalar(p, F.hw2), work, mu2)
    for k in range(K):
        work[strength + k] = 0.0
        work[used + k] = 0.0
    for i in range(M1):
        for j in range(max(M2, 1)):
            w = min(work[mu1 + i], work[mu2 + j]) if M2 else work[mu1 + i]
            k = int(p[ro + i * max(M2, 1) + j])
            if work[used + k] == 0.0 or w > work[strength + k]:
                work[strength + k] = w
            work[used + k] = 1.0
    qa, qb = P, -1                  # the points where a fired set is non-zero
    for k in range(K):
        if work[used + k] != 0.0 and work[strength + k] > 0.0:
            qa = min(qa, int(p[fo + k]))
            qb = max(qb, int(p[la + k]))
    agg = strength + 2 * K - qa     # aggregated membership at point q: work[agg + q]
    for q in range(qa, qb + 1):
        work[agg + q] = 0.0
    for k in range(K):              # max over the fired sets of min(strength, μ_k(y))
        sk = work[strength + k]
        if work[used + k] != 0.0 and sk > 0.0:
            row = so + k * P
            for q in range(int(p[fo + k]), int(p[la + k]) + 1):
                work[agg + q] = max(work[agg + q], min(sk, p[row + q]))
    num = 0.0
    den = 0.0
    for q in range(qa, qb + 1):
        a = work[agg + q]
        num += a * p[yo + q]
        den += a
    return num / den


#: the nominal model's τ = M(q) a + C(q, q̇) q̇ + g(q) (the planar arm's of seed 001, a URDF
#: arm's: ``Model.inverse_dynamics_kernel``), bound per model (:mod:`robotctl_ros.kernels.bind`)
inverse_dynamics = slot("inverse_dynamics", "(mp, q, dq, a, w, tau)")


@template()
def ismc_step(t, z, q, dq, effort, wrench, qd, dqd, ddqd, p, work, z_next, u, signals):
    """τ = M0(θ)(θ̈_d - K_p ė - K_i e) + C0 θ̇ + G0 + τ_1 on
    s = ė + z, ż = K_p ė + K_i e, z(0) = -ė(0) (seed 001, 3.46-3.60). ISMC: fixed K_p,
    K_i, τ_1 = -K_s sat(s/Φ); AFISMC: K_p, K_i from Mamdani tuners on (ė, e) and
    τ_1 = -(K̄_s / y_max) y_Ks(s).

    z = [z (n), started]; p: :data:`ISMC`; signals s, K_p, K_i, τ_eq, τ_1."""
    F = ISMC_AT
    n = q.size
    adaptive = scalar(p, F.adaptive) != 0.0
    ts, phi = scalar(p, F.Ts), scalar(p, F.Phi)
    kp_off, kp_scale = scalar(p, F.kp_offset), scalar(p, F.kp_scale)
    ki_off, ki_scale = scalar(p, F.ki_offset), scalar(p, F.ki_scale)
    mp = field(p, F.model)
    kp0, ki0, ks = field(p, F.kp), field(p, F.ki), field(p, F.ks)
    tkp, tki, tks = field(p, F.kp_tuner), field(p, F.ki_tuner), field(p, F.ks_tuner)
    s, kp, ki = signals[:n], signals[n:2 * n], signals[2 * n:3 * n]
    tau_eq, tau_1 = signals[3 * n:4 * n], signals[4 * n:5 * n]
    e, de, acc = work[:n], work[n:2 * n], work[2 * n:3 * n]
    started = z[n] != 0.0
    for i in range(n):
        e[i] = q[i] - qd[i]
        de[i] = dq[i] - dqd[i]
        zi = z[i] if started else -de[i]
        s[i] = de[i] + zi
        if adaptive:
            kp[i] = kp_off + kp_scale * mamdani(de[i], e[i], tkp, work, 3 * n)
            ki[i] = ki_off + ki_scale * mamdani(de[i], e[i], tki, work, 3 * n)
        else:
            kp[i], ki[i] = kp0[i], ki0[i]
        acc[i] = ddqd[i] - kp[i] * de[i] - ki[i] * e[i]
        z_next[i] = zi + ts * (kp[i] * de[i] + ki[i] * e[i])
    z_next[n] = 1.0
    inverse_dynamics(mp, q, dq, acc, work[int(scalar(p, F.work_at)):], tau_eq)
    for i in range(n):
        if adaptive:
            tau_1[i] = -ks[i] * mamdani(s[i], 0.0, tks, work, 3 * n)
        else:
            tau_1[i] = -ks[i] * min(max(s[i] / phi, -1.0), 1.0)
        u[i] = tau_eq[i] + tau_1[i]
    return 0



@njit(cache=True)
def mamdani_many(x1, x2, p, work, out):
    """:func:`mamdani` on every channel of x1 (and x2)."""
    for i in range(x1.size):
        out[i] = mamdani(x1[i], x2[i], p, work, 0)
