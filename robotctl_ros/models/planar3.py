"""3-DOF planar RRR arm in a vertical plane (seed 001, chapter 3).

θ1 from the +x axis, θ2, θ3 relative; y up, gravity along -y. Link i: length L_i, mass m_i,
centroid lc_i from its proximal joint, inertia I_i about its centroid.

Kinematics (eqs. 3.8-3.22): DH rows (θ_i, d=0, a=L_i, α=0);
    X = L1 c1 + L2 c12 + L3 c123,  Y = L1 s1 + L2 s12 + L3 s123,  φ = θ1 + θ2 + θ3,
    det J = L1 L2 sin θ2: singular at θ2 = 0 or π (the elbow; the seed's "third" is a slip).
Dynamics (eqs. 3.33-3.42, docs/models/scara_and_planar.md B.1): M(θ) θ̈ + C(θ, θ̇) θ̇ + G(θ) = τ with
    a = L1(m2 lc2 + m3 L2), b = m3 lc3 L1, c = m3 lc3 L2,
    β1 = ΣI + m1 lc1² + m2(L1² + lc2²) + m3(L1² + L2² + lc3²), β2 = I2 + I3 + m2 lc2² +
    m3(L2² + lc3²), β3 = I3 + m3 lc3², γ1 = g(m1 lc1 + (m2 + m3) L1), γ2 = g(m2 lc2 + m3 L2),
    γ3 = g m3 lc3; M, C (Christoffel form) and G as written out in the methods below.
Units: m, kg, kg·m², rad, N·m.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robotctl_ros.errors import RobotctlError
from robotctl_ros.kernels.rigid import (
    PLANAR3_MODEL,
    planar3_forward_dynamics,
    planar3_inverse_dynamics,
)
from robotctl_ros.models.base import Model
from robotctl_ros.params import REQUIRED, spec


class KinematicsError(RobotctlError, ValueError):
    """A pose is unreachable or a configuration singular; the message names it."""


@dataclass(frozen=True)
class Planar3Params:
    """Table 3.2 of seed 001 (all RECOVERED)."""

    L: tuple[float, ...] = spec(REQUIRED, "link lengths L1..L3", unit="m", low=0.0,
                                strict_low=True, size=3)
    m: tuple[float, ...] = spec(REQUIRED, "link masses m1..m3", unit="kg", low=0.0,
                                strict_low=True, size=3)
    lc: tuple[float, ...] = spec(REQUIRED, "centroid distances lc1..lc3 from the proximal "
                                 "joint", unit="m", low=0.0, size=3)
    I: tuple[float, ...] = spec(REQUIRED, "link inertias about the centroid", unit="kg·m^2",
                                low=0.0, size=3)
    g: float = spec(REQUIRED, "gravity acceleration (along -y)", unit="m/s^2", low=0.0)


def dh(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Denavit-Hartenberg homogeneous transform A_i (eq. 3.8)."""
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                     [0.0, sa, ca, d], [0.0, 0.0, 0.0, 1.0]])


class Planar3Model(Model):
    """Kinematics and dynamics of the planar RRR arm (pure numpy)."""

    kind = "planar3"
    param_layout = PLANAR3_MODEL
    inverse_dynamics_kernel = staticmethod(planar3_inverse_dynamics)

    n = 3
    Params = Planar3Params

    def __init__(self, p: Planar3Params):
        self.p = p
        L1, L2, L3 = p.L
        m1, m2, m3 = p.m
        c1, c2, c3 = p.lc
        self._a = L1 * (m2 * c2 + m3 * L2)
        self._b = m3 * c3 * L1
        self._c = m3 * c3 * L2
        self._beta = (sum(p.I) + m1 * c1**2 + m2 * (L1**2 + c2**2) + m3 * (L1**2 + L2**2 + c3**2),
                      p.I[1] + p.I[2] + m2 * c2**2 + m3 * (L2**2 + c3**2),
                      p.I[2] + m3 * c3**2)
        self._gamma = (p.g * (m1 * c1 + (m2 + m3) * L1), p.g * (m2 * c2 + m3 * L2),
                       p.g * m3 * c3)

    # -- kinematics -------------------------------------------------------------------------
    def dh_chain(self, th: np.ndarray) -> np.ndarray:
        """T_03 = A1 A2 A3 (eq. 3.10)."""
        T = np.eye(4)
        for theta, a in zip(th, self.p.L, strict=True):
            T = T @ dh(theta, 0.0, a, 0.0)
        return T

    def joint_points(self, th: np.ndarray) -> np.ndarray:
        """Origins of DH frames 0..3 (4, 3) [m]: the joints and the end effector (the last
        point is forward_kinematics' (X, Y))."""
        T, out = np.eye(4), [np.zeros(3)]
        for theta, a in zip(th, self.p.L, strict=True):
            T = T @ dh(theta, 0.0, a, 0.0)
            out.append(T[:3, 3].copy())
        return np.array(out)

    def forward_kinematics(self, th: np.ndarray) -> np.ndarray:
        """(X, Y, φ) of the end effector [m, m, rad] (eqs. 3.11, 3.12, 3.16)."""
        L1, L2, L3 = self.p.L
        a1, a12, a123 = th[0], th[0] + th[1], th[0] + th[1] + th[2]
        return np.array([L1 * math.cos(a1) + L2 * math.cos(a12) + L3 * math.cos(a123),
                         L1 * math.sin(a1) + L2 * math.sin(a12) + L3 * math.sin(a123), a123])

    def jacobian(self, th: np.ndarray) -> np.ndarray:
        """J(θ) = ∂(X, Y, φ)/∂θ (eqs. 3.13-3.15)."""
        L1, L2, L3 = self.p.L
        a1, a12, a123 = th[0], th[0] + th[1], th[0] + th[1] + th[2]
        s3, c3 = L3 * math.sin(a123), L3 * math.cos(a123)
        s2, c2 = L2 * math.sin(a12) + s3, L2 * math.cos(a12) + c3
        s1, c1 = L1 * math.sin(a1) + s2, L1 * math.cos(a1) + c2
        return np.array([[-s1, -s2, -s3], [c1, c2, c3], [1.0, 1.0, 1.0]])

    def jacobian_dot(self, th: np.ndarray, dth: np.ndarray) -> np.ndarray:
        """J̇(θ, θ̇), for task accelerations ẍ = J θ̈ + J̇ θ̇."""
        L1, L2, L3 = self.p.L
        a = np.cumsum(th)
        w = np.cumsum(dth)
        cx = np.array([L1 * math.cos(a[0]) * w[0], L2 * math.cos(a[1]) * w[1],
                       L3 * math.cos(a[2]) * w[2]])
        sx = np.array([L1 * math.sin(a[0]) * w[0], L2 * math.sin(a[1]) * w[1],
                       L3 * math.sin(a[2]) * w[2]])
        # column j sums the links j..3
        rows_x = -np.cumsum(cx[::-1])[::-1]
        rows_y = -np.cumsum(sx[::-1])[::-1]
        return np.array([rows_x, rows_y, np.zeros(3)])

    def det_jacobian(self, th: np.ndarray) -> float:
        """det J = L1 L2 sin θ2."""
        return self.p.L[0] * self.p.L[1] * math.sin(th[1])

    def check_regular(self, th: np.ndarray, tol: float = 1e-6) -> None:
        """Raise :class:`KinematicsError` at (or within ``tol`` of) a singular configuration."""
        if abs(math.sin(th[1])) < tol:
            raise KinematicsError(f"configuration θ = {np.round(th, 6).tolist()} rad is singular "
                                  f"(elbow θ2 = {th[1]:.6f} rad at 0 or π: det J = "
                                  f"{self.det_jacobian(th):.3g})")

    def inverse_kinematics(self, pose: np.ndarray, elbow: int = 1) -> np.ndarray:
        """θ reaching (X, Y, φ) on the ``elbow`` branch (+1: θ2 ∈ [0, π], -1: θ2 ∈ [-π, 0]),
        geometric method (eqs. 3.17-3.22). Unreachable poses raise :class:`KinematicsError`."""
        if elbow not in (1, -1):
            raise ValueError(f"elbow must be +1 or -1, got {elbow}")
        X, Y, phi = pose
        L1, L2, L3 = self.p.L
        xw, yw = X - L3 * math.cos(phi), Y - L3 * math.sin(phi)
        c2 = (xw * xw + yw * yw - L1 * L1 - L2 * L2) / (2.0 * L1 * L2)
        if not -1.0 <= c2 <= 1.0:
            raise KinematicsError(
                f"pose (X, Y, φ) = ({X:.6g} m, {Y:.6g} m, {phi:.6g} rad) is unreachable: wrist "
                f"point at {math.hypot(xw, yw):.6g} m, reach is {abs(L1 - L2):.6g} .. "
                f"{L1 + L2:.6g} m")
        t2 = math.atan2(elbow * math.sqrt(1.0 - c2 * c2), c2)
        t1 = math.atan2(yw, xw) - math.atan2(L2 * math.sin(t2), L1 + L2 * math.cos(t2))
        return np.array([t1, t2, phi - t1 - t2])

    # -- dynamics ---------------------------------------------------------------------------
    def mass_matrix(self, th: np.ndarray) -> np.ndarray:
        a, b, c = self._a, self._b, self._c
        b1, b2, b3 = self._beta
        c2, c3, c23 = math.cos(th[1]), math.cos(th[2]), math.cos(th[1] + th[2])
        m12 = b2 + a * c2 + b * c23 + 2 * c * c3
        m13 = b3 + b * c23 + c * c3
        m23 = b3 + c * c3
        return np.array([[b1 + 2 * a * c2 + 2 * b * c23 + 2 * c * c3, m12, m13],
                         [m12, b2 + 2 * c * c3, m23], [m13, m23, b3]])

    def coriolis_matrix(self, th: np.ndarray, dth: np.ndarray) -> np.ndarray:
        s2, s3, s23 = math.sin(th[1]), math.sin(th[2]), math.sin(th[1] + th[2])
        A = self._a * s2 + self._b * s23
        B = self._b * s23 + self._c * s3
        S = self._c * s3
        d1, d2, d3 = dth
        return np.array([[-A * d2 - B * d3, -A * (d1 + d2) - B * d3, -B * (d1 + d2 + d3)],
                         [A * d1 - S * d3, -S * d3, -S * (d1 + d2 + d3)],
                         [B * d1 + S * d2, S * (d1 + d2), 0.0]])

    def gravity(self, th: np.ndarray) -> np.ndarray:
        g1, g2, g3 = self._gamma
        c1, c12, c123 = math.cos(th[0]), math.cos(th[0] + th[1]), math.cos(th[0] + th[1] + th[2])
        return np.array([g1 * c1 + g2 * c12 + g3 * c123, g2 * c12 + g3 * c123, g3 * c123])

    def pack(self) -> np.ndarray:
        """The kernels' model parameters (:mod:`robotctl_ros.kernels.rigid`)."""
        return PLANAR3_MODEL.pack(a=self._a, b=self._b, c=self._c, beta=self._beta,
                                  gamma=self._gamma)

    def forward_dynamics(self, th: np.ndarray, dth: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """θ̈ = M⁻¹ (τ - C θ̇ - G) (kernel ``planar3_forward_dynamics``)."""
        ddth = np.empty(3)
        planar3_forward_dynamics(self.pack(), np.asarray(th, float), 0, np.asarray(dth, float),
                                 0, np.asarray(tau, float), 0, ddth, 0)
        return ddth

    def energy(self, th: np.ndarray, dth: np.ndarray) -> float:
        """½ θ̇ᵀ M θ̇ + γ1 s1 + γ2 s12 + γ3 s123 [J]."""
        g1, g2, g3 = self._gamma
        pot = g1 * math.sin(th[0]) + g2 * math.sin(th[0] + th[1]) + \
            g3 * math.sin(th[0] + th[1] + th[2])
        return float(0.5 * dth @ self.mass_matrix(th) @ dth + pot)
