"""The base parameters of a regressor: the combinations of θ the torques determine, β = K θ
(Gautier's numerical method: a QR decomposition with column pivoting of the regressor on random
states; the leading pivots are the independent columns B, the others D with Y_D = Y_B K_D, so
β = θ_B + K_D θ_D). What no motion can determine (a base body's inertia about a fixed axis'
normals, moments the joint axes never feel) is left out; what only a sum determines is that
sum."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

#: a column is dependent where its QR pivot is below this, relative to the first
RANK_TOL = 1e-9
#: entries of K smaller than this are exact zeros (rounding)
CLEAN = 1e-10


@dataclass(frozen=True)
class BaseParameters:
    """β = K θ: ``independent`` the columns B of θ that head each combination (r), ``K``
    (r, p) with K[:, B] = I."""

    independent: np.ndarray
    K: np.ndarray
    names: tuple[str, ...]        # θ's names

    @classmethod
    def of(cls, regressor, q_range: tuple[np.ndarray, np.ndarray], samples: int = 300,
           seed: int = 0) -> BaseParameters:
        """From ``samples`` random states (q within ``q_range``, q̇ and q̈ of unit size, both
        signs: every column excited that any motion excites)."""
        rng = np.random.default_rng(seed)
        n = regressor.n
        q = rng.uniform(*q_range, size=(samples, n))
        dq, ddq = rng.uniform(-2, 2, (samples, n)), rng.uniform(-5, 5, (samples, n))
        Y = regressor.rows(q, dq, ddq).reshape(samples * n, -1)
        norm = np.linalg.norm(Y, axis=0)
        felt = np.flatnonzero(norm > RANK_TOL * norm.max())    # (the rest: no torque at all)
        scale = norm[felt]
        _, R, piv = scipy.linalg.qr(Y[:, felt] / scale, mode="economic", pivoting=True)
        d = np.abs(np.diag(R))
        r = int(np.sum(d > RANK_TOL * d[0]))
        KD = scipy.linalg.solve_triangular(R[:r, :r], R[:r, r:]) / scale[piv[:r]][:, None] \
            * scale[piv[r:]][None, :]
        KD[np.abs(KD) < CLEAN] = 0.0
        B, D = felt[piv[:r]], felt[piv[r:]]
        K = np.zeros((r, Y.shape[1]))
        K[np.arange(r), B] = 1.0
        K[:, D] = KD
        order = np.argsort(B)                      # (in θ's order: readable tables)
        return cls(B[order], K[order], tuple(regressor.names))

    @property
    def size(self) -> int:
        return self.independent.size

    def beta(self, theta: np.ndarray) -> np.ndarray:
        return self.K @ theta

    def columns(self, Y: np.ndarray) -> np.ndarray:
        """The base regressor Y_B of a full one (last axis: θ's columns)."""
        return Y[..., self.independent]

    def expressions(self) -> list[str]:
        """Each β_j as the sum of θ it is: "link2.Izz + 0.0961·link3.m + ..."."""
        out = []
        for j, head in enumerate(self.independent):
            terms = [self.names[head]] + [
                f"{self.K[j, c]:+.4g}·{self.names[c]}" for c in np.flatnonzero(self.K[j])
                if c != head]
            out.append(" ".join(terms[:4]) + (" …" if len(terms) > 4 else ""))
        return out
