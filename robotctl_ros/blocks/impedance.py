"""Desired impedance and the on-line impedance trajectory (seed 000 b, eq. 7 and section 3.1;
docs/models/flexible_arms.md B.2.1-B.2.2):

    M_d (ẍ_d - ẍ_c) + D_d (ẋ_d - ẋ_c) + K_d (x_d - x_c) = F                         (7)

F [N] is the force the environment exerts on the end effector, x_c the commanded motion and
x_d the impedance trajectory the controller tracks. With ε = x_d - x_c this is the linear system
M_d ε̈ + D_d ε̇ + K_d ε = F, advanced each sample exactly for F held over the sample (zero-order
hold: [ε, ε̇]_{k+1} = Φ [ε, ε̇]_k + Γ F_k), so the discrete trajectory is the continuous one at
the sample instants; ε(0) = ε̇(0) = 0 (x_d(0) = x_c(0)).
"""
from __future__ import annotations

import math

import numpy as np

from robotctl_ros.params import ParameterError


def expm(A: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring of a degree-18 Taylor series (small A)."""
    norm = np.abs(A).sum(axis=0).max()
    s = max(0, math.ceil(math.log2(norm))) + 1 if norm > 0 else 0
    X = A / 2.0**s
    term = np.eye(len(A))
    out = term.copy()
    for k in range(1, 19):
        term = term @ X / k
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


def spd_matrix(key: str, values: tuple[float, ...], n: int) -> np.ndarray:
    """An n×n symmetric positive definite matrix from n (diagonal) or n² (row-major) values;
    anything else is refused naming ``key``."""
    v = np.asarray(values, dtype=float)
    if v.size == n:
        A = np.diag(v)
    elif v.size == n * n:
        A = v.reshape(n, n)
    else:
        raise ParameterError(key, f"expected {n} (diagonal) or {n * n} (row-major {n}x{n}) "
                             f"values, got {v.size}")
    if not np.allclose(A, A.T, rtol=0.0, atol=1e-12 * max(1.0, np.abs(A).max())):
        raise ParameterError(key, f"must be symmetric, got {A.tolist()}")
    eig = np.linalg.eigvalsh(A)
    if eig.min() <= 0:
        raise ParameterError(key, f"must be positive definite; eigenvalues {eig.tolist()}")
    return A


class ImpedanceTrajectory:
    """Eq. (7) for desired M_d, D_d, K_d (n×n, symmetric positive definite) at period Ts [s]:
    the exact discretisation Φ, Γ the impedance laws' kernel advances ε with, and ε̈ for the
    lqr design's linearisation."""

    def __init__(self, M_d: np.ndarray, D_d: np.ndarray, K_d: np.ndarray, Ts: float):
        n = len(M_d)
        self.n = n
        self.M_d, self.D_d, self.K_d = M_d, D_d, K_d
        self.M_inv = np.linalg.inv(M_d)
        Z = np.zeros((3 * n, 3 * n))
        Z[:n, n:2 * n] = np.eye(n)
        Z[n:2 * n, :n] = -self.M_inv @ K_d
        Z[n:2 * n, n:2 * n] = -self.M_inv @ D_d
        Z[n:2 * n, 2 * n:] = self.M_inv
        E = expm(Z * Ts)
        self.Phi, self.Gamma = E[:2 * n, :2 * n], E[:2 * n, 2 * n:]

    def acceleration(self, eps: np.ndarray, deps: np.ndarray, F: np.ndarray) -> np.ndarray:
        """ε̈ = ẍ_d - ẍ_c = M_d⁻¹ (F - D_d ε̇ - K_d ε)."""
        return self.M_inv @ (F - self.D_d @ deps - self.K_d @ eps)

    def advance(self, eps: np.ndarray, deps: np.ndarray,
                F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """[ε, ε̇] one sample later, F held."""
        z = self.Phi @ np.concatenate([eps, deps]) + self.Gamma @ F
        return z[:self.n], z[self.n:]
