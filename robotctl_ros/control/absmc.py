"""Adaptive backstepping sliding-mode control of the flexible link (seed 002).

Errors and surface (eq. 15-22): z1 = x1 - x1d, z2 = x2 - α, s = λ z1 + z2.
Virtual control α (the two forms differ only here):
  QF  (eq. 19-20):  V1 = ½ z1ᵀz1,                    α = ẋ1d - c1 z1
  BLF (eq. 29-30):  V1 = ½ Σ log(kb²/(kb² - z1²)),   α = ẋ1d - c1 z1 (kb² - z1²)
Control (eq. 17, 43):  U = W ϑ̂ - η sat(s) - k s,  applied τ = [1, 0..] U (the modal rows of U
are computed and discarded: only the hub is actuated), sat(s) = clip(s, -Δ, Δ).
Adaptation (eq. 18):   ϑ̂̇ = -Γ (Wᵀ s + σ ϑ̂), W = W(x1, x2, a, v) of eq. (13) with
v = α - λ z1, a = α̇ - λ ż1 (the reference velocity and its derivative).
The sign: with U = +W ϑ̂ and ϑ̃ = ϑ̂ - ϑ, V̇2 ≤ 0 needs -ΓWᵀs (docs/models/flexible_arms.md A.3.6;
the issue's "Γ Wᵀ s" is the same law with the opposite sign convention). σ = 0 is the paper's law;
σ > 0 is σ-modification, NOT in the paper, an explicit option against the drift of ϑ̂ driven by the
unactuated modal rows (docs/models/flexible_arms.md A.3.10). ϑ̂ is advanced by forward Euler at the
sample period.
With observed rates (eq. 42) the controller simply reads x̂2 in place of x2 (topic remapping).
BLF option ``cancel_coupling`` (NOT in the paper): U -= Δ z1 removes the cross term
Σ Δ_i z1i s_i of V̇2, so V̇2 ≤ -Σ(c_i + Δ_i λ_i) z1i² - sᵀks for the actuated rows whatever the
gains; the paper instead needs Q_B > 0, i.e. (c_i + Δ_i λ_i) k_i > ¼ Δ_i², which fails as
|z1i| → kb_i when k_i is small (README, Paper C).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robotctl_ros.control.base import ControlLaw
from robotctl_ros.control.state import StateField, StateLayout
from robotctl_ros.kernels.absmc import ABSMC, absmc_step
from robotctl_ros.models.flexible_link import parameter_names
from robotctl_ros.params import REQUIRED, ParameterError, require_size, spec
from robotctl_ros.reference import Desired


@dataclass(frozen=True)
class AbsmcQfParams:
    c1: tuple[float, ...] = spec(REQUIRED, "backstepping gain c1 per coordinate (diagonal)",
                                 unit="1/s", low=0.0, strict_low=True, min_size=2,
                                 per="coordinate", symbol="c1, seed 002")
    lam: tuple[float, ...] = spec(REQUIRED, "surface slope λ per coordinate", unit="1/s",
                                  low=0.0, strict_low=True, min_size=2, per="coordinate",
                                  symbol="λ, seed 002")
    k: tuple[float, ...] = spec(REQUIRED, "linear surface gain k per coordinate",
                                unit="N·m·s/rad", low=0.0, strict_low=True, min_size=2,
                                per="coordinate", symbol="k, seed 002")
    eta: tuple[float, ...] = spec(REQUIRED, "robust switching gain η per coordinate",
                                  unit="N·m/(unit of s)", low=0.0, min_size=2,
                                  per="coordinate", symbol="η, seed 002")
    delta: float = spec(REQUIRED, "saturation level Δ of sat(s) = clip(s, -Δ, Δ)",
                        unit="unit of s", low=0.0, strict_low=True, symbol="Δ, seed 002")
    gamma: tuple[float, ...] = spec(REQUIRED, "adaptation gain Γ: one value (Γ = γ I) or one "
                                    "per parameter", low=0.0, strict_low=True, min_size=1,
                                    symbol="Γ, seed 002")
    theta_hat0: tuple[float, ...] = spec(REQUIRED, "initial estimate ϑ̂(0) of [J_t, h_i, μ_q, "
                                         "b, d_ij, k_i] (seed 002: zero)")
    actuated: tuple[bool, ...] = spec(REQUIRED, "which entries of U are applied (seed 002, "
                                      "eq. 43: τ = [1, 0, 0] U)", min_size=2, per="coordinate")
    sigma: float = spec(0.0, "σ-modification -Γσϑ̂ against parameter drift: NOT in the paper "
                        "(0 = the paper's law)", unit="1/(unit of ϑ)", low=0.0)


@dataclass(frozen=True)
class AbsmcBlfParams(AbsmcQfParams):
    kb: tuple[float, ...] = spec(REQUIRED, "output-constraint bound kb per coordinate: "
                                 "|x1 - x1d| < kb (seed 002: kc1 - A0 = [0.25, 0.05, 0.05])",
                                 unit="rad, kg^½·m", low=0.0, strict_low=True, min_size=2,
                                 symbol="k_b, seed 002")
    cancel_coupling: bool = spec(False, "add -Δ z1 to U, Δ = diag(1/(kb² - z1²)), cancelling "
                                 "the barrier's z1-s cross term in V̇2 (the standard BLF "
                                 "backstepping step, Tee et al. 2009): NOT in the paper, whose "
                                 "Q_B > 0 condition fails near the barrier")


class AbsmcBase(ControlLaw):
    """The shared ABSMC step (kernel ``absmc_step``); subclasses give the Lyapunov form."""

    signal_names = ("z1", "s")
    step_kernel = staticmethod(absmc_step)
    param_layout = ABSMC
    form = 0.0            # QF; 1.0 BLF

    def __init__(self, params, joint_names, period_s, section="law", model=None):
        super().__init__(params, joint_names, period_s, section, model)
        n = self.n
        self.theta_names = parameter_names(n - 1)
        p = len(self.theta_names)
        require_size(f"{section}.theta_hat0", params.theta_hat0, p, f"parameter of "
                     f"{list(self.theta_names)}")
        if len(params.gamma) not in (1, p):
            raise ParameterError(f"{section}.gamma", f"give 1 or {p} values, got "
                                 f"{len(params.gamma)}")
        self.scalar_signal_names = tuple(f"theta_hat.{n}" for n in self.theta_names) + (
            "theta_hat_norm",)
        self.state_layout = StateLayout(StateField(
            "theta_hat", p, "ϑ̂, the parameter estimates of theta_names, adapted by eq. (18)"))
        self.work_size = n * p + 7 * n
        kb, cancel_coupling = self.barrier()
        require_size(f"{section}.kb", kb, n, "coordinate")
        self._kb2 = np.array(kb, dtype=float) ** 2
        self._packed = ABSMC.pack(
            n, form=self.form, cancel_coupling=float(cancel_coupling), Delta=params.delta,
            sigma=params.sigma, Ts=period_s, c1=params.c1, lam=params.lam, k=params.k,
            eta=params.eta, Gamma=np.broadcast_to(np.array(params.gamma, dtype=float), (p,)),
            mask=np.array(params.actuated, dtype=float), kb2=self._kb2)

    def barrier(self) -> tuple[tuple[float, ...], bool]:
        """(kb per coordinate, cancel_coupling) of the barrier form; the quadratic form has no
        barrier (kb packed as ones, which its kernel branch does not read)."""
        return (1.0,) * self.n, False

    def initial_state(self) -> np.ndarray:
        return self.state_layout.pack(theta_hat=self.params.theta_hat0)


class AbsmcQf(AbsmcBase):
    """Quadratic Lyapunov form (eq. 19-28): α = ẋ1d - c1 z1."""
    kind = "absmc_qf"

    Params = AbsmcQfParams


class AbsmcBlf(AbsmcBase):
    """Barrier Lyapunov form (eq. 29-34): α = ẋ1d - c1 z1 (kb² - z1²); |z1_i| < kb_i for all t
    if it holds at t = 0 (Lemma 1). Outside the barrier the law is undefined: a sample with
    |z1_i| >= kb_i raises :class:`ControlLawError` naming the coordinate."""
    kind = "absmc_blf"

    Params = AbsmcBlfParams
    form = 1.0

    def barrier(self) -> tuple[tuple[float, ...], bool]:
        return self.params.kb, self.params.cancel_coupling

    def __init__(self, params, joint_names, period_s, section="law", model=None):
        super().__init__(params, joint_names, period_s, section, model)
        self.section = section

    def check_start(self, q0: np.ndarray, desired: Desired) -> None:
        """Lemma 1 needs |z1(0)| < kb, z1 = q - q_d: raise a ParameterError naming ``kb``
        otherwise."""
        z1 = q0 - desired.q
        bad = np.flatnonzero(z1 * z1 >= self._kb2)
        if bad.size:
            i = int(bad[0])
            raise ParameterError(f"{self.section}.kb", f"kb[{i}] = {self.params.kb[i]} must "
                                 f"exceed |z1(0)| = {abs(z1[i]):.6g} for {self.joint_names[i]} "
                                 f"(the barrier is undefined outside |z1| < kb)")

    def failure(self, status, measured, desired) -> str:
        z1 = np.asarray(measured.q, float) - np.asarray(desired.q, float)
        i = int(np.argmax(self._kb2 - z1 * z1 <= 0))
        return (f"barrier violated: |z1| = {abs(z1[i]):.6g} >= kb = {self.params.kb[i]} for "
                f"{self.joint_names[i]}")
