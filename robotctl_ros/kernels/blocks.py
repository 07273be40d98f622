"""Fuzzy and RBF blocks (seed 000), channel by channel on flat arrays; the equations are in
``robotctl_ros.blocks.fuzzy`` and ``robotctl_ros.blocks.rbf``."""
from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def singleton_fuzzy(x, p, alpha, sigma, theta, M, lo, hi):
    """θᵀψ(x) of one channel: x clipped to [lo, hi], μ_m = exp(-((x - α_m)/σ_m)²),
    ψ = μ / Σμ (centre-of-singletons defuzzifier); α, σ, θ: M values of p at those offsets."""
    xc = min(max(x, lo), hi)
    num = 0.0
    den = 0.0
    for m in range(M):
        z = (xc - p[alpha + m]) / p[sigma + m]
        mu = math.exp(-(z * z))
        num += mu * p[theta + m]
        den += mu
    return num / den


@njit(cache=True)
def rbf_hidden(s, n, p, c, inv_two_sigma2, J, g):
    """g_j = exp(-||s - c_j 1||² / (2 σ_j²)) into g (J,) for s[:n]; centres and 1/(2σ²) are
    J values of p at offsets c and inv_two_sigma2."""
    for j in range(J):
        d2 = 0.0
        cj = p[c + j]
        for k in range(n):
            d = s[k] - cj
            d2 += d * d
        g[j] = math.exp(-d2 * p[inv_two_sigma2 + j])
