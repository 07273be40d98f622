"""Single-input fuzzy systems with Gaussian input sets and singleton consequents.

Seed 000 (fuzzy gain K of the corrective control): rules ``IF s_i is A^m THEN K_i is B^m``,
Gaussian sets ``mu_A(x) = exp(-((x - alpha)/sigma)^2)``, and the weighted-average (centre of
singletons) defuzzifier
``K_i(s_i) = sum_m theta^m mu^m(s_i) / sum_m mu^m(s_i) = theta^T psi(s_i)``.
"""
from __future__ import annotations

import numpy as np

from robotctl_ros.kernels.blocks import singleton_fuzzy


class GaussianSingletonFuzzy:
    """A bank of independent single-input fuzzy systems, one per channel (joint).

    ``alpha``, ``sigma``: (n, M) centres and widths of the M input sets of each channel;
    ``theta``: (n, M) consequent (output singleton) of the rule fired by each input set.
    Inputs are clipped to [alpha_min, alpha_max] of their channel before fuzzification, so the
    normalisation sum never underflows.
    """

    def __init__(self, alpha: np.ndarray, sigma: np.ndarray, theta: np.ndarray):
        self.alpha = np.asarray(alpha, dtype=float)
        self.sigma = np.asarray(sigma, dtype=float)
        self.theta = np.asarray(theta, dtype=float)
        if not (self.alpha.shape == self.sigma.shape == self.theta.shape) or self.alpha.ndim != 2:
            raise ValueError("alpha, sigma and theta must all be (channels, rules) arrays")
        if np.any(self.sigma <= 0):
            raise ValueError("fuzzy set widths sigma must be > 0")
        self.lo = self.alpha.min(axis=1)
        self.hi = self.alpha.max(axis=1)

    def memberships(self, x: np.ndarray) -> np.ndarray:
        """(n, M) membership grades mu^m of each channel's (clipped) input."""
        xc = np.minimum(np.maximum(x, self.lo), self.hi)[:, None]
        z = (xc - self.alpha) / self.sigma
        return np.exp(-(z * z))

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """(n,) defuzzified outputs theta^T psi(x), psi = mu / sum(mu) (kernel
        ``singleton_fuzzy``, channel by channel)."""
        M = self.alpha.shape[1]
        out = np.empty(len(x))
        for k, xk in enumerate(x):
            p = np.concatenate([self.alpha[k], self.sigma[k], self.theta[k]])
            out[k] = singleton_fuzzy(float(xk), p, 0, M, 2 * M, M, self.lo[k], self.hi[k])
        return out
