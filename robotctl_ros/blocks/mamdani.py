"""Mamdani fuzzy inference with triangular sets, min implication, max aggregation and centroid
("center of gravity") defuzzification over a sampled output universe (seed 001, 3.2.2).

Each instance is a bank of identical fuzzy systems, one per channel (joint); inputs are clipped
to the input universe first.
"""
from __future__ import annotations

import numpy as np

from robotctl_ros.kernels.planar import MAMDANI, mamdani_many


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
        sets = triangular(self.y, output.centres, output.half_width).T       # (K, P)
        second = inputs[1] if len(inputs) > 1 else None
        self._packed = MAMDANI.pack(
            hw1=inputs[0].half_width, hw2=1.0 if second is None else second.half_width,
            c1=inputs[0].centres, c2=[] if second is None else second.centres,
            rules=self.rules, y=self.y, sets=sets, first=np.argmax(sets > 0, axis=1),
            last=points - 1 - np.argmax(sets[:, ::-1] > 0, axis=1))
        self.work_size = sum(s.centres.size for s in inputs) + 2 * output.centres.size + points

    def pack(self) -> np.ndarray:
        """The kernel's parameters (``robotctl_ros.kernels.planar.mamdani``)."""
        return self._packed

    def __call__(self, *x: np.ndarray) -> np.ndarray:
        """(n,) crisp outputs for inputs of shape (n,) (kernel ``mamdani``: rule strengths
        min over the inputs, grouped by output set with max, min implication, max aggregation
        over the sampled universe, centroid)."""
        x1 = np.ascontiguousarray(x[0], dtype=float)
        x2 = np.ascontiguousarray(x[1], dtype=float) if len(x) > 1 else np.zeros(x1.size)
        out = np.empty(x1.size)
        mamdani_many(x1, x2, self._packed, np.empty(self.work_size), out)
        return out
