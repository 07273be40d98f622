"""The impedance laws of the two-link flexible arm (seed 000 b, eq. 7-35), one sample each: the
flexible law and its rigid-model baseline (equations in
``robotctl_ros.control.flexible_impedance``; law kernel signature as in
:mod:`robotctl_ros.kernels.sliding`). ``p``: :data:`FLEXIBLE_IMPEDANCE`, the nominal model
(:mod:`robotctl_ros.kernels.two_link`) its field ``model``.

Status 1: |det J_θ| < det_min (not compensable, eq. 22); 2: a non-finite torque.
"""
from __future__ import annotations

import math

from numba import njit

from robotctl_ros.kernels.layout import ParamField, ParamLayout, field
from robotctl_ros.kernels.two_link import (
    TASK,
    TWO_LINK_MODEL,
    coriolis_times,
    kinematics,
    layout,
    mass_matrix,
    scratch_size,
)

FLEXIBLE_IMPEDANCE = ParamLayout(
    "flexible_impedance",
    ParamField("flexible", 1, "1: the flexible law; 0: its rigid-model baseline"),
    ParamField("tau2", 1, "τ2: 0 none, 1 scalar (33), 2 lqr"),
    ParamField("det_min", 1, "|det J_θ| below which the law is not compensable (22)"),
    ParamField("tau_max", 1, "torque saturation τ_max [N·m]"),
    ParamField("epsilon", 1, "ε of the scalar τ2 (33)"),
    ParamField("Lambda1", TASK, "Λ1 of r1 = ẋ_d - Λ1 x̃ [1/s]"),
    ParamField("kp", TASK, "K_p of τ1 (32)"),
    ParamField("M_d_inv", 4, "M_d⁻¹ of the impedance trajectory (2 × 2, row-major) [1/kg]"),
    ParamField("D_d", 4, "D_d (2 × 2) [N·s/m]"),
    ParamField("K_d", 4, "K_d (2 × 2) [N/m]"),
    ParamField("Phi", 16, "Φ of [ε, ε̇]_{k+1} = Φ [ε, ε̇]_k + Γ F (4 × 4)"),
    ParamField("Gamma", 8, "Γ (4 × 2)"),
    ParamField("K_d_inv", 4, "K_d⁻¹ (2 × 2) [m/N]"),
    ParamField("model", "any", "the nominal two-link flexible arm (m modes per link)",
               TWO_LINK_MODEL),
    ParamField("Lambda2", "any", "Λ2 of the link rows (2m) [1/s]"),
    ParamField("K_v", "any", "K_v of the scalar τ2 (2m)"),
    ParamField("K_ee_inv", "any", "K_ee⁻¹ (2m × 2m)"),
    ParamField("G", "any", "the lqr τ2's gain G (2 × (2N + 4))"))
# (the fixed-size fields come first: their offsets are constants, read without the header)
FLEXIBLE_IMPEDANCE_AT, _LEAD = FLEXIBLE_IMPEDANCE.at, FLEXIBLE_IMPEDANCE.lead


@njit(cache=True)
def work_size(m, K):
    """Scratch of the law: the model's, then the vectors of :func:`_vectors` and δ (2N + 4)."""
    N = 2 + 2 * m
    return scratch_size(m, K) + 9 * N + 12


@njit(cache=True)
def _mv2(p, o, a0, a1):
    """A [a0, a1] for the row-major 2×2 A at p[o:]."""
    return p[o] * a0 + p[o + 1] * a1, p[o + 2] * a0 + p[o + 3] * a1


@njit(cache=True)
def tracking(p, phi, dphi, xd0, xd1, dxd0, dxd1, ddxd0, ddxd1, fx, fy, w):
    """τ1 of eq. (32) for the impedance trajectory x_d, ẋ_d, ẍ_d and the force F on the arm,
    with the quantities τ2 and the signals need in w (:func:`_vectors`); (status, det J_θ)."""
    F = FLEXIBLE_IMPEDANCE_AT
    mp = field(p, F.model)
    m_, K1, K2, N, K, _, _, _, _, _, _, _, odd, okk, _, _, _ = layout(mp)
    e = N - TASK
    kee, l2 = int(p[F.K_ee_inv]), int(p[F.Lambda2])
    B, PH, DPH, DR, DDR, H, Y, W1, W2, ET, XT, TAU = _vectors(mp)
    flexible = p[_LEAD.flexible] != 0.0
    for i in range(N):
        rigid_mode = i >= TASK and not flexible      # the rigid model: e ≡ 0, ė ≡ 0
        w[PH + i] = 0.0 if rigid_mode else phi[i]
        w[DPH + i] = 0.0 if rigid_mode else dphi[i]
    kinematics(mp, w, PH, w, DPH, w)
    mass_matrix(mp, w)
    oJ = 2 * K
    T = oJ + 2 * N * (K - 1)                 # the tip's J (2 × N)
    Td = T + 2 * K * N                       # and J̇
    oM = 2 * K + 4 * K * N
    oC = oM + N * N
    j00, j01, j10, j11 = w[T], w[T + 1], w[T + N], w[T + N + 1]
    det = j00 * j11 - j01 * j10
    if abs(det) < p[_LEAD.det_min]:
        return 1, det
    i00, i01, i10, i11 = j11 / det, -j01 / det, -j10 / det, j00 / det    # J_θ⁻¹
    xt0 = w[2 * (K - 1)] - xd0
    xt1 = w[2 * (K - 1) + 1] - xd1
    v0 = 0.0
    v1 = 0.0
    for i in range(N):
        v0 += w[T + i] * w[DPH + i]
        v1 += w[T + N + i] * w[DPH + i]
    dxt0, dxt1 = v0 - dxd0, v1 - dxd1
    l0, l1 = p[_LEAD.Lambda1], p[_LEAD.Lambda1 + 1]
    r10, r11 = dxd0 - l0 * xt0, dxd1 - l1 * xt1
    dr10, dr11 = ddxd0 - l0 * dxt0, ddxd1 - l1 * dxt1
    w[W1], w[W1 + 1] = dxt0 + l0 * xt0, dxt1 + l1 * xt1
    w[XT], w[XT + 1], w[XT + 2], w[XT + 3] = xt0, xt1, dxt0, dxt1
    # the link rows: e_t = e - K_ee⁻¹ J_eᵀ F, r2 = -Λ2 e_t, ṙ2 = -Λ2 ė, w2 = ė + Λ2 e_t
    for a in range(e):
        if flexible:
            s = 0.0
            for b in range(e):
                s += p[kee + e * a + b] * (w[T + TASK + b] * fx + w[T + N + TASK + b] * fy)
            et = w[PH + TASK + a] - s
            la = p[l2 + a]
            w[ET + a] = et
            w[DR + TASK + a] = -la * et
            w[DDR + TASK + a] = -la * w[DPH + TASK + a]
            w[W2 + a] = w[DPH + TASK + a] + la * et
        else:
            w[ET + a] = w[DR + TASK + a] = w[DDR + TASK + a] = w[W2 + a] = 0.0
    # φ̇_r = T⁻¹ r, φ̈_r = T⁻¹ (ṙ - Ṫ φ̇_r): the joint rows through J_θ⁻¹
    a0, a1 = r10, r11
    for b in range(e):
        a0 -= w[T + TASK + b] * w[DR + TASK + b]
        a1 -= w[T + N + TASK + b] * w[DR + TASK + b]
    w[DR], w[DR + 1] = i00 * a0 + i01 * a1, i10 * a0 + i11 * a1
    a0, a1 = dr10, dr11
    for i in range(N):
        a0 -= w[Td + i] * w[DR + i]
        a1 -= w[Td + N + i] * w[DR + i]
    for b in range(e):
        a0 -= w[T + TASK + b] * w[DDR + TASK + b]
        a1 -= w[T + N + TASK + b] * w[DDR + TASK + b]
    w[DDR], w[DDR + 1] = i00 * a0 + i01 * a1, i10 * a0 + i11 * a1
    # H = M φ̈_r + (C + D) φ̇_r + K φ   (29)
    coriolis_times(mp, w, w, DR, w, oC)
    for i in range(N):
        s = 0.0
        for j in range(N):
            s += w[oM + N * i + j] * w[DDR + j]
        w[H + i] = s + (w[oC + i] + mp[odd + i] * w[DR + i]) + mp[okk + i] * w[PH + i]
    # y = J_θ⁻¹ (w1 - J_e w2), τ1 = H_θ - J_θᵀ F - K_p y   (32)
    a0, a1 = w[W1], w[W1 + 1]
    for b in range(e):
        a0 -= w[T + TASK + b] * w[W2 + b]
        a1 -= w[T + N + TASK + b] * w[W2 + b]
    y0, y1 = i00 * a0 + i01 * a1, i10 * a0 + i11 * a1
    w[Y], w[Y + 1] = y0, y1
    kp = _LEAD.kp
    w[TAU] = w[H] - (j00 * fx + j10 * fy) - p[kp] * y0
    w[TAU + 1] = w[H + 1] - (j01 * fx + j11 * fy) - p[kp + 1] * y1
    return 0, det


@njit(cache=True)
def _vectors(mp):
    """Offsets in the law's scratch of: base, φ and φ̇ seen by the model mp, φ̇_r, φ̈_r, H (N
    each), y (2), w1 (2), w2 (2m), e - e_d (2m), [x̃, ẋ̃] (4), τ1 (2)."""
    m, _, _, N, K, _, _, _, _, _, _, _, _, _, _, _, _ = layout(mp)
    B = scratch_size(m, K)
    PH, DPH, DR, DDR, H = B, B + N, B + 2 * N, B + 3 * N, B + 4 * N
    Y = B + 5 * N
    W1 = Y + 2
    W2 = W1 + 2
    ET = W2 + N - 2
    XT = ET + N - 2
    TAU = XT + 4
    return B, PH, DPH, DR, DDR, H, Y, W1, W2, ET, XT, TAU


@njit(cache=True)
def impedance_step(t, z, q, dq, effort, wrench, qd, dqd, ddqd, p, work, z_next, u, signals):
    """τ = sat(τ1 + τ2, τ_max) on the impedance trajectory x_d = x_c + ε (eq. 7, 31-33).
    z = [ε, ε̇] (2 each); qd, q̇_d, q̈_d: the commanded motion x_c. Signals: x_d, ‖w1‖, ‖w2‖,
    V = ½ [y; w2]ᵀ M [y; w2], det J_θ, whether τ saturated."""
    F = FLEXIBLE_IMPEDANCE_AT
    mp = field(p, F.model)
    w = work
    fx, fy = -wrench[0], -wrench[1]                  # the force on the arm, eq. (4)-(6)
    e0, e1, de0, de1 = z[0], z[1], z[2], z[3]
    b0, b1 = _mv2(p, _LEAD.D_d, de0, de1)
    k0, k1 = _mv2(p, _LEAD.K_d, e0, e1)
    # ε̈ = M_d⁻¹ (F - D ε̇ - K ε)
    a0, a1 = _mv2(p, _LEAD.M_d_inv, fx - b0 - k0, fy - b1 - k1)
    xd0, xd1 = qd[0] + e0, qd[1] + e1
    st, det = tracking(p, q, dq, xd0, xd1, dqd[0] + de0, dqd[1] + de1, ddqd[0] + a0,
                       ddqd[1] + a1, fx, fy, w)
    if st != 0:
        return st
    B, PH, DPH, DR, DDR, H, Y, W1, W2, ET, XT, TAU = _vectors(mp)
    m_, K1, K2, N, K, _, _, _, _, _, _, _, _, _, _, _, _ = layout(mp)
    e = N - TASK
    T = 2 * K + 2 * N * (K - 1)
    oM = 2 * K + 4 * K * N
    y0, y1 = w[Y], w[Y + 1]
    t20 = t21 = 0.0
    mode = p[_LEAD.tau2]
    if mode == 1.0:        # τ2 = β y / (yᵀy + ε), β = w2ᵀ (H_e - J_eᵀ F - K_v w2)
        kv = int(p[F.K_v])
        beta = 0.0
        for a in range(e):
            je = w[T + TASK + a] * fx + w[T + N + TASK + a] * fy
            beta += w[W2 + a] * (w[H + TASK + a] - je - p[kv + a] * w[W2 + a])
        den = y0 * y0 + y1 * y1 + p[_LEAD.epsilon]
        t20, t21 = beta * y0 / den, beta * y1 / den
    elif mode == 2.0:      # τ2 = -G [δφ; δφ̇; ξ]
        dl = TAU + 2                                    # δ (2N + 4)
        for r in range(2):
            a0, a1 = w[XT + 2 * r], w[XT + 2 * r + 1]     # x̃ - J_e (e - e_d), ẋ̃ - J_e ė
            for b in range(e):
                v = w[ET + b] if r == 0 else w[DPH + TASK + b]
                a0 -= w[T + TASK + b] * v
                a1 -= w[T + N + TASK + b] * v
            o = dl + r * N
            j00, j01, j10, j11 = w[T], w[T + 1], w[T + N], w[T + N + 1]
            w[o], w[o + 1] = (j11 * a0 - j01 * a1) / det, (j00 * a1 - j10 * a0) / det
            for b in range(e):
                w[o + TASK + b] = w[ET + b] if r == 0 else w[DPH + TASK + b]
        c0, c1 = _mv2(p, _LEAD.K_d_inv, fx, fy)
        w[dl + 2 * N], w[dl + 2 * N + 1] = e0 - c0, e1 - c1
        w[dl + 2 * N + 2], w[dl + 2 * N + 3] = de0, de1
        cols = 2 * N + 4
        g = int(p[F.G])
        for c in range(cols):
            t20 -= p[g + c] * w[dl + c]
            t21 -= p[g + cols + c] * w[dl + c]
    tau0, tau1 = w[TAU] + t20, w[TAU + 1] + t21
    if not (math.isfinite(tau0) and math.isfinite(tau1)):
        return 2
    tm = p[_LEAD.tau_max]
    for i in range(N):
        u[i] = 0.0
    u[0], u[1] = min(max(tau0, -tm), tm), min(max(tau1, -tm), tm)
    n1 = math.sqrt(w[W1] * w[W1] + w[W1 + 1] * w[W1 + 1])
    s2 = 0.0
    for a in range(e):
        s2 += w[W2 + a] * w[W2 + a]
    V = 0.0                                              # ½ zᵀ M z, z = [y; w2]
    for i in range(N):
        zi = w[Y + i] if i < TASK else w[W2 + i - TASK]
        s = 0.0
        for j in range(N):
            zj = w[Y + j] if j < TASK else w[W2 + j - TASK]
            s += w[oM + N * i + j] * zj
        V += zi * s
    signals[0], signals[1], signals[2], signals[3] = xd0, xd1, n1, math.sqrt(s2)
    signals[4], signals[5] = 0.5 * V, det
    signals[6] = 1.0 if abs(tau0) > tm or abs(tau1) > tm else 0.0
    ph, gm = _LEAD.Phi, _LEAD.Gamma
    for r in range(4):                                   # [ε, ε̇] ← Φ [ε, ε̇] + Γ F
        z_next[r] = (p[ph + 4 * r] * e0 + p[ph + 4 * r + 1] * e1
                     + p[ph + 4 * r + 2] * de0 + p[ph + 4 * r + 3] * de1
                     + p[gm + 2 * r] * fx + p[gm + 2 * r + 1] * fy)
    return 0


@njit(cache=True)
def tracking_torque(p, phi, dphi, x_d, dx_d, ddx_d, F, work, out):
    """τ1 of eq. (32) into out (2) (what the lqr design linearises); the tracking status."""
    st, _ = tracking(p, phi, dphi, x_d[0], x_d[1], dx_d[0], dx_d[1], ddx_d[0], ddx_d[1],
                     F[0], F[1], work)
    TAU = _vectors(field(p, FLEXIBLE_IMPEDANCE_AT.model))[-1]
    out[0], out[1] = work[TAU], work[TAU + 1]
    return st
