"""Fourier-series-based robust impedance control with voltage commands (seed 003, section 3;
docs/models/puma_pmdc.md 3.1, reading A). Task space x = [p, φ], per axis i:

    (17) ẍ_r = ẍ_d + M_r⁻¹ [-F_e - B_r (ẋ_r - ẋ_d) - K_r (x_r - x_d)]   target impedance
    (20) u_i = ẍ_r,i + k_d (ẋ_r,i - ẋ_i) + k_p (x_r,i - x_i) - Ŵ_iᵀ Z(t)
    (31) Ŵ̇_i = Γ (Z(t) Bᵀ P h_i - σ Ŵ_i),  h_i = [x_i - x_r,i, ẋ_i - ẋ_r,i],  AᵀP + PA = -Q,
         A = [[0, 1], [-k_p, -k_d]], B = [0, 1]ᵀ
    (16) v = J_aᵀ(q) u   [V]  (the motor voltages; the amplifier clamps at v_max)

Z(t) = [1, cos ω_f t, sin ω_f t, .., cos Nω_f t, sin Nω_f t]: the Fourier basis of the lumped
uncertainty d_i of the disturbed double integrator ẍ_i = u_i + d_i (seed eq. 18-19). F_e is the
measured wrench (the force the end effector exerts on the environment). The controller needs
only the kinematics (φ(q), J_a(q) from the nominal model): no dynamics, no motor values.
Discrete form at the sample period T_s: u from the state at t_k; Ŵ, ẋ_r, x_r advanced by
semi-implicit Euler (x_r(0) = x_d(0), seed 003).

On any arm: the law needs only the nominal model's task kinematics (the PUMA's, or a URDF
arm's tool frame, ``Model.task_kinematics_kernel``), so it runs at the tool frame of any arm of
six joints or more. ``output: effort`` is its form for a torque-driven arm (not in seed 003, whose
arm takes voltages): τ = J_aᵀ(q) u + ĝ(q) - k_q q̇, the nominal model's gravity and a joint
damping that keeps a redundant arm's self-motion at rest (J_aᵀ u leaves it free). The sample is
the template ``robotctl_ros.kernels.task_impedance.fs_impedance_step`` bound to the
nominal model.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from robotctl_ros.control.base import ControlLaw
from robotctl_ros.control.state import StateField, StateLayout
from robotctl_ros.kernels.baselines import no_inverse_dynamics
from robotctl_ros.kernels.bind import bind
from robotctl_ros.kernels.task_impedance import FS_IMPEDANCE, fs_impedance_step, fs_work_size
from robotctl_ros.models import Model
from robotctl_ros.models.task_space import TASK_COORDINATES
from robotctl_ros.params import REQUIRED, ParameterError, spec

AXES = 6


def lyapunov_2x2(k_p: float, k_d: float, q_diag: tuple[float, float]) -> np.ndarray:
    """P with AᵀP + PA = -Q for A = [[0, 1], [-k_p, -k_d]], Q = diag(q) (eq. 34)."""
    A = np.array([[0.0, 1.0], [-k_p, -k_d]])
    eye = np.eye(2)
    lhs = np.kron(eye, A.T) + np.kron(A.T, eye)       # acts on vec(P), column-major
    P = np.linalg.solve(lhs, -np.diag(q_diag).flatten(order="F")).reshape(2, 2, order="F")
    return 0.5 * (P + P.T)


@dataclass(frozen=True)
class FsImpedanceParams:
    #: keys of an earlier release, refused naming the new one
    RENAMED: ClassVar[dict[str, str]] = {"k_p": "kp", "k_d": "kd", "M_r": "M_d", "B_r": "D_d",
                                         "K_r": "K_d"}
    M_d: tuple[float, ...] = spec(REQUIRED, "target inertia M_d (seed 003: M_r), diagonal",
                                  unit="kg (kg·m²)",
                                  low=0.0, strict_low=True, size=AXES, symbol="M_r, seed 003 (17)")
    D_d: tuple[float, ...] = spec(REQUIRED, "target damping D_d (seed 003: B_r), diagonal",
                                  unit="N·s/m",
                                  low=0.0, size=AXES, symbol="B_r, seed 003 (17)")
    K_d: tuple[float, ...] = spec(REQUIRED, "target stiffness K_d (seed 003: K_r), diagonal",
                                  unit="N/m",
                                  low=0.0, size=AXES, symbol="K_r, seed 003 (17)")
    kp: float = spec(REQUIRED, "reference-model stiffness k_p", unit="1/s²", low=0.0,
                     strict_low=True, symbol="k_p, seed 003 (20)")
    kd: float = spec(REQUIRED, "reference-model damping k_d", unit="1/s", low=0.0,
                     strict_low=True, symbol="k_d, seed 003 (20)")
    harmonics: int = spec(REQUIRED, "Fourier harmonics N (seed 003: 5 terms = N 2)", low=0)
    omega_f: float = spec(REQUIRED, "Fourier base frequency ω_f", unit="rad/s", low=0.0,
                          symbol="ω_f, seed 003")
    gamma: float = spec(REQUIRED, "adaptation gain Γ = γ I", low=0.0, symbol="γ, seed 003")
    Q: tuple[float, ...] = spec(REQUIRED, "diag of the Lyapunov Q of eq. (34)", low=0.0,
                                strict_low=True, size=2)
    sigma: float = spec(REQUIRED, "σ-modification (seed 003: zero)", low=0.0)
    W0: float = spec(REQUIRED, "initial value of every Fourier weight (seed 003: zero)")
    dx_r0: tuple[float, ...] = spec(REQUIRED, "initial target-impedance rate ẋ_r(0)",
                                    unit="m/s, rad/s", size=AXES)
    output: str = spec("voltage", "what it commands: voltage, v = J_aᵀ u (seed 003's motor "
                       "voltages), or effort, τ = J_aᵀ u + ĝ(q) - k_q q̇ (a torque-driven arm)",
                       choices=("voltage", "effort"))
    k_q: float = spec(0.0, "joint damping k_q of the effort form", unit="N·m·s/rad", low=0.0)


class FsImpedance(ControlLaw):
    kind = "fs_impedance"
    Params = FsImpedanceParams
    model_type = Model
    reads = frozenset({"wrench"})
    param_layout = FS_IMPEDANCE

    def __init__(self, params: FsImpedanceParams, joint_names, period_s, section="law",
                 model=None):
        super().__init__(params, joint_names, period_s, section, model)
        p = params
        kinematics = type(model).task_kinematics_kernel
        if kinematics is None:
            raise ParameterError("nominal.kind", f"law '{self.kind}' needs a nominal model with "
                                 f"a tool frame (puma560, urdf), got '{model.kind}'")
        if self.n < AXES or model.n != self.n:
            raise ParameterError("joint_names", f"the law needs at least {AXES} joints for the "
                                 f"{AXES} task axes, as many as the nominal model's "
                                 f"({model.n}); got {self.n}")
        dynamics = type(model).inverse_dynamics_kernel
        if p.output == "effort" and dynamics is None:
            raise ParameterError(f"{section}.output", f"the effort form adds ĝ(q): the nominal "
                                 f"'{model.kind}' model has no compiled inverse dynamics")
        self.output = p.output
        self.step_kernel = bind([fs_impedance_step], {
            "kinematics": kinematics,
            "inverse_dynamics": dynamics or no_inverse_dynamics}).fs_impedance_step
        P = lyapunov_2x2(p.kp, p.kd, tuple(p.Q))
        self.terms = 1 + 2 * p.harmonics
        self.state_layout = StateLayout(
            StateField("started", 1, "0 before the first sample, then 1"),
            StateField("x_r", AXES, "the target impedance's x_r (m, rad), x_d(0) at the first "
                                    "sample"),
            StateField("dx_r", AXES, "its rate ẋ_r (m/s, rad/s)"),
            StateField("W", AXES * self.terms, "Ŵ, the Fourier-series weights, axis-major "
                                                "(terms per axis)"))
        self.work_size = fs_work_size(self.n, self.terms, model.work_size)
        self._packed = FS_IMPEDANCE.pack(
            Ts=period_s, kp=p.kp, kd=p.kd, omega_f=p.omega_f,
            Gamma=p.gamma, P12=P[0, 1], P22=P[1, 1], sigma=p.sigma, harmonics=p.harmonics,
            M_d=p.M_d, D_d=p.D_d, K_d=p.K_d, effort=float(p.output == "effort"), k_q=p.k_q,
            model=model.pack())
        self.scalar_signal_names = (
            tuple(f"{s}.{a}" for s in ("x_r", "x_err") for a in TASK_COORDINATES)
            + tuple(f"W.{a}.{k}" for a in TASK_COORDINATES for k in range(self.terms))
            + ("W_norm",))

    def initial_state(self) -> np.ndarray:
        """ẋ_r(0) and every weight Ŵ(0) from the parameters; x_r is set to x_d(0) at the first
        sample."""
        return self.state_layout.pack(dx_r=self.params.dx_r0, W=float(self.params.W0))
