"""The single flexible link of seed 002: forward dynamics (eq. 12), the plant's derivative,
sensors and outputs, and the nonlinear observer's sample step (eq. 38); the equations are
written out in ``robotctl_ros.models.flexible_link``, ``plant_sim.plants.flexible`` and
``robotctl_ros.observers.flexible_link``.

Packed model ``mp``: :data:`FLEXIBLE_LINK_MODEL` (N modes); the plant's ``p``:
:data:`FLEXIBLE_LINK_PLANT`; the observer's: :data:`FLEXIBLE_LINK_OBSERVER`.
"""
from __future__ import annotations

import math

from numba import njit

from robotctl_ros.kernels.integrate import axpy, rk4_combine
from robotctl_ros.kernels.layout import ParamField, ParamLayout, scalar

FLEXIBLE_LINK_MODEL = ParamLayout(
    "flexible_link_model",
    ParamField("J_t", 1, "the link's inertia about the hub with the rotor, J_t [kg·m²]"),
    ParamField("b", 1, "hub viscous friction b [N·m·s/rad]"),
    ParamField("hh", 1, "hᵀh [kg·m²]"),
    ParamField("h", "any", "the coupling h of θ̈ and q̈ (N modes) [kg^½·m]"),
    ParamField("D_q", "any", "the modal damping D_q (N × N, row-major) [1/s]"),
    ParamField("omega2", "any", "the squared modal frequencies ω² (N) [1/s²]"))
FLEXIBLE_LINK_PLANT = ParamLayout(
    "flexible_link_plant",
    ParamField("model", "any", "the true link", FLEXIBLE_LINK_MODEL),
    ParamField("L", 1, "the link's length L [m]"),
    ParamField("phi_L", "any", "the mode shapes at the tip φ(L) (N) [kg^-½]"))
FLEXIBLE_LINK_OBSERVER = ParamLayout(
    "flexible_link_observer",
    ParamField("max_step_s", 1, "the observer's longest RK4 step [s]"),
    ParamField("K01", "joint", "the gain K01 of the position error (38) [1/s]"),
    ParamField("K02", "joint", "the gain K02 (38) [1/s²]"),
    ParamField("model", "any", "the nominal link", FLEXIBLE_LINK_MODEL))
_MODEL, _MODEL_LEAD = FLEXIBLE_LINK_MODEL.at, FLEXIBLE_LINK_MODEL.lead
_PLANT, _PLANT_LEAD = FLEXIBLE_LINK_PLANT.at, FLEXIBLE_LINK_PLANT.lead
_OBS_B, _OBS_J = FLEXIBLE_LINK_OBSERVER.base, FLEXIBLE_LINK_OBSERVER.per_joint


@njit(cache=True, inline="always")
def accelerations(mp, m, x1, a1, x2, a2, tau, out, at):
    """ẍ1 = [θ̈, q̈] of eq. (12) by the Schur complement of M's identity block, r = [τ, 0..] -
    V x2 - F - K:  θ̈ = (τ - 2 θ̇ qᵀq̇ - b θ̇ - hᵀ r_q) / (J_t + qᵀq - hᵀh),  q̈ = r_q - h θ̈;
    the model read from mp[m:], x1, x2 from offsets a1, a2, ẍ1 written to out[at:] (vectors
    as array + offset: a view per call costs more than this equation)."""
    F, L = _MODEL, _MODEL_LEAD
    J_t, b, hh = mp[m + L.J_t], mp[m + L.b], mp[m + L.hh]
    h, D, k = m + L.h, m + int(mp[m + F.D_q]), m + int(mp[m + F.omega2])
    N = D - h
    dth = x2[a2]
    qq = 0.0
    qdq = 0.0
    hr = 0.0
    for i in range(N):
        qi = x1[a1 + 1 + i]
        qq += qi * qi
        qdq += qi * x2[a2 + 1 + i]
        r = (dth * dth - mp[k + i]) * qi
        for j in range(N):
            r -= mp[D + i * N + j] * x2[a2 + 1 + j]
        out[at + 1 + i] = r
        hr += mp[h + i] * r
    ddth = (tau - 2.0 * dth * qdq - b * dth - hr) / (J_t + qq - hh)
    out[at] = ddth
    for i in range(N):
        out[at + 1 + i] = out[at + 1 + i] - mp[h + i] * ddth


@njit(cache=True)
def derivative(t, x, u, p, w, out):
    """ẋ = [ẋ1, ẍ1] of the plant; only the hub torque u[0] acts."""
    n = x.size // 2
    for i in range(n):
        out[i] = x[n + i]
    accelerations(p, _PLANT_LEAD.model, x, 0, x, n, u[0], out, n)


@njit(cache=True)
def outputs(t, x, p, w, out):
    """Tip deflection w(L) = φ(L)ᵀq [m], its rate, the tip in the fixed frame (eq. 1) [m]."""
    n = x.size // 2
    N = n - 1
    L, at = scalar(p, _PLANT.L), int(p[_PLANT.phi_L])
    w = 0.0
    dw = 0.0
    for i in range(N):
        w += p[at + i] * x[1 + i]
        dw += p[at + i] * x[n + 1 + i]
    c, s = math.cos(x[0]), math.sin(x[0])
    out[0] = w
    out[1] = dw
    out[2] = L * c - w * s
    out[3] = L * s + w * c


@njit(cache=True)
def observer_derivative(x_hat, x1, tau, p, m, out):
    """x̂̇ of eq. (38) at measured positions x1 and applied hub torque τ [N·m]; the nominal
    model at p[m:]."""
    n = x1.size
    accelerations(p, m, x1, 0, x_hat, n, tau, out, n)
    k01, k02 = _OBS_B.K01 + _OBS_J.K01 * n, _OBS_B.K02 + _OBS_J.K02 * n
    for i in range(n):
        err = x1[i] - x_hat[i]
        out[i] = x_hat[n + i] + p[k01 + i] * err
        out[n + i] = out[n + i] + p[k02 + i] * err


@njit(cache=True)
def observer_advance(dt, x1_0, x1, tau, p, x_hat, work):
    """x̂ over one sample of dt [s] (in place): RK4 steps of at most max_step_s, the measured
    x1 interpolated linearly from x1_0 to x1. work: (8, 2n) scratch."""
    n = x1.size
    steps = max(1, math.ceil(dt / p[_OBS_B.max_step_s] - 1e-9))
    h = dt / steps
    k1, k2, k3, k4, xs = work[0], work[1], work[2], work[3], work[4]
    a, m, b, slope = work[5, :n], work[6, :n], work[7, :n], work[5, n:]
    mp = _OBS_B.model + _OBS_J.model * n      # (where the nominal model starts)
    for i in range(n):
        slope[i] = (x1[i] - x1_0[i]) / dt
    for step in range(steps):
        t_a = step * h
        for i in range(n):
            a[i] = x1_0[i] + slope[i] * t_a
            m[i] = x1_0[i] + slope[i] * (t_a + 0.5 * h)
            b[i] = x1_0[i] + slope[i] * (t_a + h)
        observer_derivative(x_hat, a, tau, p, mp, k1)
        axpy(x_hat, 0.5 * h, k1, xs)
        observer_derivative(xs, m, tau, p, mp, k2)
        axpy(x_hat, 0.5 * h, k2, xs)
        observer_derivative(xs, m, tau, p, mp, k3)
        axpy(x_hat, h, k3, xs)
        observer_derivative(xs, b, tau, p, mp, k4)
        rk4_combine(x_hat, k1, k2, k3, k4, h, x_hat)
