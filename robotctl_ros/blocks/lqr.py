"""Continuous-time linear-quadratic regulator: the gain G of u = -G x minimising
∫ (xᵀQx + uᵀRu) dt for ẋ = Ax + Bu, from the stabilising solution P of the algebraic Riccati
equation AᵀP + PA - PBR⁻¹BᵀP + Q = 0 (G = R⁻¹BᵀP). P comes from the stable invariant subspace
of the Hamiltonian [[A, -BR⁻¹Bᵀ], [-Q, -Aᵀ]] (Laub's eigenvector method; numpy has no QZ, and
the systems here are small)."""
from __future__ import annotations

import numpy as np


class LqrError(ValueError):
    """No stabilising solution (the pair (A, B) is not stabilisable, or Q leaves a mode on the
    imaginary axis unobserved)."""


def care(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> np.ndarray:
    """The stabilising P (N×N) for A (N×N), B (N×m), Q = Qᵀ ≥ 0 (N×N), R = Rᵀ > 0 (m×m)."""
    N = len(A)
    H = np.block([[A, -B @ np.linalg.solve(R, B.T)], [-Q, -A.T]])
    lam, V = np.linalg.eig(H)
    stable = lam.real < -1e-9 * max(1.0, np.abs(lam).max())
    if stable.sum() != N:
        raise LqrError(f"the Hamiltonian has {stable.sum()} stable eigenvalues, {N} needed: "
                       f"(A, B) is not stabilisable or Q does not see every marginal mode")
    X1, X2 = V[:N, stable], V[N:, stable]
    if np.linalg.cond(X1) > 1e12:
        raise LqrError("the stable subspace has no graph form: (A, B) is not stabilisable")
    P = np.real(X2 @ np.linalg.inv(X1))
    return 0.5 * (P + P.T)


def lqr_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> np.ndarray:
    """G = R⁻¹BᵀP (m×N), P from :func:`care`."""
    return np.linalg.solve(R, B.T @ care(A, B, Q, R))
