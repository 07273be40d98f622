"""The task-space impedance laws of seed 003 with voltage commands, one sample each (equations in
``robotctl_ros.control.fs_impedance`` and ``.voltage_impedance``; law kernel signature as in
:mod:`robotctl_ros.kernels.sliding`). Both read the pose x(q) and J_a(q) of the nominal PUMA
kinematics (:mod:`robotctl_ros.kernels.puma`), packed at the start of ``p``.

Status 1: J_a(q) is singular (a kinematic singularity; the voltage law cannot invert it).
"""
from __future__ import annotations

import math

from numba import njit

from robotctl_ros.kernels.linalg import lu_solve
from robotctl_ros.kernels.puma import FRAMES, MODEL_SIZE, analytical_jacobian, frames, pose

AXES = 6
#: scratch of the kinematics: frames, x (6), J_a (36)
_X, _J = FRAMES, FRAMES + AXES
KINEMATICS_WORK = _J + AXES * AXES

_P = MODEL_SIZE
# fs_impedance p: model, Ts, k_p, k_d, harmonics N, ω_f, Γ, P12, P22, σ, M_r, B_r, K_r (6 each)
_FS_MR, _FS_BR, _FS_KR = _P + 9, _P + 15, _P + 21
# voltage_impedance p: model, Ts, B_r, K_r, R, L, K_b r⁻¹ (6 each)
_V_BR, _V_KR, _V_R, _V_L, _V_EMF = _P + 1, _P + 7, _P + 13, _P + 19, _P + 25


@njit(cache=True)
def _kinematics(p, q, work):
    """x(q) at work[_X:] and J_a(q) at work[_J:] of the model packed at the start of p."""
    frames(p, q, 0, work, 0)
    pose(work, 0, work, _X)
    analytical_jacobian(work, 0, work, _X, work, _J)


@njit(cache=True)
def fs_impedance_step(t, z, q, dq, effort, wrench, qd, dqd, ddqd, p, work, z_next, u,
                      signals):
    """Fourier-series robust impedance control (seed 003 eqs. 16, 17, 20, 31). z = [started,
    x_r (6), ẋ_r (6), Ŵ (6 × terms, row-major)]; x_r starts at x_d(0). work: kinematics, then
    ẋ (6), Z (terms), u (6). Signals: x_r, x - x_r, Ŵ, ||Ŵ||."""
    Ts, k_p, k_d, N, w_f, gamma = p[_P], p[_P + 1], p[_P + 2], int(p[_P + 3]), p[_P + 4], \
        p[_P + 5]
    P12, P22, sigma = p[_P + 6], p[_P + 7], p[_P + 8]
    T = 1 + 2 * N
    _kinematics(p, q, work)
    DX, Z, U = KINEMATICS_WORK, KINEMATICS_WORK + AXES, KINEMATICS_WORK + AXES + T
    for i in range(AXES):
        s = 0.0
        for c in range(AXES):
            s += work[_J + AXES * i + c] * dq[c]
        work[DX + i] = s
    work[Z] = 1.0
    for k in range(1, N + 1):                     # Z(t) = [1, cos kω t, sin kω t, ..]
        a = (k * w_f) * t
        work[Z + 2 * k - 1] = math.cos(a)
        work[Z + 2 * k] = math.sin(a)
    started = z[0] != 0.0
    W = 1 + 2 * AXES
    wn = 0.0
    for i in range(AXES):
        x_r = z[1 + i] if started else qd[i]
        dx_r = z[1 + AXES + i]
        x, dx = work[_X + i], work[DX + i]
        ddx_r = ddqd[i] + (-wrench[i] - p[_FS_BR + i] * (dx_r - dqd[i])
                           - p[_FS_KR + i] * (x_r - qd[i])) / p[_FS_MR + i]       # (17)
        wz = 0.0
        for k in range(T):
            wz += z[W + T * i + k] * work[Z + k]
        work[U + i] = ddx_r + k_d * (dx_r - dx) + k_p * (x_r - x) - wz             # (20)
        bph = P12 * (x - x_r) + P22 * (dx - dx_r)                                  # Bᵀ P h_i
        for k in range(T):                                                         # (31)
            Wik = z[W + T * i + k]
            wn += Wik * Wik
            signals[2 * AXES + T * i + k] = Wik
            z_next[W + T * i + k] = Wik + Ts * gamma * (bph * work[Z + k] - sigma * Wik)
        dx_r_next = dx_r + Ts * ddx_r
        z_next[1 + AXES + i] = dx_r_next
        z_next[1 + i] = x_r + Ts * dx_r_next
        signals[i] = x_r
        signals[AXES + i] = x - x_r
    signals[2 * AXES + AXES * T] = math.sqrt(wn)
    z_next[0] = 1.0
    for c in range(AXES):                                                          # (16)
        s = 0.0
        for i in range(AXES):
            s += work[_J + AXES * i + c] * work[U + i]
        u[c] = s
    return 0


@njit(cache=True)
def voltage_impedance_step(t, z, q, dq, effort, wrench, qd, dqd, ddqd, p, work, z_next, u,
                           signals):
    """The voltage-based impedance law of seed 003's reference [1] (seed eq. 9):
    v = R I_a + L İ_a + K_b r⁻¹ J_a⁻¹ [ẋ_d - B_r⁻¹ F_e + B_r⁻¹ K_r (x_d - x)], İ_a the backward
    difference of the measured currents (effort). z = [started, I_a of the sample before].
    work: kinematics, then the right-hand side (6). Signals: ||İ_a||. Status 1: J_a singular."""
    Ts = p[_P]
    _kinematics(p, q, work)
    B = KINEMATICS_WORK
    for i in range(AXES):
        work[B + i] = dqd[i] + (-wrench[i] + p[_V_KR + i] * (qd[i] - work[_X + i])) \
            / p[_V_BR + i]
    if not lu_solve(work, _J, work, B, AXES):
        return 1
    started = z[0] != 0.0
    n2 = 0.0
    for i in range(AXES):
        I = effort[i]
        dI = (I - (z[1 + i] if started else I)) / Ts
        n2 += dI * dI
        u[i] = p[_V_R + i] * I + p[_V_L + i] * dI + p[_V_EMF + i] * work[B + i]
        z_next[1 + i] = I
    z_next[0] = 1.0
    signals[0] = math.sqrt(n2)
    return 0
