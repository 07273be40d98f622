"""Sampled-data linear-quadratic regulator: the gain G of u_k = -G x_k, u held over each period
(zero-order hold), minimising Σ (x_kᵀ Q_d x_k + u_kᵀ R_d u_k) for x_{k+1} = Φ x_k + Γ u_k.

Φ, Γ come from the continuous ẋ = A x + B u by the exact ZOH discretisation, and Q_d = Q Ts,
R_d = R Ts (the continuous cost ∫ xᵀQx + uᵀRu dt to first order in Ts). The stabilising solution
P of the discrete algebraic Riccati equation P = Q_d + ΦᵀPΦ - ΦᵀPΓ (R_d + ΓᵀPΓ)⁻¹ ΓᵀPΦ comes
from the structure-preserving doubling algorithm (quadratically convergent; numpy has no QZ),
and G = (R_d + ΓᵀPΓ)⁻¹ ΓᵀPΦ.
"""
from __future__ import annotations

import numpy as np

from robotctl_ros.blocks.impedance import expm
from robotctl_ros.errors import RobotctlError


class LqrError(RobotctlError, ValueError):
    """No stabilising solution: the pair (Φ, Γ) is not stabilisable, or Q does not see a mode
    on the unit circle."""


def zoh(A: np.ndarray, B: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """(Φ, Γ) = (e^{A Ts}, ∫₀^Ts e^{A s} ds B)."""
    N, m = B.shape
    Z = np.zeros((N + m, N + m))
    Z[:N, :N], Z[:N, N:] = A, B
    E = expm(Z * Ts)
    return E[:N, :N], E[:N, N:]


def dare(Phi: np.ndarray, Gamma: np.ndarray, Q: np.ndarray, R: np.ndarray,
         iterations: int = 60) -> np.ndarray:
    """The stabilising P of the discrete Riccati equation (doubling: A_k → Φ^(2^k), H_k → P)."""
    N = len(Phi)
    A_k, G_k, H_k = Phi.copy(), Gamma @ np.linalg.solve(R, Gamma.T), Q.copy()
    for _ in range(iterations):
        if max(np.abs(A_k).max(), np.abs(H_k).max()) > 1e60:
            break                                       # diverging: an unstabilisable mode
        W = np.linalg.solve(np.eye(N) + G_k @ H_k, np.hstack([A_k, G_k]))
        A_next = A_k @ W[:, :N]
        G_k = G_k + A_k @ W[:, N:] @ A_k.T
        H_k = H_k + A_k.T @ H_k @ W[:, :N]
        A_k = A_next
        if np.abs(A_k).max() < 1e-14:
            return 0.5 * (H_k + H_k.T)
    raise LqrError(f"the Riccati iteration did not converge in {iterations} doublings: "
                   f"(Φ, Γ) is not stabilisable or Q does not see every marginal mode")


def dlqr_gain(Phi: np.ndarray, Gamma: np.ndarray, Q: np.ndarray,
              R: np.ndarray) -> np.ndarray:
    """G (m×N) for Φ (N×N), Γ (N×m), Q = Qᵀ ≥ 0, R = Rᵀ > 0; Φ - ΓG is checked stable."""
    P = dare(Phi, Gamma, Q, R)
    G = np.linalg.solve(R + Gamma.T @ P @ Gamma, Gamma.T @ P @ Phi)
    rho = np.abs(np.linalg.eigvals(Phi - Gamma @ G)).max()
    if not rho < 1.0:
        raise LqrError(f"the closed loop's spectral radius is {rho:.6g} ≥ 1: (Φ, Γ) is not "
                       f"stabilisable")
    return G


def sampled_lqr_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray,
                     Ts: float) -> np.ndarray:
    """G of the sampled-data regulator for the continuous (A, B), cost weights Q, R, period
    Ts [s]."""
    Phi, Gamma = zoh(A, B, Ts)
    return dlqr_gain(Phi, Gamma, Q * Ts, R * Ts)
