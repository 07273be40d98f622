"""Radial basis function network with a shared scalar centre per hidden node.

Seed 000, section 3.3: the input is the sliding vector ``s`` (n inputs, input weights 1), the
hidden layer is Gaussian ``g_j(s) = exp(-||s - c_j 1||^2 / (2 sigma_j^2))``, the output is
``u_eq,k = sum_j w_jk g_j(s)`` with W of shape (hidden, n), and the weights follow the steepest
descent of ``s ṡ``: ``ẇ_jk = -eta s_k g_j`` (Huang et al. 2001), discretised as
``W <- W - Ts eta g(s) s^T``.
"""
from __future__ import annotations

import numpy as np

from robotctl_ros.kernels.blocks import rbf_hidden


class GaussianRBF:
    """Hidden layer g(s) of a Gaussian RBF network; centres ``c`` and spreads ``sigma``, (J,)."""

    def __init__(self, c: np.ndarray, sigma: np.ndarray):
        self.c = np.asarray(c, dtype=float)
        self.sigma = np.asarray(sigma, dtype=float)
        if self.c.shape != self.sigma.shape or self.c.ndim != 1:
            raise ValueError("RBF centres and spreads must be 1-D arrays of the same length")
        if np.any(self.sigma <= 0):
            raise ValueError("RBF spreads sigma must be > 0")
        self.inv_two_sigma2 = 1.0 / (2.0 * self.sigma**2)

    def hidden(self, s: np.ndarray) -> np.ndarray:
        """(J,) activations g_j(s) for an (n,) input s (kernel ``rbf_hidden``)."""
        s = np.ascontiguousarray(s, dtype=float)
        J = self.c.size
        g = np.empty(J)
        rbf_hidden(s, s.size, np.concatenate([self.c, self.inv_two_sigma2]), 0, J, J, g)
        return g
