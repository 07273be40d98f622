"""Assumed modes of a clamped Euler-Bernoulli beam carrying a tip mass and a tip rotary inertia
(the one implementation behind the single flexible link, seed 002, and the links of the two-link
flexible arm, seed 000 b; docs/models/flexible_arms.md A.1.5 and B.1.2).

Clamped at x = 0 (φ(0) = φ'(0) = 0), so φ = A(cosh βx - cos βx) + B(sinh βx - sin βx); written
    φ_i(x) = C_i [cosh β_i x - cos β_i x - σ_i (sinh β_i x - sin β_i x)].
Tip at x = L with mass M_L and inertia J_L, ω² = β⁴ EI/ρ:
    EI φ''(L) - J_L ω² φ'(L) = 0,   EI φ'''(L) + M_L ω² φ(L) = 0,
each linear in σ (a_k - σ b_k = 0); the frequency equation is a_1 b_2 - a_2 b_1 = 0 in λ = βL
(for J_L = 0 it is 1 + cos λ cosh λ + μλ(cos λ sinh λ - sin λ cosh λ) = 0, μ = M_L/(ρL)).
Normalisation: ∫ρ φ_i φ_j dx + M_L φ_i(L) φ_j(L) + J_L φ_i'(L) φ_j'(L) = m_norm δ_ij, and then
∫EI φ_i'' φ_j'' dx = m_norm ω_i² δ_ij (the modal stiffness).
Units: m, kg, kg·m², N·m², kg/m; φ in m per unit of modal coordinate.
"""
from __future__ import annotations

import math

import numpy as np


def _factors(lam: float, m_hat: float, j_hat: float) -> tuple[float, float, float, float]:
    """(a1, b1, a2, b2) of the two tip conditions at λ, each divided by cosh λ (bounded);
    m_hat = M_L/(ρL), j_hat = J_L/(ρL³)."""
    ch, c, sh, sn = 1.0, math.cos(lam) / math.cosh(lam), math.tanh(lam), \
        math.sin(lam) / math.cosh(lam)
    j3, m1 = j_hat * lam**3, m_hat * lam
    return ((ch + c) - j3 * (sh + sn), (sh + sn) - j3 * (ch - c),
            (sh - sn) + m1 * (ch - c), (ch + c) + m1 * (sh - sn))


def frequency_equation(lam: float, m_hat: float, j_hat: float) -> float:
    """a1 b2 - a2 b1 at λ (divided by cosh² λ): zero at the eigenvalues λ_i = β_i L."""
    a1, b1, a2, b2 = _factors(lam, m_hat, j_hat)
    return a1 * b2 - a2 * b1


def eigenvalues(m_hat: float, j_hat: float, count: int) -> np.ndarray:
    """The first ``count`` positive roots λ_i of :func:`frequency_equation` (scan + bisection)."""
    roots, step, a = [], 0.01, 1e-6
    fa = frequency_equation(a, m_hat, j_hat)
    while len(roots) < count:
        b = a + step
        fb = frequency_equation(b, m_hat, j_hat)
        if fa * fb < 0:
            lo, hi, flo = a, b, fa
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                fm = frequency_equation(mid, m_hat, j_hat)
                if flo * fm <= 0:
                    hi = mid
                else:
                    lo, flo = mid, fm
            roots.append(0.5 * (lo + hi))
        a, fa = b, fb
    return np.array(roots)


class ClampedBeamModes:
    """The first ``count`` modes of a clamped beam with tip mass ``M_L`` [kg] and tip inertia
    ``J_L`` [kg·m²], normalised to the generalised mass ``m_norm`` [kg]."""

    QUADRATURE_NODES = 96

    def __init__(self, EI: float, rho: float, L: float, M_L: float, J_L: float, count: int,
                 m_norm: float = 1.0):
        self.EI, self.rho, self.L, self.M_L, self.J_L = EI, rho, L, M_L, J_L
        self.count, self.m_norm = count, m_norm
        m_hat, j_hat = M_L / (rho * L), J_L / (rho * L**3)
        self.lam = eigenvalues(m_hat, j_hat, count)
        self.beta = self.lam / L
        self.omega = self.beta**2 * math.sqrt(EI / rho)          # [rad/s]
        sigma = []
        for lam in self.lam:
            a1, b1, a2, b2 = _factors(float(lam), m_hat, j_hat)
            sigma.append(a1 / b1 if abs(b1) > abs(b2) else a2 / b2)
        self.sigma = np.array(sigma)
        nodes, weights = np.polynomial.legendre.leggauss(self.QUADRATURE_NODES)
        self.x_quad = 0.5 * L * (nodes + 1.0)
        self.w_quad = 0.5 * L * weights
        ones = np.ones(count)
        raw = self._shape(self.x_quad, ones)
        tip, slope = (self._shape(np.array([L]), ones, d)[:, 0] for d in (0, 1))
        self.C = np.sqrt(m_norm / ((rho * raw**2) @ self.w_quad + M_L * tip**2
                                   + J_L * slope**2))
        self.phi_tip = tip * self.C                              # φ_i(L)
        self.dphi_tip = slope * self.C                           # φ_i'(L) [1/m]
        phi = raw * self.C[:, None]
        self.beam_mass = rho * (phi * self.w_quad) @ phi.T       # ∫ρ φ_i φ_j dx [kg]
        self.v = rho * phi @ self.w_quad                         # ∫ρ φ_i dx [kg]
        self.w = rho * (phi * self.x_quad) @ self.w_quad         # ∫ρ x φ_i dx [kg·m]
        self.stiffness = m_norm * self.omega**2                  # ∫EI φ_i''² dx [N/m]

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.omega / (2.0 * math.pi)

    def _shape(self, x: np.ndarray, C: np.ndarray, derivative: int = 0) -> np.ndarray:
        """C_i times the (derivative of the) raw mode shape at x, shape (count, len(x))."""
        bx = self.beta[:, None] * x[None, :]
        s = self.sigma[:, None]
        b = self.beta[:, None] ** derivative
        ch, c, sh, sn = np.cosh(bx), np.cos(bx), np.sinh(bx), np.sin(bx)
        forms = {0: (ch - c - s * (sh - sn)), 1: (sh + sn - s * (ch - c)),
                 2: (ch + c - s * (sh + sn)), 3: (sh - sn - s * (ch + c))}
        return C[:, None] * b * forms[derivative]

    def shapes(self, x, derivative: int = 0) -> np.ndarray:
        """φ_i^(derivative)(x), the normalised shapes, (count, len(x)) [m^-derivative]."""
        return self._shape(np.asarray(x, dtype=float), self.C, derivative)
