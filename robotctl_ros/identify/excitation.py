"""Excitation design: the coefficients of a finite Fourier series per joint (the ``fourier``
reference, Swevers et al. 1997) that make the stacked base regressor over one period well
conditioned, the motion starting at rest at q0 (q̇(0) = q̈(0) = 0, q(0) = q0: linear
constraints, solved by a basis of their null space) and inside the position, velocity and
acceleration limits (each harmonic's amplitude summed: a bound that holds for every t).
scipy's SLSQP minimises log cond(Y_B) under the limits."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from robotctl_ros.identify.base import BaseParameters
from robotctl_ros.identify.regressor import ChainRegressor


@dataclass(frozen=True)
class Limits:
    """Per joint: the motion's centre q0 and how far it may go from it [rad, m], the velocity
    and acceleration bounds [rad/s, rad/s²]."""

    q0: np.ndarray
    reach: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


@dataclass(frozen=True)
class Excitation:
    omega_f: float
    q0: np.ndarray
    a: np.ndarray          # (n, L) [rad/s]
    b: np.ndarray
    cond: float            # of the base regressor over a period

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, q̇, q̈ at the times t (each (T, n))."""
        L = self.a.shape[1]
        wl = self.omega_f * np.arange(1, L + 1)
        s, c = np.sin(np.outer(t, wl)), np.cos(np.outer(t, wl))
        q = self.q0 + (s / wl) @ self.a.T - (c / wl) @ self.b.T
        dq = c @ self.a.T + s @ self.b.T
        ddq = (c * wl) @ self.b.T - (s * wl) @ self.a.T
        return q, dq, ddq


def _basis(L: int) -> np.ndarray:
    """Coefficients [a_1..a_L, b_1..b_L] of one joint that start at rest at q0: Σ a_l = 0,
    Σ l b_l = 0, Σ b_l / l = 0; the null space's basis (2L, 2L - 3)."""
    l = np.arange(1, L + 1)
    C = np.zeros((3, 2 * L))
    C[0, :L], C[1, L:], C[2, L:] = 1.0, l, 1.0 / l
    return scipy.linalg.null_space(C)


def _amplitudes(a: np.ndarray, b: np.ndarray, omega_f: float):
    """The bounds on |q - q0|, |q̇|, |q̈| per joint, as sums of the harmonics' amplitudes."""
    L = a.shape[1]
    wl = omega_f * np.arange(1, L + 1)
    amp = np.sqrt(a * a + b * b + 1e-12)
    return (amp / wl).sum(axis=1), amp.sum(axis=1), (amp * wl).sum(axis=1)


def design(regressor: ChainRegressor, base: BaseParameters, limits: Limits, period_s: float,
           harmonics: int = 5, samples: int = 80, seed: int = 0,
           iterations: int = 150) -> Excitation:
    """The excitation of ``regressor``'s arm within ``limits``, of period ``period_s``."""
    n, L = regressor.n, harmonics
    omega_f = 2 * np.pi / period_s
    N = _basis(L)
    t = np.linspace(0.0, period_s, samples, endpoint=False)
    data = regressor.create_data()

    def coefficients(z):
        c = (N @ z.reshape(n, -1).T).T
        return c[:, :L], c[:, L:]

    def objective(z):
        a, b = coefficients(z)
        q, dq, ddq = Excitation(omega_f, limits.q0, a, b, 0.0).sample(t)
        Y = base.columns(regressor.rows(q, dq, ddq, data)).reshape(samples * n, -1)
        return float(np.log(np.linalg.cond(Y)))

    def margins(z):
        a, b = coefficients(z)
        pos, vel, acc = _amplitudes(a, b, omega_f)
        return np.concatenate([1 - pos / limits.reach, 1 - vel / limits.velocity,
                               1 - acc / limits.acceleration])

    rng = np.random.default_rng(seed)
    z0 = rng.normal(size=n * N.shape[1])
    while np.min(margins(z0)) < 0.2:       # (inside, with room to move)
        z0 *= 0.7
    result = scipy.optimize.minimize(objective, z0, method="SLSQP",
                                     constraints=[{"type": "ineq", "fun": margins}],
                                     options={"maxiter": iterations, "ftol": 1e-6})
    z = result.x if np.min(margins(result.x)) >= -1e-9 else z0
    a, b = coefficients(z)
    return Excitation(omega_f, limits.q0.copy(), a, b, float(np.exp(objective(z))))
