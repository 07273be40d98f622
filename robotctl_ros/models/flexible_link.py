"""Single flexible link clamped to a rotating hub, with a tip point mass: Euler-Bernoulli beam,
assumed modes (seed 002; docs/models/flexible_arms.md, A.1.3-A.1.6).

Modes (:mod:`robotctl_ros.models.beam_modes`): clamped + tip mass m, no tip inertia,
mass-orthonormal: ∫ρ φ_i φ_j dx + m φ_i(L) φ_j(L) = δ_ij (then ∫EI φ_i'' φ_j'' dx = ω_i² δ_ij).
Reduced model, x1 = [θ, q_1..q_N] (eq. 11-12): M(x1) ẍ1 + V(x1, x2) x2 + F(x2) + K(x1) = [τ, 0..]
    M = [[J_t + Σq², hᵀ], [h, I]],  J_t = I_h + ρL³/3 + mL²,  h_i = ∫ρ x φ_i dx + m L φ_i(L)
    V = [[Σ q_i q̇_i, θ̇ qᵀ], [-θ̇ q, 0]] (Christoffel form),  F = [b θ̇; D_q q̇],
    D_q = γ0 ∫ρ φ_i φ_j dx + γ1 diag(ω²),  K = [0; diag(ω²) q].
Units: m, kg, N·m², kg/m, kg·m², rad; q_i in kg^½·m (w = φ·q in m).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robotctl_ros.kernels.absmc import regressor as regressor_kernel
from robotctl_ros.kernels.flexible import FLEXIBLE_LINK_MODEL, accelerations
from robotctl_ros.models.base import Model
from robotctl_ros.models.beam_modes import ClampedBeamModes
from robotctl_ros.params import REQUIRED, ParameterError, spec


@dataclass(frozen=True)
class FlexibleLinkParams:
    EI: float = spec(REQUIRED, "flexural rigidity", unit="N·m^2", low=0.0, strict_low=True)
    rho: float = spec(REQUIRED, "linear density ρ", unit="kg/m", low=0.0, strict_low=True)
    L: float = spec(REQUIRED, "link length", unit="m", low=0.0, strict_low=True)
    m_tip: float = spec(REQUIRED, "tip point mass m", unit="kg", low=0.0)
    I_h: float = spec(REQUIRED, "hub inertia", unit="kg·m^2", low=0.0, strict_low=True)
    gamma0: float = spec(REQUIRED, "mass-proportional (external) damping factor γ0",
                         unit="1/s", low=0.0)
    gamma1: float = spec(REQUIRED, "stiffness-proportional (internal) damping factor γ1",
                         unit="s", low=0.0)
    b: float = spec(REQUIRED, "hub viscous friction", unit="N·m·s/rad", low=0.0)
    modes: int = spec(REQUIRED, "number of assumed modes N", low=1, high=6)


class FlexibleLinkModel(Model):
    """Assumed-modes model of the flexible link (pure numpy); state x = [θ, q, θ̇, q̇]."""

    param_layout = FLEXIBLE_LINK_MODEL

    def __init__(self, p: FlexibleLinkParams):
        self.p = p
        self.n_modes = p.modes
        self.n = 1 + p.modes
        self.modes = ClampedBeamModes(p.EI, p.rho, p.L, p.m_tip, 0.0, p.modes)
        self.lam, self.beta, self.omega = self.modes.lam, self.modes.beta, self.modes.omega
        self.sigma, self.C, self.phi_tip = self.modes.sigma, self.modes.C, self.modes.phi_tip
        self.beam_mass = self.modes.beam_mass                     # ∫ρ φ_i φ_j dx
        self.h = self.modes.w + p.m_tip * p.L * self.phi_tip      # ∫ρ x φ_i dx + m L φ_i(L)
        self.J_t = p.I_h + p.rho * p.L**3 / 3.0 + p.m_tip * p.L**2
        self.D_q = p.gamma0 * self.beam_mass + p.gamma1 * np.diag(self.omega**2)
        self._k = self.omega**2
        self._hh = float(self.h @ self.h)
        self._packed = FLEXIBLE_LINK_MODEL.pack(J_t=self.J_t, b=p.b, hh=self._hh, h=self.h,
                                                D_q=self.D_q, omega2=self._k)

    def mode_shapes(self, x: np.ndarray, derivative: int = 0) -> np.ndarray:
        """φ_i^(derivative)(x), the normalised shapes, (modes, len(x)) [kg^-½ · m^-derivative]."""
        return self.modes.shapes(x, derivative)

    def tip_deflection(self, q: np.ndarray) -> float:
        """w(L, t) = Σ φ_i(L) q_i [m]."""
        return float(self.phi_tip @ q)

    def beam_points(self, x1: np.ndarray, samples: int = 21) -> np.ndarray:
        """The deflected beam at x1 = [θ, q1..] (samples, 3) [m]: the point at x along the link
        is x·t + w(x)·n, with t, n the hub frame's axes (eq. 1); the last is the tip."""
        xs = np.linspace(0.0, self.p.L, samples)
        w = self.mode_shapes(xs).T @ np.asarray(x1[1:], dtype=float)
        c, s = math.cos(x1[0]), math.sin(x1[0])
        return np.column_stack([xs * c - w * s, xs * s + w * c, np.zeros(samples)])

    def mass_matrix(self, x1: np.ndarray) -> np.ndarray:
        q = x1[1:]
        M = np.eye(self.n)
        M[0, 0] = self.J_t + q @ q
        M[0, 1:] = M[1:, 0] = self.h
        return M

    def coriolis_matrix(self, x1: np.ndarray, x2: np.ndarray) -> np.ndarray:
        q, dth, dq = x1[1:], x2[0], x2[1:]
        V = np.zeros((self.n, self.n))
        V[0, 0] = q @ dq
        V[0, 1:] = dth * q
        V[1:, 0] = -dth * q
        return V

    def damping(self, x2: np.ndarray) -> np.ndarray:
        """F(x2) = [b θ̇; D_q q̇]."""
        out = np.empty(self.n)
        out[0] = self.p.b * x2[0]
        out[1:] = self.D_q @ x2[1:]
        return out

    def stiffness(self, x1: np.ndarray) -> np.ndarray:
        """K(x1) = [0; ω² q]."""
        out = np.zeros(self.n)
        out[1:] = self._k * x1[1:]
        return out

    def pack(self) -> np.ndarray:
        """The kernels' model parameters (:mod:`robotctl_ros.kernels.flexible`)."""
        return self._packed

    def forward_dynamics(self, x1: np.ndarray, x2: np.ndarray, tau: float) -> np.ndarray:
        """ẍ1 = M⁻¹ ([τ, 0..] - V x2 - F - K) (eq. 12): with r = [τ, 0..] - V x2 - F - K,

            θ̈ = (r_θ - hᵀ r_q) / (J_t + qᵀq - hᵀh),   q̈ = r_q - h θ̈

        (the Schur complement of M's identity block: exact, no inverse; J_t + qᵀq - hᵀh > I_h for
        every q, so M is positive definite everywhere, docs/models/flexible_arms.md A.5.2); kernel
        ``accelerations``."""
        out = np.empty(self.n)
        accelerations(self._packed, 0, np.asarray(x1, float), 0, np.asarray(x2, float), 0,
                      float(tau), out, 0)
        return out

    def parameters(self) -> np.ndarray:
        """The true ϑ of eq. (13) for this model, named by :func:`parameter_names` (μ_q = 1
        under the mass-orthonormal modes)."""
        N = self.n_modes
        d = [self.D_q[i, j] for i in range(N) for j in range(i, N)]
        return np.concatenate([[self.J_t], self.h, [1.0, self.p.b], d, self._k])

    def energy(self, x1: np.ndarray, x2: np.ndarray) -> float:
        """½ x2ᵀ M x2 + ½ Σ ω_i² q_i² [J]."""
        q = x1[1:]
        return float(0.5 * x2 @ self.mass_matrix(x1) @ x2 + 0.5 * (self._k * q) @ q)


def parameter_names(modes: int) -> tuple[str, ...]:
    """Names of ϑ = [J_t, h_i, μ_q, b, d_ij (i <= j), k_i] (docs/models/flexible_arms.md A.3.2: μ_q
    is the modal mass, k_i = μ_q ω_i², d_ij the modal damping)."""
    N = modes
    return (("J_t",) + tuple(f"h{i + 1}" for i in range(N)) + ("mu_q", "b")
            + tuple(f"d{i + 1}{j + 1}" for i in range(N) for j in range(i, N))
            + tuple(f"k{i + 1}" for i in range(N)))


def regressor(x1: np.ndarray, x2: np.ndarray, a: np.ndarray, v: np.ndarray) -> np.ndarray:
    """W(x1, x2, a, v) with M(x1) a + V(x1, x2) v + F(x2) + K(x1) = W ϑ exactly (eq. 13; explicit W
    of docs/models/flexible_arms.md A.3.2, here for any number of modes N = len(x1) - 1), shape (1
    + N, len(ϑ)), columns [J_t, h_i, μ_q, b, d_ij (i <= j), k_i]. Needs only the model's
    structure, none of its values (kernel ``robotctl_ros.kernels.absmc.regressor``)."""
    N = len(x1) - 1
    W = np.empty((1 + N, len(parameter_names(N))))
    regressor_kernel(*(np.asarray(z, float) for z in (x1, x2, a, v)), W)
    return W


def check_modes_resolved(model: FlexibleLinkModel, period_s: float, substeps: int,
                         key: str = "substeps") -> None:
    """RK4 is stable for |λ h| ≲ 2.8; refuse an internal step too coarse for the stiffest
    free-hub mode (raise naming ``key``)."""
    M0 = model.mass_matrix(np.zeros(model.n))
    K0 = np.diag(np.concatenate([[0.0], model._k]))
    D0 = np.diag(np.concatenate([[model.p.b], np.zeros(model.n_modes)]))
    D0[1:, 1:] = model.D_q
    Minv = np.linalg.inv(M0)
    A = np.block([[np.zeros((model.n, model.n)), np.eye(model.n)], [-Minv @ K0, -Minv @ D0]])
    fastest = np.abs(np.linalg.eigvals(A)).max()
    h = period_s / substeps
    if fastest * h > 2.0:
        raise ParameterError(key, f"RK4 step {h:.3g} s is too coarse for the fastest mode "
                             f"(|λ| = {fastest:.1f} 1/s): need h·|λ| <= 2, i.e. substeps >= "
                             f"{math.ceil(fastest * period_s / 2.0)}")
