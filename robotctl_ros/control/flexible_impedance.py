"""Impedance control of a flexible arm by tracking an impedance trajectory (seed 000 b, eq.
8-35; docs/models/flexible_arms.md B.2-B.3), and the rigid-model baseline that ignores the links'
flexure.

Impedance trajectory x_d from eq. (7) (:mod:`robotctl_ros.blocks.impedance`), driven by the
measured force F = -wrench (the contract's wrench is what the arm exerts on the environment).
Errors and manifold, with φ = [θ; e] and x = f(φ) the end-effector position:
    x̃ = x - x_d,   w = [w1; w2] = [ẋ̃ + Λ1 x̃;  ė + Λ2 (e - e_d)] = T φ̇ - r           (8)-(18)
    T = [[J_θ, J_e], [0, I]],   r = [ẋ_d - Λ1 x̃;  -Λ2 (e - e_d)],   e_d = K_ee⁻¹ J_eᵀ F
    φ̇_r = T⁻¹ r,   φ̈_r = d/dt(T⁻¹ r) = T⁻¹ (ṙ - Ṫ φ̇_r)                              (25)-(26)
    H = M φ̈_r + C φ̇_r + D φ̇_r + K φ = [H_θ; H_e]                                     (29)
    y = J_θ⁻¹ (w1 - J_e w2)   (the joint block of T⁻¹ w)
    τ1 = H_θ - J_θᵀ F - K_p y                                                          (32)
    τ = sat(τ1 + τ2, τ_max)                                                            (31)
e_d is the static deflection F puts on the links (with e_d = 0 the manifold is unreachable
under a constant force; README). The vibration-suppression term τ2 (33) has two readings:
``scalar``: τ2 = β y / (yᵀy + ε), β = w2ᵀ (H_e - J_eᵀ F - K_v w2), so yᵀτ2 ≈ β (eq. 33, its lost
    element forms (34)-(35) replaced by the direction y, regularised by ε). It is cubic in small
    errors and adds no linear damping.
``lqr`` (PROPOSED): τ2 = -G [δφ; δφ̇; ξ], the indirect compensation designed as the linear-
    quadratic regulator of the arm closed by τ1, linearised at the first sample's posture, for
    the cost ∫ Q_x ‖x̃‖² + Q_e ‖e - e_d‖² + ‖τ2‖² dt; δφ = [J_θ⁻¹ (x̃ - J_e (e - e_d)); e - e_d]
    and δφ̇ = [J_θ⁻¹ (ẋ̃ - J_e ė); ė] are the first-order deviations from the posture on x_d,
    ξ = [ε - K_d⁻¹ F; ε̇] the impedance trajectory's distance to its rest. The end-effector
    output is non-minimum phase (zeros > 50 rad/s), so w → 0 with e free is not an option.
V = ½ wᵀ M* w = ½ [y; w2]ᵀ M [y; w2] (36) obeys V̇ = -yᵀK_p y - w2ᵀK_v w2 under the exact (33)
only. T⁻¹ needs rank J_θ = 2 (compensability, eq. 22): |det J_θ| below ``det_min`` is refused.
The rigid baseline is the same law with e ≡ 0 and ė ≡ 0 in the model (the joint block of M, C,
D and the rigid kinematics f(θ, 0)): w = w1 only, τ = τ1. The sample is the kernel
``robotctl_ros.kernels.flexible_impedance.impedance_step``; the lqr design (once) linearises
the same kernel's τ1.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from robotctl_ros.blocks.impedance import ImpedanceTrajectory, spd_matrix
from robotctl_ros.blocks.lqr import LqrError, sampled_lqr_gain
from robotctl_ros.control.base import ControlLaw, ControlLawError, Measured
from robotctl_ros.control.state import StateField, StateLayout
from robotctl_ros.kernels import as_f64
from robotctl_ros.kernels.flexible_impedance import (
    FLEXIBLE_IMPEDANCE,
    impedance_step,
    tracking_torque,
    work_size,
)
from robotctl_ros.models.two_link_flexible import TwoLinkFlexibleModel
from robotctl_ros.params import REQUIRED, ParameterError, require_size, spec

TASK = 2  # planar end-effector position


@dataclass(frozen=True)
class RigidImpedanceParams:
    #: keys of an earlier release, refused naming the new one
    RENAMED: ClassVar[dict[str, str]] = {"K_p": "kp"}
    M_d: tuple[float, ...] = spec(REQUIRED, "desired inertia M_d, 2 (diagonal) or 4 "
                                  "(row-major) values, symmetric positive definite", unit="kg",
                                  symbol="M_d (eq. 13)")
    D_d: tuple[float, ...] = spec(REQUIRED, "desired damping D_d, as M_d", unit="N·s/m",
                                  symbol="D_d (eq. 13)")
    K_d: tuple[float, ...] = spec(REQUIRED, "desired stiffness K_d, as M_d", unit="N/m",
                                  symbol="K_d (eq. 13)")
    Lambda1: tuple[float, ...] = spec(REQUIRED, "end-effector sub-manifold slope Λ1, "
                                      "diagonal", unit="1/s", low=0.0, strict_low=True, size=2,
                                      symbol="Λ1")
    kp: tuple[float, ...] = spec(REQUIRED, "feedback gain K_p on y, diagonal",
                                 unit="N·m·s/rad", low=0.0, strict_low=True, size=2,
                                 symbol="K_p (32)")
    tau_max: float = spec(REQUIRED, "torque limit per joint", unit="N·m", low=0.0,
                          strict_low=True)
    det_min: float = spec(0.02, "smallest |det J_θ| accepted (compensability, eq. 22)",
                          unit="m^2", low=0.0, strict_low=True)


@dataclass(frozen=True)
class FlexibleImpedanceParams(RigidImpedanceParams):
    Lambda2: tuple[float, ...] = spec(REQUIRED, "link-vibration sub-manifold slope Λ2, "
                                      "diagonal, one per mode", unit="1/s", low=0.0,
                                      strict_low=True, symbol="Λ2")
    tau2: str = spec(REQUIRED, "vibration-suppression term τ2 (eq. 33): the scalar identity "
                     "or the linear-quadratic indirect compensation", choices=("scalar", "lqr"))
    K_v: tuple[float, ...] = spec((0.5,), "tau2 scalar: feedback gain K_v on w2, diagonal, one "
                                  "per mode", low=0.0, strict_low=True, symbol="K_v (33)")
    epsilon: float = spec(0.1, "tau2 scalar: regularisation ε of τ2 = β y / (yᵀy + ε)",
                          unit="(rad/s)^2", low=0.0, strict_low=True, symbol="ε (33)")
    Q_x: float = spec(1e6, "tau2 lqr: weight of ‖x̃‖² against ‖τ2‖²", unit="(N·m/m)^2",
                      low=0.0, strict_low=True)
    Q_e: float = spec(1.0, "tau2 lqr: weight of ‖e - e_d‖² against ‖τ2‖²", unit="(N·m/m)^2",
                      low=0.0)
    design_posture: tuple[float, ...] = spec((), "tau2 lqr: the posture φ = [θ; e] the gain is "
                                             "designed at, once, when the parameters are "
                                             "validated (one per joint); empty: at the first "
                                             "sample's measured posture (a 10-30 ms overrun)",
                                             unit="rad, m")


class RigidImpedance(ControlLaw):
    """Impedance-trajectory tracking on the rigid model (the baseline): ignores e and ė."""
    kind = "rigid_impedance"

    Params = RigidImpedanceParams
    model_type = TwoLinkFlexibleModel
    reads = frozenset({"wrench"})
    flexible = False
    step_kernel = staticmethod(impedance_step)
    param_layout = FLEXIBLE_IMPEDANCE
    state_layout = StateLayout(
        StateField("epsilon", TASK, "ε = x_d - x_c, the impedance trajectory's offset (m), "
                                    "zero at the start"),
        StateField("depsilon", TASK, "ε̇ (m/s)"))
    scalar_signal_names = ("x_d.tip_x", "x_d.tip_y", "w1_norm", "w2_norm", "V", "det_J_theta",
                           "tau_saturated")
    #: τ2: 0 none, 1 scalar, 2 lqr (the kernel's switch)
    tau2_mode = 0

    def __init__(self, params, joint_names, period_s, section="law", model=None):
        super().__init__(params, joint_names, period_s, section, model)
        if self.model.n != self.n:
            raise ParameterError("nominal.kind", f"law '{self.kind}' needs the two_link_flexible "
                                 f"model over the {self.n} joints it reads")
        self.m = self.n - TASK
        M_d, D_d, K_d = (spd_matrix(f"{section}.{k}", getattr(params, k), TASK)
                         for k in ("M_d", "D_d", "K_d"))
        self.impedance = ImpedanceTrajectory(M_d, D_d, K_d, period_s)
        self.work_size = work_size(self.model.p.modes, self.model.n_points)
        self._section = section
        self._gain = np.zeros((TASK, 2 * self.n + 2 * TASK))
        self._packed = self._pack()

    def _law_values(self) -> tuple[float, list]:
        """ε of τ2 scalar, and Λ2, K_v, K_ee⁻¹ of the flexible law (zeros here: no link
        rows)."""
        e = self.m
        return 0.0, [np.zeros(e), np.zeros(e), np.zeros(e * e)]

    def _pack(self) -> np.ndarray:
        p, imp = self.params, self.impedance
        epsilon, link_rows = self._law_values()
        Lambda2, K_v, K_ee_inv = link_rows
        return FLEXIBLE_IMPEDANCE.pack(
            model=self.model.pack(), flexible=float(self.flexible), tau2=self.tau2_mode,
            det_min=p.det_min, tau_max=p.tau_max, epsilon=epsilon, Lambda1=p.Lambda1, kp=p.kp,
            M_d_inv=imp.M_inv, D_d=imp.D_d, K_d=imp.K_d, Phi=imp.Phi, Gamma=imp.Gamma,
            K_d_inv=np.linalg.inv(imp.K_d), Lambda2=Lambda2, K_v=K_v, K_ee_inv=K_ee_inv,
            G=self._gain)

    def tau1(self, phi, dphi, x_d, dx_d, ddx_d, F) -> np.ndarray:
        """τ1 of eq. (32) for the impedance trajectory (x_d, ẋ_d, ẍ_d) and the force F."""
        out = np.empty(TASK)
        status = tracking_torque(self._packed, *(as_f64(a) for a in (phi, dphi, x_d, dx_d, ddx_d,
                                                                   F)), self.make_work(), out)
        if status:
            raise ControlLawError(self.failure(status, Measured(phi, dphi), None))
        return out

    def failure(self, status, measured, desired) -> str:
        if status == 2:
            return f"law '{self.kind}': non-finite torque τ1 + τ2 at this sample"
        phi = np.array(measured.q, dtype=float)
        if not self.flexible:
            phi[TASK:] = 0.0
        J = self.model.end_effector(phi, np.zeros(self.n))[1]
        det = abs(J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0])
        return (f"|det J_θ| = {det:.4g} m² < det_min = {self.params.det_min}: the arm is near "
                f"the straight (non-compensable) configuration, eq. (22)")


class FlexibleImpedance(RigidImpedance):
    """The chapter's law: tracking on the manifold Ω = Ω1 ∩ Ω2 with the link-vibration
    sub-manifold and the indirect compensation τ2."""
    kind = "flexible_impedance"

    Params = FlexibleImpedanceParams
    flexible = True

    def __init__(self, params, joint_names, period_s, section="law", model=None):
        names = ("Lambda2", "K_v") if params.tau2 == "scalar" else ("Lambda2",)
        for name in names:
            require_size(f"{section}.{name}", getattr(params, name), len(joint_names) - TASK,
                         "mode")
        self.tau2_mode = 1 if params.tau2 == "scalar" else 2
        super().__init__(params, joint_names, period_s, section, model)
        self._design_pending = False
        if params.tau2 == "lqr" and params.design_posture:
            require_size(f"{section}.design_posture", params.design_posture, self.n, "joint")
            self._set_gain(self.design(np.array(params.design_posture, dtype=float)))

    def _law_values(self) -> tuple[float, list]:
        p, e = self.params, self.m
        K_v = p.K_v if p.tau2 == "scalar" else np.zeros(e)
        return p.epsilon, [p.Lambda2, K_v, np.linalg.inv(self.model.K[TASK:, TASK:]).ravel()]

    def _set_gain(self, G: np.ndarray) -> None:
        self._gain = G
        self._packed = self._pack()

    def initial_state(self) -> np.ndarray:
        """[ε, ε̇] = 0; τ2 = lqr without a design posture is designed again at the first
        sample of every run."""
        self._design_pending = self.params.tau2 == "lqr" and not self.params.design_posture
        return self.state_layout.pack()

    def compiled_unsupported(self) -> str | None:
        if self.params.tau2 == "lqr" and not self.params.design_posture:
            return "law.tau2 = lqr is designed at the first sample (set law.design_posture)"
        return None

    def step(self, t, state, measured, desired, work=None):
        if self._design_pending:       # designed here, once per run
            self._set_gain(self.design(measured.q))
            self._design_pending = False
        return super().step(t, state, measured, desired, work)

    def design(self, phi):
        """G of τ2 = lqr: the arm closed by τ1, linearised by central differences at rest at
        φ (x_c = f(φ)), input τ2, state [δφ; δφ̇; ξ] with ξ = [ε - K_d⁻¹F; ε̇] the impedance
        trajectory's distance to its rest (autonomous, eq. 7), cost Q_x ‖x̃‖² + Q_e ‖e - e_d‖²
        + ‖τ2‖². F drops out of these coordinates (it only moves the rest point)."""
        n, m, phi0 = self.n, self.m, np.array(phi, dtype=float)
        x0, J, _ = self.model.end_effector(phi0, np.zeros(n))
        J_inv = np.linalg.inv(J[:, :TASK])
        zero = np.zeros(TASK)

        def g(X, tau2):
            d, dd, eps, deps = X[:n], X[n:2 * n], X[2 * n:2 * n + TASK], X[2 * n + TASK:]
            ddeps = self.impedance.acceleration(eps, deps, zero)
            ref = np.concatenate([J_inv @ eps, np.zeros(m)])          # posture on x_d, e_d = 0
            dref = np.concatenate([J_inv @ deps, np.zeros(m)])
            ddref = np.concatenate([J_inv @ ddeps, np.zeros(m)])
            q, dq = phi0 + ref + d, dref + dd
            tau = self.tau1(q, dq, x0 + eps, deps, ddeps, zero) + tau2
            ddq = self.model.forward_dynamics(q, dq, tau, zero)
            return np.concatenate([dd, ddq - ddref, deps, ddeps])

        N, h = 2 * n + 2 * TASK, 1e-6
        A = np.column_stack([(g(h * d, zero) - g(-h * d, zero)) / (2 * h) for d in np.eye(N)])
        B = np.column_stack([(g(np.zeros(N), h * d) - g(np.zeros(N), -h * d)) / (2 * h)
                             for d in np.eye(TASK)])
        C_x = np.zeros((TASK, N))
        C_x[:, :n] = J
        C_e = np.zeros((m, N))
        C_e[:, TASK:n] = np.eye(m)
        Q = self.params.Q_x * C_x.T @ C_x + self.params.Q_e * C_e.T @ C_e
        try:
            return sampled_lqr_gain(A, B, Q + 1e-9 * np.eye(N), np.eye(TASK), self.Ts)
        except LqrError as err:
            raise ControlLawError(f"{self._section}.tau2 = lqr: {err}") from err
