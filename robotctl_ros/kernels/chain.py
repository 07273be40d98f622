"""Rigid-body dynamics of any serial chain of revolute and prismatic joints (a URDF arm,
:mod:`robotctl_ros.models.urdf`), compiled.

Everything is computed in the chain's root frame with spatial vectors taken at its origin
(Featherstone's "spatial vectors at the origin"): no per-joint transforms of spatial
quantities, every body's inertia and every joint's motion subspace in one frame. Joint i moves
frame i (placement P_i in frame i-1, then the joint's motion about or along its unit axis a_i,
given in frame i); its motion subspace at the origin is S_i = [z_i; p_i × z_i] (revolute) or
[0; z_i] (prismatic), z_i = R_i a_i, and a spatial velocity is [ω; v_O].

- frames: R_i, p_i of every joint frame and of the tool frame (the tip link's);
- M(q): composite rigid bodies, M_ji = S_jᵀ I^c_i S_i (j <= i), plus the rotor armature;
- τ = M(q) q̈ + C(q, q̇) q̇ + g(q): recursive Newton-Euler (gravity as an upward base
  acceleration), the armature's torque included; at q̈ = 0 it is the bias C q̇ + g;
- q̈ = M⁻¹ (τ - C q̇ - g) by a Cholesky solve;
- the tool frame's Jacobian [v; ω] in root axes, and its pose.

Packed model ``mp``: :data:`CHAIN_MODEL` (``UrdfModel.pack``): the joint count, gravity in the
root frame, the tool frame in the last joint's frame, then :data:`LINK` entries per joint.
Scratch ``w``: :data:`PER_JOINT` entries per joint from 0 (:func:`work_size`), the mass matrix
(n²) after them; :data:`TOOL` frame entries follow the joints' frames.
"""
from __future__ import annotations

import math

from numba import njit

from robotctl_ros.kernels.layout import ParamField, ParamLayout
from robotctl_ros.kernels.linalg import cholesky_solve

CHAIN_MODEL = ParamLayout(
    "chain_model",
    ParamField("n", 1, "joints of the chain"),
    ParamField("gravity", 3, "gravity in the root frame [m/s²] (e.g. [0, 0, -9.81])"),
    ParamField("tool_R", 9, "the tool frame's rotation in the last joint's frame (row-major)"),
    ParamField("tool_p", 3, "its origin there [m]"),
    ParamField("friction_slope", 1, "v_s of the joints' smooth Coulomb sign tanh(q̇/v_s) "
                                    "[rad/s, m/s] (the inverse dynamics'; the plant's is "
                                    "its own)"),
    ParamField("links", "any", "per joint (LINK entries each): the joint's placement in the "
                               "frame before (R row-major, p [m]), its axis, its kind (0 "
                               "revolute, 1 prismatic, 2 revolute about +z), the moving "
                               "body's mass [kg], centre of mass [m] and inertia about "
                               "it (xx, xy, xz, yy, yz, zz) [kg·m²] in the joint's "
                               "frame, the rotor armature [kg·m², kg]"))
_C = CHAIN_MODEL.base    # (no per-joint fields: constant offsets)
#: one joint's entries in ``links``, in order
CHAIN_LINK = ParamLayout(
    "chain_link",
    ParamField("R", 9, "the joint's placement in the frame before: rotation, row-major"),
    ParamField("p", 3, "and origin [m]"),
    ParamField("axis", 3, "the joint axis in its frame (unit)"),
    ParamField("kind", 1, "0 revolute, 1 prismatic, 2 revolute about +z"),
    ParamField("mass", 1, "the moving body's mass [kg]"),
    ParamField("com", 3, "its centre of mass in the joint's frame [m]"),
    ParamField("inertia", 6, "its inertia about the centre of mass: xx, xy, xz, yy, yz, zz "
                             "[kg·m²]"),
    ParamField("armature", 1, "the rotor armature [kg·m², kg]"),
    ParamField("damping", 1, "viscous joint friction b [N·m·s/rad, N·s/m]"),
    ParamField("coulomb", 1, "Coulomb joint friction f_c [N·m, N]"))
#: one joint's block of the scratch ``w`` (the tool frame's block after the joints')
CHAIN_SCRATCH = ParamLayout(
    "chain_joint_scratch",
    ParamField("R", 9, "the joint frame's rotation in the root frame, row-major"),
    ParamField("p", 3, "its origin [m]"),
    ParamField("S", 6, "the joint's motion subspace [v; ω]"),
    ParamField("v", 6, "the body's spatial velocity"),
    ParamField("a", 6, "its spatial acceleration"),
    ParamField("I", 10, "its inertia at the joint's origin: m, h (3), I_O xx xy xz yy yz zz"),
    ParamField("f", 6, "the force it transmits"),
    ParamField("Ic", 10, "the composite inertia of the subtree, as I"))
#: entries of one joint in ``links``
LINK = CHAIN_LINK.size
_PR, _PP, _AX, _KIND, _MASS, _COM, _IN, _ARM, _DAMP, _COUL = CHAIN_LINK.offsets
#: scratch entries per joint
PER_JOINT = CHAIN_SCRATCH.size
_R, _P, _S, _V, _A, _I, _F, _IC = CHAIN_SCRATCH.offsets


def work_size(n: int) -> int:
    """Scratch entries of the chain kernels for n joints: the joints' and the tool's frames
    and per-joint terms, then M (n²; or a 6 × n Jacobian) and a vector (n)."""
    return PER_JOINT * (n + 1) + n * max(n, 6) + n


@njit(cache=True, inline="always")
def _mul3(a00, a01, a02, a10, a11, a12, a20, a21, a22,
          b00, b01, b02, b10, b11, b12, b20, b21, b22):
    """A B of two 3 × 3 matrices given by their entries, row-major."""
    return (a00 * b00 + a01 * b10 + a02 * b20, a00 * b01 + a01 * b11 + a02 * b21,
            a00 * b02 + a01 * b12 + a02 * b22,
            a10 * b00 + a11 * b10 + a12 * b20, a10 * b01 + a11 * b11 + a12 * b21,
            a10 * b02 + a11 * b12 + a12 * b22,
            a20 * b00 + a21 * b10 + a22 * b20, a20 * b01 + a21 * b11 + a22 * b21,
            a20 * b02 + a21 * b12 + a22 * b22)


@njit(cache=True)
def frames(mp, q, qo, w):
    """R_i, p_i of every joint frame at q (from offset qo) and of the tool frame (slot n) in
    w, root frame; each joint's motion subspace S_i and its body's spatial inertia at the
    origin (what every dynamics kernel reads: computed once per q)."""
    n = int(mp[_C.n])
    L = _C.links
    r00 = r11 = r22 = 1.0
    r01 = r02 = r10 = r12 = r20 = r21 = 0.0
    px = py = pz = 0.0
    for i in range(n):
        o = L + LINK * i
        W = PER_JOINT * i
        # the placement: p += R P_p, R = R P_R
        a0, a1, a2 = mp[o + _PP], mp[o + _PP + 1], mp[o + _PP + 2]
        px, py, pz = (px + r00 * a0 + r01 * a1 + r02 * a2, py + r10 * a0 + r11 * a1 + r12 * a2,
                      pz + r20 * a0 + r21 * a1 + r22 * a2)
        P = o + _PR
        m00, m01, m02 = mp[P], mp[P + 1], mp[P + 2]
        m10, m11, m12 = mp[P + 3], mp[P + 4], mp[P + 5]
        m20, m21, m22 = mp[P + 6], mp[P + 7], mp[P + 8]
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = _mul3(
            r00, r01, r02, r10, r11, r12, r20, r21, r22,
            m00, m01, m02, m10, m11, m12, m20, m21, m22)
        ax, ay, az = mp[o + _AX], mp[o + _AX + 1], mp[o + _AX + 2]
        zx = r00 * ax + r01 * ay + r02 * az
        zy = r10 * ax + r11 * ay + r12 * az
        zz = r20 * ax + r21 * ay + r22 * az
        qi = q[qo + i]
        kind = mp[o + _KIND]
        if kind == 2.0:                     # revolute about +z: R = R Rz(q)
            c, s = math.cos(qi), math.sin(qi)
            r00, r01 = r00 * c + r01 * s, r01 * c - r00 * s
            r10, r11 = r10 * c + r11 * s, r11 * c - r10 * s
            r20, r21 = r20 * c + r21 * s, r21 * c - r20 * s
        elif kind == 0.0:                   # revolute: R = R Rot(a, q) (Rodrigues)
            c, s = math.cos(qi), math.sin(qi)
            k = 1.0 - c
            j00, j01, j02 = c + k * ax * ax, k * ax * ay - s * az, k * ax * az + s * ay
            j10, j11, j12 = k * ax * ay + s * az, c + k * ay * ay, k * ay * az - s * ax
            j20, j21, j22 = k * ax * az - s * ay, k * ay * az + s * ax, c + k * az * az
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = _mul3(
                r00, r01, r02, r10, r11, r12, r20, r21, r22,
                j00, j01, j02, j10, j11, j12, j20, j21, j22)
        else:                               # prismatic: p += z q
            px, py, pz = px + zx * qi, py + zy * qi, pz + zz * qi
        if kind == 1.0:                     # S = [0; z]
            w[W + _S], w[W + _S + 1], w[W + _S + 2] = 0.0, 0.0, 0.0
            w[W + _S + 3], w[W + _S + 4], w[W + _S + 5] = zx, zy, zz
        else:                               # S = [z; p × z]
            w[W + _S], w[W + _S + 1], w[W + _S + 2] = zx, zy, zz
            w[W + _S + 3] = py * zz - pz * zy
            w[W + _S + 4] = pz * zx - px * zz
            w[W + _S + 5] = px * zy - py * zx
        w[W], w[W + 1], w[W + 2] = r00, r01, r02
        w[W + 3], w[W + 4], w[W + 5] = r10, r11, r12
        w[W + 6], w[W + 7], w[W + 8] = r20, r21, r22
        w[W + _P], w[W + _P + 1], w[W + _P + 2] = px, py, pz
    # the tool frame
    T = _C.tool_R
    W = PER_JOINT * n
    for r in range(3):
        b0, b1, b2 = (r00, r01, r02) if r == 0 else ((r10, r11, r12) if r == 1 else
                                                      (r20, r21, r22))
        for c in range(3):
            w[W + 3 * r + c] = b0 * mp[T + c] + b1 * mp[T + 3 + c] + b2 * mp[T + 6 + c]
    t0, t1, t2 = mp[_C.tool_p], mp[_C.tool_p + 1], mp[_C.tool_p + 2]
    w[W + _P] = px + r00 * t0 + r01 * t1 + r02 * t2
    w[W + _P + 1] = py + r10 * t0 + r11 * t1 + r12 * t2
    w[W + _P + 2] = pz + r20 * t0 + r21 * t1 + r22 * t2
    _bodies(mp, w, n)


@njit(cache=True)
def _bodies(mp, w, n):
    """Each moving body's spatial inertia at the origin, root axes (frames set): m,
    h = m c, I_O = R Ī Rᵀ + m (|c|² E - c cᵀ)."""
    L = _C.links
    for i in range(n):
        o = L + LINK * i
        W = PER_JOINT * i
        m = mp[o + _MASS]
        c0, c1, c2 = mp[o + _COM], mp[o + _COM + 1], mp[o + _COM + 2]
        r00, r01, r02 = w[W], w[W + 1], w[W + 2]
        r10, r11, r12 = w[W + 3], w[W + 4], w[W + 5]
        r20, r21, r22 = w[W + 6], w[W + 7], w[W + 8]
        cx = w[W + _P] + r00 * c0 + r01 * c1 + r02 * c2
        cy = w[W + _P + 1] + r10 * c0 + r11 * c1 + r12 * c2
        cz = w[W + _P + 2] + r20 * c0 + r21 * c1 + r22 * c2
        I = o + _IN
        ixx, ixy, ixz, iyy, iyz, izz = mp[I], mp[I + 1], mp[I + 2], mp[I + 3], mp[I + 4], \
            mp[I + 5]
        # B = R Ī (rows), then R Ī Rᵀ
        b00 = r00 * ixx + r01 * ixy + r02 * ixz
        b01 = r00 * ixy + r01 * iyy + r02 * iyz
        b02 = r00 * ixz + r01 * iyz + r02 * izz
        b10 = r10 * ixx + r11 * ixy + r12 * ixz
        b11 = r10 * ixy + r11 * iyy + r12 * iyz
        b12 = r10 * ixz + r11 * iyz + r12 * izz
        b20 = r20 * ixx + r21 * ixy + r22 * ixz
        b21 = r20 * ixy + r21 * iyy + r22 * iyz
        b22 = r20 * ixz + r21 * iyz + r22 * izz
        cc = cx * cx + cy * cy + cz * cz
        B = W + _I
        w[B] = m
        w[B + 1], w[B + 2], w[B + 3] = m * cx, m * cy, m * cz
        w[B + 4] = b00 * r00 + b01 * r01 + b02 * r02 + m * (cc - cx * cx)
        w[B + 5] = b00 * r10 + b01 * r11 + b02 * r12 - m * cx * cy
        w[B + 6] = b00 * r20 + b01 * r21 + b02 * r22 - m * cx * cz
        w[B + 7] = b10 * r10 + b11 * r11 + b12 * r12 + m * (cc - cy * cy)
        w[B + 8] = b10 * r20 + b11 * r21 + b12 * r22 - m * cy * cz
        w[B + 9] = b20 * r20 + b21 * r21 + b22 * r22 + m * (cc - cz * cz)


@njit(cache=True, inline="always")
def _inertia_times(w, B, s0, s1, s2, s3, s4, s5):
    """The rigid spatial inertia at w[B:B + 10] times the motion [ω; v]: [I_O ω + h × v;
    m v - h × ω]."""
    m, h0, h1, h2 = w[B], w[B + 1], w[B + 2], w[B + 3]
    xx, xy, xz, yy, yz, zz = w[B + 4], w[B + 5], w[B + 6], w[B + 7], w[B + 8], w[B + 9]
    return (xx * s0 + xy * s1 + xz * s2 + (h1 * s5 - h2 * s4),
            xy * s0 + yy * s1 + yz * s2 + (h2 * s3 - h0 * s5),
            xz * s0 + yz * s1 + zz * s2 + (h0 * s4 - h1 * s3),
            m * s3 - (h1 * s2 - h2 * s1),
            m * s4 - (h2 * s0 - h0 * s2),
            m * s5 - (h0 * s1 - h1 * s0))


@njit(cache=True)
def inverse_dynamics(mp, dq, dqo, ddq, ddqo, with_acc, w, tau, to):
    """τ = M(q) q̈ + C(q, q̇) q̇ + g(q) into tau[to:to + n] by recursive Newton-Euler, the
    frames of q set in w (:func:`frames`); q̈ = 0 where ``with_acc`` is False (then τ is the
    bias C q̇ + g). The armature adds its a_i q̈_i."""
    n = int(mp[_C.n])
    v0 = v1 = v2 = v3 = v4 = v5 = 0.0
    # base acceleration: gravity upwards
    a0 = a1 = a2 = 0.0
    a3, a4, a5 = -mp[_C.gravity], -mp[_C.gravity + 1], -mp[_C.gravity + 2]
    for i in range(n):
        W = PER_JOINT * i
        S = W + _S
        s0, s1, s2, s3, s4, s5 = w[S], w[S + 1], w[S + 2], w[S + 3], w[S + 4], w[S + 5]
        qd = dq[dqo + i]
        qdd = ddq[ddqo + i] if with_acc else 0.0
        v0, v1, v2 = v0 + s0 * qd, v1 + s1 * qd, v2 + s2 * qd
        v3, v4, v5 = v3 + s3 * qd, v4 + s4 * qd, v5 + s5 * qd
        # a += S q̈ + (v ×m S) q̇,  v ×m s = [ω × s_ω; ω × s_v + v × s_ω]
        c0 = v1 * s2 - v2 * s1
        c1 = v2 * s0 - v0 * s2
        c2 = v0 * s1 - v1 * s0
        c3 = (v1 * s5 - v2 * s4) + (v4 * s2 - v5 * s1)
        c4 = (v2 * s3 - v0 * s5) + (v5 * s0 - v3 * s2)
        c5 = (v0 * s4 - v1 * s3) + (v3 * s1 - v4 * s0)
        a0, a1, a2 = a0 + s0 * qdd + c0 * qd, a1 + s1 * qdd + c1 * qd, a2 + s2 * qdd + c2 * qd
        a3, a4, a5 = a3 + s3 * qdd + c3 * qd, a4 + s4 * qdd + c4 * qd, a5 + s5 * qdd + c5 * qd
        B = W + _I
        # f = I a + v ×f (I v),  v ×f f = [ω × f_n + v × f_f; ω × f_f]
        g0, g1, g2, g3, g4, g5 = _inertia_times(w, B, v0, v1, v2, v3, v4, v5)
        f0, f1, f2, f3, f4, f5 = _inertia_times(w, B, a0, a1, a2, a3, a4, a5)
        F = W + _F
        w[F] = f0 + (v1 * g2 - v2 * g1) + (v4 * g5 - v5 * g4)
        w[F + 1] = f1 + (v2 * g0 - v0 * g2) + (v5 * g3 - v3 * g5)
        w[F + 2] = f2 + (v0 * g1 - v1 * g0) + (v3 * g4 - v4 * g3)
        w[F + 3] = f3 + (v1 * g5 - v2 * g4)
        w[F + 4] = f4 + (v2 * g3 - v0 * g5)
        w[F + 5] = f5 + (v0 * g4 - v1 * g3)
    n0 = n1 = n2 = n3 = n4 = n5 = 0.0
    L = _C.links
    for i in range(n - 1, -1, -1):
        W = PER_JOINT * i
        F, S = W + _F, W + _S
        n0, n1, n2 = n0 + w[F], n1 + w[F + 1], n2 + w[F + 2]
        n3, n4, n5 = n3 + w[F + 3], n4 + w[F + 4], n5 + w[F + 5]
        t = (w[S] * n0 + w[S + 1] * n1 + w[S + 2] * n2 + w[S + 3] * n3 + w[S + 4] * n4
             + w[S + 5] * n5)
        if with_acc:
            t += mp[L + LINK * i + _ARM] * ddq[ddqo + i]
        tau[to + i] = t


@njit(cache=True)
def mass_matrix(mp, w, M, mo):
    """M(q) + diag(armature), row-major (n × n) into M[mo:] (composite rigid bodies), the
    frames of q set in w."""
    n = int(mp[_C.n])
    m = h0 = h1 = h2 = xx = xy = xz = yy = yz = zz = 0.0
    L = _C.links
    for i in range(n - 1, -1, -1):
        W = PER_JOINT * i
        B = W + _I
        m, h0, h1, h2 = m + w[B], h0 + w[B + 1], h1 + w[B + 2], h2 + w[B + 3]
        xx, xy, xz = xx + w[B + 4], xy + w[B + 5], xz + w[B + 6]
        yy, yz, zz = yy + w[B + 7], yz + w[B + 8], zz + w[B + 9]
        C = W + _IC
        w[C], w[C + 1], w[C + 2], w[C + 3] = m, h0, h1, h2
        w[C + 4], w[C + 5], w[C + 6], w[C + 7], w[C + 8], w[C + 9] = xx, xy, xz, yy, yz, zz
        S = W + _S
        f0, f1, f2, f3, f4, f5 = _inertia_times(w, C, w[S], w[S + 1], w[S + 2], w[S + 3],
                                                w[S + 4], w[S + 5])
        for j in range(i + 1):
            Sj = PER_JOINT * j + _S
            v = (w[Sj] * f0 + w[Sj + 1] * f1 + w[Sj + 2] * f2 + w[Sj + 3] * f3
                 + w[Sj + 4] * f4 + w[Sj + 5] * f5)
            M[mo + n * j + i] = v
            M[mo + n * i + j] = v
        M[mo + (n + 1) * i] += mp[L + LINK * i + _ARM]


@njit(cache=True)
def forward_dynamics(mp, dq, dqo, w, b, bo):
    """q̈ = (M(q) + diag(armature))⁻¹ (τ - C q̇ - g) in place of τ in b[bo:bo + n], the frames
    of q set in w."""
    n = int(mp[_C.n])
    mo = PER_JOINT * (n + 1)
    vo = mo + n * max(n, 6)
    inverse_dynamics(mp, dq, dqo, dq, dqo, False, w, w, vo)
    for i in range(n):
        b[bo + i] = b[bo + i] - w[vo + i]
    mass_matrix(mp, w, w, mo)
    cholesky_solve(w, mo, b, bo, n)


@njit(cache=True)
def jacobian(mp, w, J, jo):
    """The tool frame's Jacobian [v; ω] (6 × n, row-major) in root axes, at the tool frame's
    origin, into J[jo:], the frames set in w."""
    n = int(mp[_C.n])
    T = PER_JOINT * n + _P
    tx, ty, tz = w[T], w[T + 1], w[T + 2]
    for i in range(n):
        S = PER_JOINT * i + _S
        w0, w1, w2 = w[S], w[S + 1], w[S + 2]
        # the linear velocity at the tool origin: v_O + ω × p_t
        J[jo + i] = w[S + 3] + (w1 * tz - w2 * ty)
        J[jo + n + i] = w[S + 4] + (w2 * tx - w0 * tz)
        J[jo + 2 * n + i] = w[S + 5] + (w0 * ty - w1 * tx)
        J[jo + 3 * n + i] = w0
        J[jo + 4 * n + i] = w1
        J[jo + 5 * n + i] = w2


@njit(cache=True)
def tool_pose(mp, w, x, xo):
    """x = [p, φ_x, φ_y, φ_z] of the tool frame (R = Rz(φ_z) Ry(φ_y) Rx(φ_x)) into
    x[xo:xo + 6], the frames set in w."""
    n = int(mp[_C.n])
    F = PER_JOINT * n
    x[xo], x[xo + 1], x[xo + 2] = w[F + _P], w[F + _P + 1], w[F + _P + 2]
    x[xo + 3] = math.atan2(w[F + 7], w[F + 8])
    x[xo + 4] = math.atan2(-w[F + 6], math.hypot(w[F], w[F + 3]))
    x[xo + 5] = math.atan2(w[F + 3], w[F])


@njit(cache=True)
def model_mass(mp, q, w, M):
    """M(q) + diag(armature) (n², row-major): a call of its own (few arguments: a call from
    Python pays per argument)."""
    frames(mp, q, 0, w)
    mass_matrix(mp, w, M, 0)


@njit(cache=True)
def model_bias(mp, q, dq, w, b):
    """C(q, q̇) q̇ + g(q) (n): a call of its own."""
    frames(mp, q, 0, w)
    inverse_dynamics(mp, dq, 0, dq, 0, False, w, b, 0)


@njit(cache=True)
def model_forward(mp, q, dq, tau, w, ddq):
    """q̈ of (q, q̇, τ) (a call of its own: the tests, the benchmark)."""
    frames(mp, q, 0, w)
    for i in range(q.size):
        ddq[i] = tau[i]
    forward_dynamics(mp, dq, 0, w, ddq, 0)


@njit(cache=True)
def model_inverse(mp, q, dq, ddq, w, tau):
    """τ = M q̈ + C q̇ + g + b q̇ + f_c tanh(q̇/v_s), the joints' friction included (the nominal
    model of computed torque: :func:`joint_friction`)."""
    frames(mp, q, 0, w)
    inverse_dynamics(mp, dq, 0, ddq, 0, True, w, tau, 0)
    joint_friction(mp, dq, tau)


@njit(cache=True)
def joint_friction(mp, dq, tau):
    """τ += b q̇ + f_c tanh(q̇/v_s) per joint (CHAIN_LINK's damping and coulomb, v_s the
    model's friction_slope)."""
    L, v_s = _C.links, mp[_C.friction_slope]
    for i in range(tau.size):
        o = L + LINK * i
        b, f = mp[o + _DAMP], mp[o + _COUL]
        if b != 0.0 or f != 0.0:
            tau[i] += b * dq[i] + f * math.tanh(dq[i] / v_s)


@njit(cache=True)
def model_kinematics(mp, q, w, x, J):
    """The tool pose x (6) and Jacobian [v; ω] (6n) at q."""
    frames(mp, q, 0, w)
    tool_pose(mp, w, x, 0)
    jacobian(mp, w, J, 0)


@njit(cache=True)
def analytical_jacobian(mp, w, x, xo, J, jo):
    """J_a = blkdiag(I3, T(φ)⁻¹) J (6 × n, row-major) into J[jo:], ẋ = J_a q̇ for the tool
    pose x = [p, φ] at x[xo:] (:func:`tool_pose`), the frames set in w."""
    n = int(mp[_C.n])
    jacobian(mp, w, J, jo)
    cy, sy = math.cos(x[xo + 4]), math.sin(x[xo + 4])
    cz, sz = math.cos(x[xo + 5]), math.sin(x[xo + 5])
    for i in range(n):
        w0, w1, w2 = J[jo + 3 * n + i], J[jo + 4 * n + i], J[jo + 5 * n + i]
        J[jo + 3 * n + i] = (cz * w0 + sz * w1) / cy
        J[jo + 4 * n + i] = cz * w1 - sz * w0
        J[jo + 5 * n + i] = sy * (cz * w0 + sz * w1) / cy + w2


@njit(cache=True)
def tool_velocity(mp, dq, dqo, w):
    """The tool origin's linear velocity in root axes (frames set): Σ_i (S_i,v + S_i,ω × p_t)
    q̇_i."""
    n = int(mp[_C.n])
    T = PER_JOINT * n + _P
    tx, ty, tz = w[T], w[T + 1], w[T + 2]
    v0 = v1 = v2 = 0.0
    for i in range(n):
        S = PER_JOINT * i + _S
        qd = dq[dqo + i]
        v0 += (w[S + 3] + (w[S + 1] * tz - w[S + 2] * ty)) * qd
        v1 += (w[S + 4] + (w[S + 2] * tx - w[S] * tz)) * qd
        v2 += (w[S + 5] + (w[S] * ty - w[S + 1] * tx)) * qd
    return v0, v1, v2


@njit(cache=True)
def tool_origin(mp, w):
    """The tool frame's origin in the root frame (frames set)."""
    T = PER_JOINT * int(mp[_C.n]) + _P
    return w[T], w[T + 1], w[T + 2]


@njit(cache=True)
def apply_tool_force(mp, w, f0, f1, f2, tau, to):
    """tau[to:to + n] += J_vᵀ f: the joint torques of a force f [N] on the tool origin, root
    axes (frames set)."""
    n = int(mp[_C.n])
    T = PER_JOINT * n + _P
    tx, ty, tz = w[T], w[T + 1], w[T + 2]
    for i in range(n):
        S = PER_JOINT * i + _S
        tau[to + i] += ((w[S + 3] + (w[S + 1] * tz - w[S + 2] * ty)) * f0
                        + (w[S + 4] + (w[S + 2] * tx - w[S] * tz)) * f1
                        + (w[S + 5] + (w[S] * ty - w[S + 1] * tx)) * f2)


@njit(cache=True)
def task_kinematics(mp, q, w, x, xo, J, jo):
    """The models' task-kinematics signature: the tool pose x = [p, φ] into x[xo:xo + 6] and
    J_a (6 × n) into J[jo:], the frames in w."""
    frames(mp, q, 0, w)
    tool_pose(mp, w, x, xo)
    analytical_jacobian(mp, w, x, xo, J, jo)
