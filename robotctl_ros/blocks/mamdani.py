"""Mamdani fuzzy inference with triangular sets, min implication, max aggregation and centroid
("center of gravity") defuzzification over a sampled output universe (seed 001, 3.2.2).

Each instance is a bank of identical fuzzy systems, one per channel (joint); inputs are clipped
to the input universe first.
"""
from __future__ import annotations

import numpy as np


def triangular(x: np.ndarray, centres: np.ndarray, half_width: float) -> np.ndarray:
    """Membership of ``x`` (any shape) in triangles at ``centres``: shape x.shape + (M,)."""
    return np.maximum(0.0, 1.0 - np.abs(x[..., None] - centres) / half_width)


class TriangularSets:
    """M triangular sets at ``centres`` with feet ``half_width`` away; inputs are clipped to
    [centres.min(), centres.max()]."""

    def __init__(self, centres, half_width: float):
        self.centres = np.asarray(centres, dtype=float)
        if self.centres.ndim != 1 or self.centres.size < 2 or np.any(np.diff(self.centres) <= 0):
            raise ValueError("fuzzy set centres must be at least two increasing values")
        if not half_width > 0:
            raise ValueError("fuzzy set half_width must be > 0")
        self.half_width = float(half_width)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        xc = np.clip(x, self.centres[0], self.centres[-1])
        return triangular(xc, self.centres, self.half_width)


class Mamdani:
    """Rules ``IF x1 is A_i (AND x2 is B_j) THEN y is C_rules[i, j]``, defuzzified by centroid.

    ``inputs``: one or two :class:`TriangularSets`; ``rules``: int array of output-set indices,
    shape (M1,) or (M1, M2) (the first input indexes rows); ``output``: the output sets, whose
    universe [centres.min(), centres.max()] is sampled at ``points`` points.
    """

    def __init__(self, inputs: list[TriangularSets], rules, output: TriangularSets,
                 points: int = 401):
        self.inputs = inputs
        self.rules = np.asarray(rules, dtype=int)
        shape = tuple(s.centres.size for s in inputs)
        if self.rules.shape != shape:
            raise ValueError(f"rule table must have shape {shape}, got {self.rules.shape}")
        if self.rules.min() < 0 or self.rules.max() >= output.centres.size:
            raise ValueError(f"rule table entries must index the {output.centres.size} "
                             f"output sets")
        self.y = np.linspace(output.centres[0], output.centres[-1], points)
        # output-set memberships over the universe, (K, P); rules grouped by their output set:
        # max_r min(w_r, μ_k(r)) = max_k min(max_{r -> k} w_r, μ_k), so aggregation runs over
        # the K output sets instead of the R rules (identical result, R/K times less work)
        self._sets = triangular(self.y, output.centres, output.half_width).T
        flat = self.rules.ravel()
        self._groups = [(k, np.flatnonzero(flat == k)) for k in range(output.centres.size)
                        if np.any(flat == k)]

    def firing(self, *x: np.ndarray) -> np.ndarray:
        """(n, R) rule strengths: the min over the inputs' memberships."""
        mu = [sets(xi) for sets, xi in zip(self.inputs, x, strict=True)]
        if len(mu) == 1:
            return mu[0]
        return np.minimum(mu[0][:, :, None], mu[1][:, None, :]).reshape(mu[0].shape[0], -1)

    def __call__(self, *x: np.ndarray) -> np.ndarray:
        """(n,) crisp outputs for inputs of shape (n,)."""
        w = self.firing(*x)
        agg = None
        for k, rules in self._groups:  # a loop over the few output sets beats a 3-D reduce
            strength = w[:, rules[0]] if rules.size == 1 else w[:, rules].max(axis=1)
            clipped = np.minimum(strength[:, None], self._sets[k])
            agg = clipped if agg is None else np.maximum(agg, clipped, out=agg)
        return (agg @ self.y) / agg.sum(axis=1)
