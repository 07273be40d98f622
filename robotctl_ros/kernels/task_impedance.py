"""The task-space impedance laws of seed 003, one sample each (equations in
``robotctl_ros.control.fs_impedance`` and ``.voltage_impedance``; law kernel signature as in
:mod:`robotctl_ros.kernels.sliding`). The FS law is a template over the nominal model's task
kinematics (the PUMA's, a URDF arm's tool frame: :data:`FS_IMPEDANCE_STEP`); the voltage law
reads the nominal PUMA kinematics (:mod:`robotctl_ros.kernels.puma`), the field ``model`` of
its ``p``.

Status 1: J_a(q) is singular (a kinematic singularity; the voltage law cannot invert it).
"""
from __future__ import annotations

import math

from numba import njit

from robotctl_ros.kernels.bind import slot, template
from robotctl_ros.kernels.layout import ParamField, ParamLayout
from robotctl_ros.kernels.linalg import lu_solve
from robotctl_ros.kernels.puma import (
    FRAMES,
    MODEL_SIZE,
    PUMA_MODEL,
    analytical_jacobian,
    frames,
    pose,
)

AXES = 6
#: scratch of the kinematics: frames, x (6), J_a (36)
_X, _J = FRAMES, FRAMES + AXES
KINEMATICS_WORK = _J + AXES * AXES

_MODEL = ParamField("model", MODEL_SIZE, "the nominal PUMA 560", PUMA_MODEL)
_TS = ParamField("Ts", 1, "sample period T_s [s]")
FS_IMPEDANCE = ParamLayout(
    "fs_impedance", _TS,
    ParamField("kp", 1, "position gain k_p of the inner loop (20) [1/s²]"),
    ParamField("kd", 1, "velocity gain k_d (20) [1/s]"),
    ParamField("omega_f", 1, "the Fourier series' base frequency ω_f [rad/s]"),
    ParamField("Gamma", 1, "adaptation gain Γ (31)"),
    ParamField("P12", 1, "P₁₂ of the Lyapunov matrix P (31)"),
    ParamField("P22", 1, "P₂₂ of P (31)"),
    ParamField("sigma", 1, "σ-modification of the adaptation (31)"),
    ParamField("harmonics", 1, "harmonics N of the Fourier series Z(t) (1 + 2N terms)"),
    ParamField("M_d", AXES, "target inertia M_r (17) [kg, kg·m²]"),
    ParamField("D_d", AXES, "target damping B_r (17) [N·s/m, N·m·s/rad]"),
    ParamField("K_d", AXES, "target stiffness K_r (17) [N/m, N·m/rad]"),
    ParamField("effort", 1, "1: the effort form τ = J_aᵀ u + ĝ(q) - k_q q̇; 0: the "
                            "voltages v = J_aᵀ u (16)"),
    ParamField("k_q", 1, "the effort form's joint damping k_q [N·m·s/rad]"),
    ParamField("model", "any", "the nominal model's packed vector (its task kinematics)"))
VOLTAGE_IMPEDANCE = ParamLayout(
    "voltage_impedance", _MODEL, _TS,
    ParamField("D_d", AXES, "target damping B_r [N·s/m, N·m·s/rad]"),
    ParamField("K_d", AXES, "target stiffness K_r [N/m, N·m/rad]"),
    ParamField("R", AXES, "armature resistance R [Ω]"),
    ParamField("L", AXES, "armature inductance L [H]"),
    ParamField("emf", AXES, "back-EMF per joint rate K_b r⁻¹ [V·s/rad]"))
FS = FS_IMPEDANCE.base                  # (no per-joint fields: constant offsets)
_V = VOLTAGE_IMPEDANCE.offsets


def fs_work_size(n: int, terms: int, model_work: int) -> int:
    """The FS law's scratch for n joints: x (6), J_a (6n), ẋ (6), Z (terms), u (6), ĝ (n),
    zeros (n), the model's kernels' scratch."""
    return 3 * AXES + AXES * n + terms + 2 * n + model_work


@njit(cache=True)
def _kinematics(mp, q, work):
    """x(q) at work[_X:] and J_a(q) at work[_J:] of the PUMA model mp."""
    frames(mp, q, 0, work, 0)
    pose(work, 0, work, _X)
    analytical_jacobian(work, 0, work, _X, work, _J)


#: the nominal model's tool pose x = [p, φ] and J_a, and its inverse dynamics (bound per model,
#: :mod:`robotctl_ros.kernels.bind`)
kinematics = slot("kinematics", "(mp, q, w, x, x_at, ja, ja_at)")
inverse_dynamics = slot("inverse_dynamics", "(mp, q, dq, a, w, tau)")


@template()
def fs_impedance_step(t, z, q, dq, effort, wrench, qd, dqd, ddqd, p, work, z_next, u,
                      signals):
    """Fourier-series robust impedance control (seed 003 eqs. 16, 17, 20, 31) on any nominal
    model with task kinematics (``Model.task_kinematics_kernel``: the pose x = [p, φ] and J_a
    of its tool frame). z = [started, x_r (6), ẋ_r (6), Ŵ (6 × terms, row-major)]; x_r
    starts at x_d(0). work: x, J_a (6 × n), ẋ, Z (terms), u (6), ĝ (n), zeros (n), the
    model's scratch. Signals: x_r, x - x_r, Ŵ, ||Ŵ||. p: :data:`FS_IMPEDANCE`. Output:
    v = J_aᵀ u (16), or in the effort form τ = J_aᵀ u + ĝ(q) - k_q q̇."""
    O = FS
    n = q.size
    Ts, k_p, k_d, w_f, gamma = p[O.Ts], p[O.kp], p[O.kd], p[O.omega_f], p[O.Gamma]
    P12, P22, sigma = p[O.P12], p[O.P22], p[O.sigma]
    M_r, B_r, K_r = O.M_d, O.D_d, O.K_d
    N = int(p[O.harmonics])
    T = 1 + 2 * N
    _X, _J = 0, AXES
    DX = _J + AXES * n
    Z, U = DX + AXES, DX + AXES + T
    G = U + AXES
    mp = p[O.model:]
    kinematics(mp, q, work[G + 2 * n:], work, _X, work, _J)
    for i in range(AXES):
        s = 0.0
        for c in range(n):
            s += work[_J + n * i + c] * dq[c]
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
        ddx_r = ddqd[i] + (-wrench[i] - p[B_r + i] * (dx_r - dqd[i])
                           - p[K_r + i] * (x_r - qd[i])) / p[M_r + i]             # (17)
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
    for c in range(n):                                                             # (16)
        s = 0.0
        for i in range(AXES):
            s += work[_J + n * i + c] * work[U + i]
        u[c] = s
    if p[O.effort] != 0.0:                        # the effort form: + ĝ(q) - k_q q̇
        for c in range(n):
            work[G + n + c] = 0.0
        inverse_dynamics(mp, q, work[G + n:G + 2 * n], work[G + n:G + 2 * n],
                         work[G + 2 * n:], work[G:G + n])
        for c in range(n):
            u[c] = u[c] + work[G + c] - p[O.k_q] * dq[c]
    return 0



@njit(cache=True)
def voltage_impedance_step(t, z, q, dq, effort, wrench, qd, dqd, ddqd, p, work, z_next, u,
                           signals):
    """The voltage-based impedance law of seed 003's reference [1] (seed eq. 9):
    v = R I_a + L İ_a + K_b r⁻¹ J_a⁻¹ [ẋ_d - B_r⁻¹ F_e + B_r⁻¹ K_r (x_d - x)], İ_a the backward
    difference of the measured currents (effort). z = [started, I_a of the sample before].
    work: kinematics, then the right-hand side (6). Signals: ||İ_a||. Status 1: J_a singular.
    p: :data:`VOLTAGE_IMPEDANCE`."""
    O = _V
    Ts = p[O.Ts]
    B_r, K_r, R, L, emf = O.D_d, O.K_d, O.R, O.L, O.emf
    _kinematics(p[O.model:O.model + MODEL_SIZE], q, work)
    B = KINEMATICS_WORK
    for i in range(AXES):
        work[B + i] = dqd[i] + (-wrench[i] + p[K_r + i] * (qd[i] - work[_X + i])) \
            / p[B_r + i]
    if not lu_solve(work, _J, work, B, AXES):
        return 1
    started = z[0] != 0.0
    n2 = 0.0
    for i in range(AXES):
        I = effort[i]
        dI = (I - (z[1 + i] if started else I)) / Ts
        n2 += dI * dI
        u[i] = p[R + i] * I + p[L + i] * dI + p[emf + i] * work[B + i]
        z_next[1 + i] = I
    z_next[0] = 1.0
    signals[0] = math.sqrt(n2)
    return 0
