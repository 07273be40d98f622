"""The two-link flexible arm (seed 000 b): mass-point kinematics, M(φ) and C(φ, φ̇), the plant
with its external force, and the impedance laws (equations in
``robotctl_ros.models.two_link_flexible``, ``plant_sim.plants.two_link_flexible`` and
``robotctl_ros.control.flexible_impedance``).

Coordinates φ = [θ1, θ2, δ11..δ1m, δ21..δ2m], N = 2 + 2m. The arm is K = K1 + K2 mass points
(link-1 quadrature nodes and the elbow, link-2 nodes and the payload, in that order); the
kinematics write, per point k, its position p_k (2), J_k = ∂p_k/∂φ and J̇_k (2 × N each,
row-major) into the scratch ``w`` from 0.

Packed model ``mp`` (``TwoLinkFlexibleModel.pack``): :data:`TWO_LINK_MODEL` (read through
:func:`layout`); the plant's ``p``: :data:`TWO_LINK_PLANT`.
"""
from __future__ import annotations

import math

from numba import njit

from robotctl_ros.kernels.layout import ParamField, ParamLayout, field, scalar, size
from robotctl_ros.kernels.linalg import cholesky_solve
from robotctl_ros.kernels.rigid import joint_sensors

TASK = 2
TWO_LINK_MODEL = ParamLayout(
    "two_link_flexible_model",
    ParamField("x1", "any", "link 1's mass points along it (K1) [m]"),
    ParamField("x2", "any", "link 2's (K2) [m]"),
    ParamField("phi1", "any", "link 1's m mode shapes at its points (m × K1)"),
    ParamField("phi2", "any", "link 2's (m × K2)"),
    ParamField("masses", "any", "the point masses (K = K1 + K2) [kg]"),
    ParamField("a2", "any", "a2 = ∂α2/∂φ (N = 2 + 2m)"),
    ParamField("M_rot", "any", "the rotors' inertia matrix (N × N) [kg·m²]"),
    ParamField("D", "any", "the diagonal of the damping D (N)"),
    ParamField("K", "any", "the diagonal of the stiffness K (N)"),
    ParamField("phi1_l1", "any", "link 1's mode shapes at its tip φ1(l1) (m)"),
    ParamField("phi2_l2", "any", "link 2's φ2(l2) (m)"))
TWO_LINK_PLANT = ParamLayout(
    "two_link_flexible_plant",
    ParamField("model", "any", "the true arm", TWO_LINK_MODEL),
    ParamField("F", TASK, "the external force on the end effector [N]"),
    ParamField("on_s", 1, "applied from [s]"),
    ParamField("off_s", 1, "until [s]"),
    ParamField("ramp_s", 1, "its edges ramped over [s]"))
_MODEL, _PLANT = TWO_LINK_MODEL.at, TWO_LINK_PLANT.at


@njit(cache=True)
def layout(mp):
    """(m, K1, K2, N, K, offsets of x1, x2, φ1, φ2, masses, a2, M_rot, D, K, φ1(l1), φ2(l2),
    size of mp) of the packed model mp (:data:`TWO_LINK_MODEL`)."""
    F = _MODEL
    m, K1, K2 = size(mp, F.phi1_l1), size(mp, F.x1), size(mp, F.x2)
    return (m, K1, K2, 2 + 2 * m, K1 + K2, int(mp[F.x1]), int(mp[F.x2]), int(mp[F.phi1]),
            int(mp[F.phi2]), int(mp[F.masses]), int(mp[F.a2]), int(mp[F.M_rot]), int(mp[F.D]),
            int(mp[F.K]), int(mp[F.phi1_l1]), int(mp[F.phi2_l2]), mp.size)


@njit(cache=True)
def scratch_size(m, K):
    """Entries of ``w`` the kinematics and the dynamics use: points, J, J̇, M, C v."""
    N = 2 + 2 * m
    return 2 * K + 4 * K * N + N * N + N


@njit(cache=True)
def kinematics(mp, phi, po, dphi, dpo, w):
    """p_k, J_k, J̇_k of every mass point at (φ, φ̇) (from offsets po, dpo) into w."""
    m, K1, K2, N, K, ox1, ox2, of1, of2, _, oa2, _, _, _, _, _, _ = layout(mp)
    oJ, oJd = 2 * K, 2 * K + 2 * K * N
    for i in range(4 * K * N):
        w[oJ + i] = 0.0
    th, dth = phi[po], dphi[dpo]
    c, s = math.cos(th), math.sin(th)
    for k in range(K1):
        wk = 0.0
        dwk = 0.0
        for j in range(m):
            wk += mp[of1 + K1 * j + k] * phi[po + 2 + j]
            dwk += mp[of1 + K1 * j + k] * dphi[dpo + 2 + j]
        x = mp[ox1 + k]
        px, py = x * c - wk * s, x * s + wk * c
        w[2 * k], w[2 * k + 1] = px, py
        J, Jd = oJ + 2 * N * k, oJd + 2 * N * k
        w[J], w[J + N] = -py, px                              # θ1 column: S p
        pdx, pdy = -py * dth - dwk * s, px * dth + dwk * c    # ṗ = S p θ̇1 + ẇ n
        w[Jd], w[Jd + N] = -pdy, pdx                          # S ṗ
        for j in range(m):                                    # δ1j columns: n φ, -θ̇1 t φ
            f = mp[of1 + K1 * j + k]
            w[J + 2 + j], w[J + N + 2 + j] = -s * f, c * f
            w[Jd + 2 + j], w[Jd + N + 2 + j] = -dth * c * f, -dth * s * f
    al, dal = 0.0, 0.0                                        # α2 = a2ᵀφ and its rate
    for i in range(N):
        al += mp[oa2 + i] * phi[po + i]
        dal += mp[oa2 + i] * dphi[dpo + i]
    c2, s2 = math.cos(al), math.sin(al)
    e = K1 - 1                                                # the elbow
    Je, Jde = oJ + 2 * N * e, oJd + 2 * N * e
    for k in range(K2):
        g = K1 + k
        wk = 0.0
        dwk = 0.0
        for j in range(m):
            wk += mp[of2 + K2 * j + k] * phi[po + 2 + m + j]
            dwk += mp[of2 + K2 * j + k] * dphi[dpo + 2 + m + j]
        x = mp[ox2 + k]
        qx, qy = x * c2 - wk * s2, x * s2 + wk * c2           # q = R(α2) [x, w2]
        w[2 * g], w[2 * g + 1] = w[2 * e] + qx, w[2 * e + 1] + qy
        qdx, qdy = -qy * dal - dwk * s2, qx * dal + dwk * c2
        J, Jd = oJ + 2 * N * g, oJd + 2 * N * g
        for i in range(N):                                    # the elbow's, plus S q a2ᵀ
            a = mp[oa2 + i]
            w[J + i] = w[Je + i] - qy * a
            w[J + N + i] = w[Je + N + i] + qx * a
            w[Jd + i] = w[Jde + i] - qdy * a
            w[Jd + N + i] = w[Jde + N + i] + qdx * a
        for j in range(m):                                    # δ2j columns: n2 φ, -α̇2 t2 φ
            f = mp[of2 + K2 * j + k]
            col = 2 + m + j
            w[J + col] += -s2 * f
            w[J + N + col] += c2 * f
            w[Jd + col] += -dal * c2 * f
            w[Jd + N + col] += -dal * s2 * f


@njit(cache=True)
def mass_matrix(mp, w):
    """M = Σ m_k J_kᵀ J_k + M_rot (row-major N × N) into w after the kinematics."""
    m, K1, K2, N, K, _, _, _, _, oms, _, omr, _, _, _, _, _ = layout(mp)
    oJ = 2 * K
    oM = oJ + 4 * K * N
    for i in range(N):
        for j in range(i, N):
            s = mp[omr + N * i + j]
            for k in range(K):
                J = oJ + 2 * N * k
                s += mp[oms + k] * (w[J + i] * w[J + j] + w[J + N + i] * w[J + N + j])
            w[oM + N * i + j] = s
            w[oM + N * j + i] = s


@njit(cache=True)
def coriolis_times(mp, w, v, vo, out, oo):
    """C v = Σ m_k J_kᵀ (J̇_k v) into out[oo:oo + N], for v at v[vo:], after the kinematics
    (C = Σ m_k J_kᵀ J̇_k: the Lagrangian of the mass points, Ṁ - 2C skew-symmetric)."""
    m, K1, K2, N, K, _, _, _, _, oms, _, _, _, _, _, _, _ = layout(mp)
    oJ, oJd = 2 * K, 2 * K + 2 * K * N
    for i in range(N):
        out[oo + i] = 0.0
    for k in range(K):
        J, Jd = oJ + 2 * N * k, oJd + 2 * N * k
        a0 = 0.0
        a1 = 0.0
        for j in range(N):
            a0 += w[Jd + j] * v[vo + j]
            a1 += w[Jd + N + j] * v[vo + j]
        a0 *= mp[oms + k]
        a1 *= mp[oms + k]
        for i in range(N):
            out[oo + i] += w[J + i] * a0 + w[J + N + i] * a1


@njit(cache=True)
def forward_dynamics(mp, phi, po, dphi, dpo, tau, fx, fy, w, out, oo):
    """φ̈ of eq. (6) into out[oo:oo + N]: M φ̈ = [τ; 0] + J_tipᵀ F - (C + D) φ̇ - K φ, for the
    joint torques τ (2) [N·m] and the force F = (fx, fy) [N] on the end effector."""
    m, K1, K2, N, K, _, _, _, _, _, _, _, odd, okk, _, _, _ = layout(mp)
    kinematics(mp, phi, po, dphi, dpo, w)
    mass_matrix(mp, w)
    oJ = 2 * K
    T = oJ + 2 * N * (K - 1)
    oM = 2 * K + 4 * K * N
    oC = oM + N * N
    coriolis_times(mp, w, dphi, dpo, w, oC)
    for i in range(N):
        cd = w[oC + i] + mp[odd + i] * dphi[dpo + i]
        r = (w[T + i] * fx + w[T + N + i] * fy) - cd - mp[okk + i] * phi[po + i]
        if i < TASK:
            r += tau[i]
        out[oo + i] = r
    cholesky_solve(w, oM, out, oo, N)


# -- the plant: p = TWO_LINK_PLANT ------------------------------------------------------------

@njit(cache=True)
def external_force(p, t):
    """(F_x, F_y)(t) [N]: F while on_s <= t < off_s, its edges ramped by a half cosine."""
    F = _PLANT
    on, off, ramp = scalar(p, F.on_s), scalar(p, F.off_s), scalar(p, F.ramp_s)
    if not on <= t < off:
        return 0.0, 0.0
    o = int(p[F.F])
    edge = min(t - on, off - t)
    if ramp > 0 and edge < ramp:
        g = 1.0 - math.cos(math.pi * edge / ramp)
        return p[o] * 0.5 * g, p[o + 1] * 0.5 * g
    return p[o], p[o + 1]


@njit(cache=True)
def plant_derivative(t, x, u, p, w, out):
    """ẋ = [φ̇, φ̈] of eq. (6) with F(t); only u[:2] (the joint torques) act."""
    N = x.size // 2
    fx, fy = external_force(p, t)
    for i in range(N):
        out[i] = x[N + i]
    forward_dynamics(field(p, _PLANT.model), x, 0, x, N, u, fx, fy, w, out, N)


@njit(cache=True)
def plant_sensors(t, x, u_applied, p, w, q, dq, effort, wrench):
    """joint_states: φ, φ̇, the applied torques; wrench: -F(t) (what the arm exerts)."""
    joint_sensors(t, x, u_applied, p, w, q, dq, effort, wrench)
    fx, fy = external_force(p, t)
    wrench[0], wrench[1] = -fx, -fy


@njit(cache=True)
def plant_outputs(t, x, p, w, out):
    """[w1(l1), w2(l2)] [m], the tip deflections, and F(t) [N]."""
    mp = field(p, _PLANT.model)
    m, _, _, _, _, _, _, _, _, _, _, _, _, _, ot1, ot2, _ = layout(mp)
    w1 = 0.0
    w2 = 0.0
    for j in range(m):
        w1 += mp[ot1 + j] * x[2 + j]
        w2 += mp[ot2 + j] * x[2 + m + j]
    out[0], out[1] = w1, w2
    out[2], out[3] = external_force(p, t)


@njit(cache=True)
def plant_truth(x, p, w, pos, vel):
    """The end effector (the payload point): x_ee [m] and ẋ_ee = J φ̇."""
    N = x.size // 2
    mp = field(p, _PLANT.model)
    kinematics(mp, x, 0, x, N, w)
    K = layout(mp)[4]
    T = 2 * K + 2 * N * (K - 1)
    pos[0], pos[1] = w[2 * (K - 1)], w[2 * (K - 1) + 1]
    for a in range(TASK):
        s = 0.0
        for i in range(N):
            s += w[T + N * a + i] * x[N + i]
        vel[a] = s
