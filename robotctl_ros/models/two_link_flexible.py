"""Two-link planar flexible arm (seed 000 b, docs/models/flexible_arms.md B.1): the De Luca and
Siciliano lightweight arm, horizontal plane (g = 0), each link an Euler-Bernoulli beam with
clamped-mass assumed modes (:class:`robotctl_ros.models.beam_modes.ClampedBeamModes`).

Coordinates φ = [θ; e], θ = [θ1, θ2] [rad], e = [δ11..δ1m, δ21..δ2m] (modal amplitudes; the
deflection of link i is w_i(x) = Σ_j φ_ij(x) δ_ij [m]). Kinematics (B.1.2):
    point x of link 1:  p = R(θ1) [x, w1(x)]
    link-2 angle:       α2 = θ1 + θ2 + w1'(l1)
    point x of link 2:  p = p1(l1) + R(α2) [x, w2(x)];   end effector x_ee = p2(l2) (payload)
Dynamics, eq. (6): M(φ) φ̈ + C(φ, φ̇) φ̇ + D φ̇ + K φ = [τ; 0] + Jᵀ F.
The kinetic energy is integrated over each beam by Gauss quadrature, so the arm is a set of point
masses m_k at p_k(φ) (beam elements, hub 2, payload) plus hub/payload rotors I_r spinning at
a_rᵀ φ̇ and the reflected motor rotors J_m on θ̇:
    M = Σ m_k J_kᵀ J_k + Σ I_r a_r a_rᵀ + diag(J_m, 0),   C = Σ m_k J_kᵀ J̇_k   (J_k = ∂p_k/∂φ),
the Lagrangian of that set exactly: C φ̇ holds the Coriolis/centrifugal forces and Ṁ - 2C is
skew-symmetric by construction (no closed-form coefficients copied). K = diag(0, 0, m_i ω_ij²),
D = diag(b1, b2, 2 ζ m_i ω_ij). Units: m, kg, kg·m², N·m², N·m, N.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from robotctl_ros.kernels import as_f64
from robotctl_ros.kernels import two_link as kernels
from robotctl_ros.models.base import Model
from robotctl_ros.models.beam_modes import ClampedBeamModes
from robotctl_ros.params import REQUIRED, spec

QUADRATURE_NODES = 16  # per link; the modal mass block is then exact to ~1e-13


@dataclass(frozen=True)
class TwoLinkFlexibleParams:
    rho: tuple[float, ...] = spec(REQUIRED, "linear densities ρ1, ρ2", unit="kg/m", low=0.0,
                                  strict_low=True, size=2)
    l: tuple[float, ...] = spec(REQUIRED, "link lengths l1, l2", unit="m", low=0.0,
                                strict_low=True, size=2)
    EI: tuple[float, ...] = spec(REQUIRED, "flexural rigidities EI1, EI2", unit="N·m^2",
                                 low=0.0, strict_low=True, size=2)
    m_h2: float = spec(REQUIRED, "mass of the joint-2 hub (at the elbow)", unit="kg", low=0.0)
    m_p: float = spec(REQUIRED, "payload mass (at the tip of link 2)", unit="kg", low=0.0)
    J_h: tuple[float, ...] = spec(REQUIRED, "hub inertias J_h1, J_h2", unit="kg·m^2", low=0.0,
                                  strict_low=True, size=2)
    J_p: float = spec(REQUIRED, "payload inertia", unit="kg·m^2", low=0.0)
    J_m: tuple[float, ...] = spec((0.0, 0.0), "reflected motor-rotor inertias on the joint "
                                  "coordinates θ1, θ2 (N² J_rotor; 0: direct drive, the public "
                                  "values); the clamped-mass modes (joints locked) do not "
                                  "depend on them", unit="kg·m^2", low=0.0, size=2)
    modes: int = spec(REQUIRED, "assumed modes per link m_i", low=1, high=4)
    zeta: float = spec(REQUIRED, "modal damping ratio ζ of every mode", low=0.0, high=1.0)
    b: tuple[float, ...] = spec((0.0, 0.0), "joint viscous friction b1, b2",
                                unit="N·m·s/rad", low=0.0, size=2)


class Kinematics(NamedTuple):
    """Mass points at φ: positions (K, 2) [m], Jacobians J and J̇ (K, 2, N)."""

    p: np.ndarray
    J: np.ndarray
    Jdot: np.ndarray


class TwoLinkFlexibleModel(Model):
    """Kinematics and dynamics of the two-link flexible arm, N = 2 + 2m: the mode shapes and
    mass points are set up here, the equations run as kernels."""

    kind = "two_link_flexible"
    param_layout = kernels.TWO_LINK_MODEL

    Params = TwoLinkFlexibleParams
    TASK = ("tip_x", "tip_y")

    def __init__(self, p: TwoLinkFlexibleParams):
        self.p = p
        m = p.modes
        self.n_modes = 2 * m
        self.n = 2 + 2 * m
        (rho1, rho2), (l1, l2) = p.rho, p.l
        m1, m2 = rho1 * l1, rho2 * l2
        # clamped-mass modes (B.1.2): link 1 carries all of link 2 at its tip
        self.link1 = ClampedBeamModes(p.EI[0], rho1, l1, m2 + p.m_h2 + p.m_p,
                                      m2 * l2**2 / 3 + p.J_h[1] + p.J_p + p.m_p * l2**2, m, m1)
        self.link2 = ClampedBeamModes(p.EI[1], rho2, l2, p.m_p, p.J_p, m, m2)
        self.omega = np.concatenate([self.link1.omega, self.link2.omega])   # [rad/s]
        m_norm = np.repeat([m1, m2], m)
        self.K = np.diag(np.concatenate([[0.0, 0.0], m_norm * self.omega**2]))
        self.D = np.diag(np.concatenate([p.b, 2.0 * p.zeta * m_norm * self.omega]))
        nodes, weights = np.polynomial.legendre.leggauss(QUADRATURE_NODES)
        # link-1 points: beam nodes + the elbow (hub 2); link-2 points: beam nodes + payload
        self._x1 = np.append(0.5 * l1 * (nodes + 1.0), l1)
        self._x2 = np.append(0.5 * l2 * (nodes + 1.0), l2)
        self.elbow_index = len(self._x1) - 1     # in kinematics().p: the last link-1 point
        self._mass = np.concatenate([rho1 * 0.5 * l1 * weights, [p.m_h2],
                                     rho2 * 0.5 * l2 * weights, [p.m_p]])
        self._phi1 = self.link1.shapes(self._x1)          # (m, K1)
        self._phi2 = self.link2.shapes(self._x2)
        N = self.n
        e1 = np.zeros(N)
        e1[0] = 1.0
        self._a2 = np.zeros(N)                             # ∂α2/∂φ
        self._a2[:2] = 1.0
        self._a2[2:2 + m] = self.link1.dphi_tip
        a_p = self._a2.copy()                              # payload rotor: α2 + w2'(l2)
        a_p[2 + m:] = self.link2.dphi_tip
        self._M_rot = (p.J_h[0] * np.outer(e1, e1) + p.J_h[1] * np.outer(self._a2, self._a2)
                       + p.J_p * np.outer(a_p, a_p))
        self._M_rot[0, 0] += p.J_m[0]
        self._M_rot[1, 1] += p.J_m[1]
        self.n_points = len(self._mass)
        self._packed = kernels.TWO_LINK_MODEL.pack(
            x1=self._x1, x2=self._x2, phi1=self._phi1, phi2=self._phi2, masses=self._mass,
            a2=self._a2, M_rot=self._M_rot, D=np.diag(self.D), K=np.diag(self.K),
            phi1_l1=self.link1.phi_tip, phi2_l2=self.link2.phi_tip)
        self._w = np.zeros(kernels.scratch_size(m, self.n_points))

    def pack(self) -> np.ndarray:
        """The packed model ``mp``: :data:`robotctl_ros.kernels.two_link.TWO_LINK_MODEL`."""
        return self._packed

    # -- kinematics (kernels of robotctl_ros.kernels.two_link) -----------------------------
    def kinematics(self, phi: np.ndarray, dphi: np.ndarray) -> Kinematics:
        """Positions, J and J̇ of every mass point (link-1 nodes, elbow, link-2 nodes, tip)."""
        w, K, N = self._w, self.n_points, self.n
        kernels.kinematics(self._packed, as_f64(phi), 0, as_f64(dphi), 0, w)
        return Kinematics(w[:2 * K].reshape(K, 2).copy(),
                          w[2 * K:2 * K * (1 + N)].reshape(K, 2, N).copy(),
                          w[2 * K * (1 + N):2 * K * (1 + 2 * N)].reshape(K, 2, N).copy())

    def end_effector(self, phi: np.ndarray, dphi: np.ndarray) -> tuple[np.ndarray, ...]:
        """x_ee [m], J = [J_θ J_e] (2, N) and J̇ (2, N) of the payload point, eq. (1)-(3)."""
        k = self.kinematics(phi, dphi)
        return k.p[-1], k.J[-1], k.Jdot[-1]

    # -- dynamics --------------------------------------------------------------------------
    def mass_matrix(self, phi: np.ndarray) -> np.ndarray:
        zero = np.zeros(self.n)
        kernels.kinematics(self._packed, as_f64(phi), 0, zero, 0, self._w)
        return self._mass_matrix()

    def coriolis_matrix(self, phi: np.ndarray, dphi: np.ndarray) -> np.ndarray:
        return self.dynamics(phi, dphi)[1]

    def dynamics(self, phi: np.ndarray, dphi: np.ndarray) -> tuple[np.ndarray, ...]:
        """(M, C, kinematics) at (φ, φ̇), from one kinematics pass (C column by column from
        the kernel's C v)."""
        k = self.kinematics(phi, dphi)
        M, N = self._mass_matrix(), self.n
        C = np.empty((N, N))
        column = np.empty(N)
        for j, e in enumerate(np.eye(N)):
            kernels.coriolis_times(self._packed, self._w, e, 0, column, 0)
            C[:, j] = column
        return M, C, k

    def _mass_matrix(self) -> np.ndarray:
        """M of the kinematics last written to the scratch."""
        kernels.mass_matrix(self._packed, self._w)
        N, o = self.n, 2 * self.n_points * (1 + 2 * self.n)
        return self._w[o:o + N * N].reshape(N, N).copy()

    def forward_dynamics(self, phi: np.ndarray, dphi: np.ndarray, tau: np.ndarray,
                         force: np.ndarray) -> np.ndarray:
        """φ̈ of eq. (6) for joint torques τ (2,) [N·m] and the force F (2,) [N] acting on the
        end effector (exerted by the environment on the arm)."""
        out = np.empty(self.n)
        kernels.forward_dynamics(self._packed, as_f64(phi), 0, as_f64(dphi), 0, as_f64(tau),
                                 float(force[0]), float(force[1]), self._w, out, 0)
        return out

    def energy(self, phi: np.ndarray, dphi: np.ndarray) -> float:
        """½ φ̇ᵀ M φ̇ + ½ φᵀ K φ [J]."""
        return float(0.5 * dphi @ self.mass_matrix(phi) @ dphi + 0.5 * phi @ self.K @ phi)
