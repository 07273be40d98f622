"""The baselines every arm user expects, generic over any model with compiled inverse dynamics
(``Model.inverse_dynamics_kernel``: τ = M(q) a + C(q, q̇) q̇ + g(q), signature
``(mp, q, dq, a, w, tau)``): templates bound per model kind to that model's kernel
(:mod:`robotctl_ros.kernels.bind`).

- ``pd_gravity``: τ = -K_p (q - q_d) - K_d (q̇ - q̇_d) + ĝ(q);
- ``computed_torque``: τ = M̂(q) (q̈_d - K_d ė - K_p e) + Ĉ(q, q̇) q̇ + ĝ(q) (one Newton-Euler
  pass: inverse dynamics at the commanded acceleration).

Law kernel signature as in :mod:`robotctl_ros.kernels.sliding`; p: :data:`BASELINE` (the gains,
then the nominal model's packed vector); work: v (n), zeros (n), the model's scratch.
Signals: e = q - q_d, and ĝ (PD + gravity) or v (computed torque).
"""
from __future__ import annotations

from numba import njit

from robotctl_ros.kernels.bind import slot, template
from robotctl_ros.kernels.layout import ParamField, ParamLayout

BASELINE = ParamLayout(
    "model_baseline",
    ParamField("kp", "joint", "position gain K_p [N·m/rad] (computed torque: [1/s²])"),
    ParamField("kd", "joint", "velocity gain K_d [N·m·s/rad] (computed torque: [1/s])"),
    ParamField("model", "any", "the nominal model's packed vector"))
B, J = BASELINE.base, BASELINE.per_joint

#: the nominal model's τ = M(q) a + C(q, q̇) q̇ + g(q)
inverse_dynamics = slot("inverse_dynamics", "(mp, q, dq, a, w, tau)")


@template()
def pd_gravity_step(t, z, q, dq, effort, wrench, qd, dqd, ddqd, p, work, z_next, u, signals):
    """τ = -K_p e - K_d ė + ĝ(q); signals e, ĝ."""
    n = q.size
    kp, kd = B.kp + J.kp * n, B.kd + J.kd * n
    mp = p[B.model + J.model * n:]
    w = work[2 * n:]
    for i in range(n):
        work[i] = 0.0
        work[n + i] = 0.0
    inverse_dynamics(mp, q, work[n:2 * n], work[:n], w, u)
    for i in range(n):
        e = q[i] - qd[i]
        signals[i] = e
        signals[n + i] = u[i]
        u[i] = u[i] - p[kp + i] * e - p[kd + i] * (dq[i] - dqd[i])
    return 0


@template()
def computed_torque_step(t, z, q, dq, effort, wrench, qd, dqd, ddqd, p, work, z_next, u,
                         signals):
    """τ = M̂ v + Ĉ q̇ + ĝ, v = q̈_d - K_d ė - K_p e; signals e, v."""
    n = q.size
    kp, kd = B.kp + J.kp * n, B.kd + J.kd * n
    mp = p[B.model + J.model * n:]
    w = work[2 * n:]
    for i in range(n):
        e = q[i] - qd[i]
        v = ddqd[i] - p[kd + i] * (dq[i] - dqd[i]) - p[kp + i] * e
        work[i] = v
        signals[i] = e
        signals[n + i] = v
    inverse_dynamics(mp, q, dq, work[:n], w, u)
    return 0


@njit(cache=True)
def no_inverse_dynamics(mp, q, dq, a, w, tau):
    """The inverse-dynamics slot of a model without one (a template's unused branch): τ = 0."""
    for i in range(tau.size):
        tau[i] = 0.0
