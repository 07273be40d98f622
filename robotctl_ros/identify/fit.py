"""The fit: base parameters by weighted least squares with their standard errors (each joint's
rows weighted by the inverse of its residual's standard deviation, from a first ordinary fit:
Gautier's weighting), and optionally the full parameters constrained to physical consistency
(per body a positive-definite pseudo-inertia through its log-Cholesky factor, Rucker & Wensing
2022; armature and friction ≥ 0), as close as the data allow, near the nominal ones where the
data say nothing."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from robotctl_ros.identify.regressor import BODY, DRIVE


@dataclass(frozen=True)
class Fit:
    """β̂ (r) with standard errors, each joint's residual σ [N·m, N], the weighted regressor's
    condition number, and its normal matrix (the information about β)."""

    beta: np.ndarray
    std: np.ndarray
    sigma: np.ndarray
    cond: float
    information: np.ndarray


def weighted_fit(Yb: np.ndarray, tau: np.ndarray, rows: np.ndarray) -> Fit:
    """β̂ of τ ≈ Y_B β (Yb (N, n, r), tau (N, n)) on the ``rows`` (N, n) bool."""
    N, n, r = Yb.shape
    joint = np.broadcast_to(np.arange(n), (N, n))[rows]
    A, y = Yb[rows], tau[rows]
    beta = scipy.linalg.lstsq(A, y, lapack_driver="gelsy")[0]
    resid = y - A @ beta
    count = np.maximum(np.bincount(joint, minlength=n), 1)
    sigma = np.sqrt(np.bincount(joint, resid**2, minlength=n) / count)
    sigma = np.maximum(sigma, 1e-12 * max(np.sqrt(np.mean(tau**2)), 1e-300))
    w = 1.0 / sigma[joint]
    Aw = A * w[:, None]
    beta = scipy.linalg.lstsq(Aw, y * w, lapack_driver="gelsy")[0]
    info = Aw.T @ Aw
    dof = max(y.size - r, 1)
    s2 = np.sum((y * w - Aw @ beta) ** 2) / dof
    cov = s2 * np.linalg.pinv(info)
    return Fit(beta, np.sqrt(np.maximum(np.diag(cov), 0.0)), sigma,
               float(np.linalg.cond(Aw)), info)


def physical_full(base, fit: Fit, theta_nominal: np.ndarray, n: int,
                  regularisation: float = 1e-6) -> np.ndarray:
    """θ physically consistent whose base parameters fit the data best (the fit's information
    as the metric), a little regularisation towards the nominal θ for what the data leave
    free."""
    L = np.linalg.cholesky(fit.information + 1e-12 * np.trace(fit.information) /
                           len(fit.beta) * np.eye(len(fit.beta))).T
    scale = np.maximum(np.abs(theta_nominal), 1e-3)

    def residual(phi):
        theta = _theta(phi, n)
        return np.concatenate([L @ (base.beta(theta) - fit.beta),
                               regularisation * (theta - theta_nominal) / scale])
    phi0 = _phi(theta_nominal, n)
    # (max_nfev: measured, the fit settles by ~100 evaluations; 2000 took 70 s for nothing)
    result = scipy.optimize.least_squares(residual, phi0, method="trf", x_scale="jac",
                                          max_nfev=150)
    return _theta(result.x, n)


_NB, _ND = len(BODY), len(DRIVE)


def _theta(phi: np.ndarray, n: int) -> np.ndarray:
    """θ of the unconstrained φ: per body the pseudo-inertia J = U Uᵀ (U upper triangular,
    positive diagonal through exp), then per joint armature, f_v, f_c as squares, the offset
    as is."""
    out = np.empty(n * (_NB + _ND))
    for b in range(n):
        a, d1, d2, d3 = np.clip(phi[_NB * b:_NB * b + 4], -50.0, 50.0)   # (exp stays finite)
        s12, s23, s13, t1, t2, t3 = phi[_NB * b + 4:_NB * (b + 1)]
        U = np.exp(a) * np.array([[np.exp(d1), s12, s13, t1], [0.0, np.exp(d2), s23, t2],
                                  [0.0, 0.0, np.exp(d3), t3], [0.0, 0.0, 0.0, 1.0]])
        J = U @ U.T
        S, h, m = J[:3, :3], J[:3, 3], J[3, 3]
        I = np.trace(S) * np.eye(3) - S
        out[_NB * b:_NB * (b + 1)] = [m, *h, I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2],
                                      I[2, 2]]
    drive = phi[_NB * n:].reshape(n, _ND).copy()
    drive[:, :3] = drive[:, :3] ** 2
    out[_NB * n:] = drive.ravel()
    return out


def _phi(theta: np.ndarray, n: int) -> np.ndarray:
    """φ of a physically consistent θ (:func:`_theta`'s inverse)."""
    out = np.empty(n * (_NB + _ND))
    for b in range(n):
        m, hx, hy, hz, ixx, ixy, iyy, ixz, iyz, izz = theta[_NB * b:_NB * (b + 1)]
        I = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        S = 0.5 * np.trace(I) * np.eye(3) - I
        J = np.block([[S, np.array([[hx], [hy], [hz]])], [np.array([[hx, hy, hz, m]])]])
        P = np.eye(4)[::-1]
        U = P @ np.linalg.cholesky(P @ J @ P + 1e-12 * np.eye(4)) @ P    # (J = U Uᵀ)
        a = np.log(U[3, 3])
        V = U / U[3, 3]
        out[_NB * b:_NB * (b + 1)] = [a, np.log(V[0, 0]), np.log(V[1, 1]), np.log(V[2, 2]),
                                      V[0, 1], V[1, 2], V[0, 2], V[0, 3], V[1, 3], V[2, 3]]
    drive = theta[_NB * n:].reshape(n, _ND).copy()
    drive[:, :3] = np.sqrt(np.maximum(drive[:, :3], 1e-12))
    out[_NB * n:] = drive.ravel()
    return out
