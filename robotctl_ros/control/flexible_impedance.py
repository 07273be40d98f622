"""Impedance control of a flexible arm by tracking an impedance trajectory (seed 000 b, eq.
8-35; models file flexible_arms.md B.2-B.3), and the rigid-model baseline that ignores the links'
flexure.

Impedance trajectory x_d from eq. (7) (:mod:`robotctl_ros.blocks.impedance`), driven by the
measured force F = -wrench (the contract's wrench is what the arm exerts on the environment).
Errors and manifold, with φ = [θ; e] and x = f(φ) the end-effector position:
    x̃ = x - x_d,   w = [w1; w2] = [ẋ̃ + Λ1 x̃;  ė + Λ2 e] = T φ̇ - r                (8)-(18)
    T = [[J_θ, J_e], [0, I]],   r = [ẋ_d - Λ1 x̃;  -Λ2 e]
    φ̇_r = T⁻¹ r,   φ̈_r = d/dt(T⁻¹ r) = T⁻¹ (ṙ - Ṫ φ̇_r)                              (25)-(26)
    H = M φ̈_r + C φ̇_r + D φ̇_r + K φ = [H_θ; H_e]                                     (29)
    y = J_θ⁻¹ (w1 - J_e w2)   (the joint block of T⁻¹ w)
    τ1 = H_θ - J_θᵀ F - K_p y                                                          (32)
    τ2 = β y / (yᵀy + ε),  β = w2ᵀ (H_e - J_eᵀ F - K_v w2)   (so yᵀ τ2 ≈ β, eq. 33)     (33)
    τ = sat(τ1 + τ2, τ_max)                                                            (31)
V = ½ wᵀ M* w = ½ [y; w2]ᵀ M [y; w2] (36) then obeys V̇ = -yᵀK_p y - w2ᵀK_v w2 (up to ε and
τ_max). T⁻¹ needs rank J_θ = 2 (compensability, eq. 22): |det J_θ| below ``det_min`` is refused.
The rigid baseline is the same law with e ≡ 0 and ė ≡ 0 in the model (the joint block of M, C,
D and the rigid kinematics f(θ, 0)): w = w1 only, τ = τ1.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robotctl_ros.blocks.impedance import ImpedanceTrajectory, spd_matrix
from robotctl_ros.control.base import LAWS, ControlLaw, ControlLawError
from robotctl_ros.params import REQUIRED, ParameterError, require_size, spec

TASK = 2  # planar end-effector position


@dataclass(frozen=True)
class RigidImpedanceParams:
    M_d: tuple[float, ...] = spec(REQUIRED, "desired inertia M_d, 2 (diagonal) or 4 "
                                  "(row-major) values, symmetric positive definite", unit="kg")
    D_d: tuple[float, ...] = spec(REQUIRED, "desired damping D_d, as M_d", unit="N·s/m")
    K_d: tuple[float, ...] = spec(REQUIRED, "desired stiffness K_d, as M_d", unit="N/m")
    Lambda1: tuple[float, ...] = spec(REQUIRED, "end-effector sub-manifold slope Λ1, "
                                      "diagonal", unit="1/s", low=0.0, strict_low=True, size=2)
    K_p: tuple[float, ...] = spec(REQUIRED, "feedback gain K_p on y, diagonal",
                                  unit="N·m·s/rad", low=0.0, strict_low=True, size=2)
    tau_max: float = spec(REQUIRED, "torque limit per joint", unit="N·m", low=0.0,
                          strict_low=True)
    det_min: float = spec(0.02, "smallest |det J_θ| accepted (compensability, eq. 22)",
                          unit="m^2", low=0.0, strict_low=True)


@dataclass(frozen=True)
class FlexibleImpedanceParams(RigidImpedanceParams):
    Lambda2: tuple[float, ...] = spec(REQUIRED, "link-vibration sub-manifold slope Λ2, "
                                      "diagonal, one per mode", unit="1/s", low=0.0,
                                      strict_low=True)
    K_v: tuple[float, ...] = spec(REQUIRED, "feedback gain K_v on w2, diagonal, one per mode",
                                  low=0.0, strict_low=True)
    epsilon: float = spec(REQUIRED, "regularisation ε of τ2 = β y / (yᵀy + ε)",
                          unit="(rad/s)^2", low=0.0, strict_low=True)


@LAWS.register("rigid_impedance")
class RigidImpedance(ControlLaw):
    """Impedance-trajectory tracking on the rigid model (the baseline): ignores e and ė."""

    Params = RigidImpedanceParams
    needs_model = True
    needs_wrench = True
    flexible = False
    scalar_signal_names = ("x_d.tip_x", "x_d.tip_y", "w1_norm", "w2_norm", "V", "det_J_theta",
                           "tau_saturated")

    def __init__(self, params, joint_names, period_s, section="law", model=None):
        super().__init__(params, joint_names, period_s, section, model)
        if not hasattr(self.model, "end_effector") or getattr(self.model, "n", None) != self.n:
            raise ParameterError("nominal.kind", f"law '{self.kind}' needs the two_link_flexible "
                                 f"model over the {self.n} joints it reads")
        self.m = self.n - TASK
        M_d, D_d, K_d = (spd_matrix(f"{section}.{k}", getattr(params, k), TASK)
                         for k in ("M_d", "D_d", "K_d"))
        self.impedance = ImpedanceTrajectory(M_d, D_d, K_d, period_s)
        self._L1, self._Kp = np.diag(params.Lambda1), np.diag(params.K_p)
        if self.flexible:
            for name in ("Lambda2", "K_v"):
                require_size(f"{section}.{name}", getattr(params, name), self.m, "mode")
            self._L2, self._Kv = np.diag(params.Lambda2), np.diag(params.K_v)
            self._K_ee_inv = np.linalg.inv(self.model.K[TASK:, TASK:])

    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros(TASK), np.zeros(TASK)        # ε = x_d - x_c, ε̇

    def step(self, t, state, measured, desired):
        p = self.params
        eps, deps = state
        F = -np.asarray(measured.wrench[:TASK], dtype=float)   # on the arm, eq. (4)-(6)
        x_d, dx_d = desired.q + eps, desired.dq + deps
        ddx_d = desired.ddq + self.impedance.acceleration(eps, deps, F)
        phi, dphi = measured.q.copy(), measured.dq.copy()
        if not self.flexible:
            phi[TASK:] = 0.0
            dphi[TASK:] = 0.0
        M, C, k = self.model.dynamics(phi, dphi)
        J, Jdot = k.J[-1], k.Jdot[-1]
        J_th, J_e = J[:, :TASK], J[:, TASK:]
        det = float(np.linalg.det(J_th))
        if abs(det) < p.det_min:
            raise ControlLawError(f"|det J_θ| = {abs(det):.4g} m² < det_min = {p.det_min}: the "
                                  f"arm is near the straight (non-compensable) configuration, "
                                  f"eq. (22)")
        J_inv = np.linalg.inv(J_th)                     # T⁻¹ = [[J_θ⁻¹, -J_θ⁻¹ J_e], [0, I]]
        xt = k.p[-1] - x_d
        dxt = J @ dphi - dx_d
        r1, dr1 = dx_d - self._L1 @ xt, ddx_d - self._L1 @ dxt
        w1 = dxt + self._L1 @ xt
        if self.flexible:
            e_t = phi[TASK:] - self._K_ee_inv @ (J_e.T @ F)                    # e - e_d
            r2, dr2 = -self._L2 @ e_t, -self._L2 @ dphi[TASK:]
            w2 = dphi[TASK:] + self._L2 @ e_t
        else:                      # the rigid model: no flexure, so no link rows in r and w
            r2 = dr2 = w2 = np.zeros(self.m)
        dphi_r = np.concatenate([J_inv @ (r1 - J_e @ r2), r2])                 # T⁻¹ r
        ddphi_r = np.concatenate([J_inv @ (dr1 - Jdot @ dphi_r - J_e @ dr2), dr2])
        H = M @ ddphi_r + (C + self.model.D) @ dphi_r + self.model.K @ phi
        y = J_inv @ (w1 - J_e @ w2)
        tau = H[:TASK] - J_th.T @ F - self._Kp @ y                               # τ1
        if self.flexible:
            beta = w2 @ (H[TASK:] - J_e.T @ F - self._Kv @ w2)
            tau = tau + beta * y / (y @ y + p.epsilon)                          # τ2
        z = np.concatenate([y, w2])
        if not np.all(np.isfinite(tau)):
            raise ControlLawError(f"non-finite torque {tau.tolist()}")
        saturated = float(np.any(np.abs(tau) > p.tau_max))
        u = np.zeros(self.n)
        u[:TASK] = np.clip(tau, -p.tau_max, p.tau_max)
        V = 0.5 * z @ M @ z
        signals = np.array([x_d[0], x_d[1], np.linalg.norm(w1), np.linalg.norm(w2), V, det,
                            saturated])
        return self.impedance.advance(eps, deps, F), u, signals


@LAWS.register("flexible_impedance")
class FlexibleImpedance(RigidImpedance):
    """The chapter's law: tracking on the manifold Ω = Ω1 ∩ Ω2 with the link-vibration
    sub-manifold and the indirect compensation τ2."""

    Params = FlexibleImpedanceParams
    flexible = True
