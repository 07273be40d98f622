"""Fuzzy and RBF blocks (seed 000), channel by channel on flat arrays; the equations are in
``robotctl_ros.blocks.fuzzy`` and ``robotctl_ros.blocks.rbf``."""
from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def singleton_fuzzy(x, alpha, sigma, theta, lo, hi):
    """θᵀψ(x) of one channel: x clipped to [lo, hi], μ_m = exp(-((x - α_m)/σ_m)²),
    ψ = μ / Σμ (centre-of-singletons defuzzifier). alpha, sigma, theta: (M,)."""
    xc = min(max(x, lo), hi)
    num = 0.0
    den = 0.0
    for m in range(alpha.size):
        z = (xc - alpha[m]) / sigma[m]
        mu = math.exp(-(z * z))
        num += mu * theta[m]
        den += mu
    return num / den


@njit(cache=True)
def rbf_hidden(s, c, inv_two_sigma2, g):
    """g_j = exp(-||s - c_j 1||² / (2 σ_j²)) into g (J,)."""
    for j in range(c.size):
        d2 = 0.0
        for k in range(s.size):
            d = s[k] - c[j]
            d2 += d * d
        g[j] = math.exp(-d2 * inv_two_sigma2[j])
