"""Nonlinear observer of the flexible link's hub and modal rates (seed 002, eq. 38):

    x̂̇1 = x̂2 + K01 (x1 - x̂1)
    x̂̇2 = M(x1)⁻¹ ([τ, 0..]ᵀ - F(x̂2) - K(x1) - V(x1, x̂2) x̂2) + K02 (x1 - x̂1)

M, K and V take the measured positions x1, F and V the estimated rates x̂2
(docs/models/flexible_arms.md A.3.7); the input is the torque actually applied (the plant's
``joint_states`` effort, i.e. the command held over the period that ends at the stamp). The
second line is the model's forward dynamics at (x1, x̂2), so plant and observer share one
implementation of eq. (12).

Sampled form: between stamps t_{k-1} and t_k the measured x1 is interpolated linearly (both ends
are known at t_k, so the estimate at t_k is causal) and the observer ODE is integrated by RK4 with
steps of at most ``max_step_s``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robotctl_ros.kernels.flexible import FLEXIBLE_LINK_OBSERVER, observer_advance
from robotctl_ros.models.flexible_link import FlexibleLinkModel, FlexibleLinkParams
from robotctl_ros.observers.base import Observer
from robotctl_ros.params import (
    REQUIRED,
    require_size,
    spec,
)


@dataclass(frozen=True)
class ObserverParams:
    joint_names: tuple[str, ...] = spec(REQUIRED, "[hub, mode1, ..] as in joint_states, matched "
                                        "by name", min_size=2, unique=True)
    model: FlexibleLinkParams = spec(FlexibleLinkParams, "the model the observer assumes")
    K01: tuple[float, ...] = spec(REQUIRED, "position-error gain on x̂̇1, diagonal",
                                  unit="1/s", low=0.0, strict_low=True)
    K02: tuple[float, ...] = spec(REQUIRED, "position-error gain on x̂̇2, diagonal",
                                  unit="1/s²", low=0.0, strict_low=True)
    x_hat0: tuple[float, ...] = spec(REQUIRED, "initial estimate [x̂1; x̂2] (seed 002: zero)",
                                     unit="rad, kg^½·m, and their rates")
    max_step_s: float = spec(0.001, "longest RK4 step between two samples", unit="s",
                             low=0.0, strict_low=True)


class FlexibleLinkObserver(Observer):
    """x̂ of the flexible link, advanced sample by sample; pure (no clock, no topic)."""

    kind = "flexible_link"
    param_layout = FLEXIBLE_LINK_OBSERVER
    Params = ObserverParams
    advance_kernel = staticmethod(observer_advance)

    def __init__(self, params: ObserverParams, section: str = ""):
        self.params = params
        self.model = FlexibleLinkModel(params.model)
        n = self.n = self.model.n
        require_size(f"{section}joint_names", params.joint_names, n, "hub + mode coordinate")
        require_size(f"{section}K01", params.K01, n, "coordinate")
        require_size(f"{section}K02", params.K02, n, "coordinate")
        require_size(f"{section}x_hat0", params.x_hat0, 2 * n, "state")
        self.joint_names = tuple(params.joint_names)
        self._K01, self._K02 = list(params.K01), list(params.K02)
        self._packed = FLEXIBLE_LINK_OBSERVER.pack(n, max_step_s=params.max_step_s,
                                                   K01=params.K01, K02=params.K02,
                                                   model=self.model.pack())
        self._work = np.zeros((8, 2 * n))
        self.reset()

    def reset(self) -> None:
        """Back to x̂0 with no previous sample (a new run)."""
        self.x_hat = np.array(self.params.x_hat0, dtype=float)
        self._last: tuple[int, np.ndarray] | None = None  # (stamp [ns], x1) of the last sample

    def pack(self) -> np.ndarray:
        """:data:`~robotctl_ros.kernels.flexible.FLEXIBLE_LINK_OBSERVER` (kernel
        ``observer_advance``)."""
        return self._packed

    def step(self, t_ns: int, x1: np.ndarray, tau: float) -> np.ndarray:
        """The estimate x̂ at stamp ``t_ns`` given the positions measured then and the torque
        applied since the previous sample; a repeated stamp returns the same estimate."""
        x1 = np.array(x1, dtype=float)
        if self._last is not None:
            t0_ns, x1_0 = self._last
            if t_ns < t0_ns:
                raise ValueError(f"stamp {t_ns} ns precedes the last one {t0_ns} ns")
            if t_ns == t0_ns:
                return self.x_hat
            x_hat = self.x_hat.copy()
            observer_advance((t_ns - t0_ns) * 1e-9, x1_0, x1, float(tau), self._packed, x_hat,
                             self._work)
            self.x_hat = x_hat
        self._last = (t_ns, x1)
        return self.x_hat

    def error_matrix(self, x1: np.ndarray, x2_hat: np.ndarray) -> np.ndarray:
        """A(x̂) of the linearised error dynamics x̃̇ = A x̃ (eq. 39-41; docs/models/flexible_arms.md
        A.3.7): [[-K01, I], [-K02, -M(x1)⁻¹ ∂(F + V x2)/∂x2 at x̂2]]; the paper's Fig. 3 checks
        that its eigenvalues stay in the left half plane."""
        n, model = self.n, self.model
        J = np.empty((n, n))
        eps = 1e-7
        base = model.forward_dynamics(x1, x2_hat, 0.0)
        for j in range(n):
            d = x2_hat.copy()
            d[j] += eps
            J[:, j] = (model.forward_dynamics(x1, d, 0.0) - base) / eps
        return np.block([[-np.diag(self._K01), np.eye(n)], [-np.diag(self._K02), J]])

