"""Adaptive RBF-neural-network-based fuzzy sliding-mode control (seed 000 part a).

    s = ė + λ e                                               sliding surface
    u = u_eq + u_c                                            (4)
    u_c,i = -K_i(s_i) h(s_i),  h(s) = 2/(1 + e^{-a s}) - 1      shifted sigmoid replacing sgn
    K_i(s_i) = θ_iᵀ ψ_i(s_i)                                  fuzzy gain: 7 Gaussian input sets
                                                             (NB..PB) -> 4 output sets (Z..PB)
    u_eq = Wᵀ g(s),  g_j = exp(-||s - c_j||² / (2 σ_j²))      RBFNN, 5 hidden nodes
    ẇ_jk = -η s_k g_j                                         steepest descent of s ṡ

Law state: the RBF weights W (hidden × n, flattened row-major), W(0) = 0 ("Initial weights of
network are adjusted to zero"). The weight update is explicit Euler at the sample period:
W_{k+1} = W_k - Ts η g sᵀ, and u_eq at sample k uses W_k. Numbers PROPOSED in the reconstruction
live in the scenario YAML.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robotctl_ros.blocks.fuzzy import GaussianSingletonFuzzy
from robotctl_ros.blocks.rbf import GaussianRBF
from robotctl_ros.control.base import ControlLaw
from robotctl_ros.control.state import StateField, StateLayout
from robotctl_ros.kernels.sliding import RBFNN_FSMC, rbfnn_fsmc_step
from robotctl_ros.params import REQUIRED, ParameterError, check_rule_table, spec


@dataclass(frozen=True)
class RbfnnFuzzySmcParams:
    lam: tuple[float, ...] = spec(REQUIRED, "sliding-surface slope λ per joint",
                                  unit="1/s", low=0.0, strict_low=True, min_size=1, per="joint",
                                  symbol="λ, seed 000")
    sigmoid_slope: float = spec(REQUIRED, "slope a of the shifted sigmoid h(s)",
                                unit="1/(unit of s)", low=0.0, strict_low=True,
                                symbol="a, seed 000")
    k_max: tuple[float, ...] = spec(REQUIRED, "K at the PB output set, per joint",
                                    unit="N·m or N", low=0.0, min_size=1, per="joint")
    s_max: tuple[float, ...] = spec(REQUIRED, "universe of the fuzzy input s_i; s_i is "
                                    "clipped to [-s_max, s_max]", unit="rad/s or m/s",
                                    low=0.0, strict_low=True, min_size=1, per="joint")
    input_centres: tuple[float, ...] = spec(REQUIRED, "centres α of the input sets NB..PB, as "
                                            "fractions of s_max", low=-1.0, high=1.0, min_size=2)
    input_width: float = spec(REQUIRED, "width σ of the input sets, as a fraction of s_max",
                              low=0.0, strict_low=True)
    output_levels: tuple[float, ...] = spec(REQUIRED,
                                            "output singletons Z, PS, PM, PB as fractions of "
                                            "k_max", low=0.0, high=1.0, min_size=1)
    rules: tuple[int, ...] = spec(REQUIRED, "rule table: for each input set, the "
                                  "index of its output set (NB->PB, ..., Z->Z, ..., PB->PB)",
                                  low=0, min_size=1)
    rbf_centres: tuple[float, ...] = spec(REQUIRED,
                                          "RBF centres c_j (shared by all inputs)", min_size=1)
    rbf_spreads: tuple[float, ...] = spec(REQUIRED, "RBF spreads σ_j",
                                          low=0.0, strict_low=True, min_size=1)
    eta: float = spec(REQUIRED, "learning rate η of the weight update", low=0.0,
                      symbol="η, seed 000")

    def check(self) -> None:
        check_rule_table("rules", self.rules, len(self.input_centres), "input set",
                         len(self.output_levels), "output_levels")
        if len(self.rbf_spreads) != len(self.rbf_centres):
            raise ParameterError("rbf_spreads", f"needs one spread per centre "
                                 f"({len(self.rbf_centres)}), got {len(self.rbf_spreads)}")


class RbfnnFuzzySmc(ControlLaw):
    kind = "rbfnn_fuzzy_smc"
    Params = RbfnnFuzzySmcParams
    signal_names = ("s", "K", "u_eq", "u_c")
    scalar_signal_names = ("W_norm",)
    step_kernel = staticmethod(rbfnn_fsmc_step)
    param_layout = RBFNN_FSMC

    def __init__(self, params: RbfnnFuzzySmcParams, joint_names, period_s, section="law",
                 model=None):
        super().__init__(params, joint_names, period_s, section, model)
        p = params
        self._lam = np.array(p.lam)
        s_max = np.array(p.s_max)[:, None]
        alpha = s_max * np.array(p.input_centres)[None, :]
        theta = np.array(p.k_max)[:, None] * np.array(p.output_levels)[list(p.rules)][None, :]
        self.fuzzy_k = GaussianSingletonFuzzy(alpha, np.broadcast_to(s_max * p.input_width,
                                                                      alpha.shape), theta)
        self.rbf = GaussianRBF(np.array(p.rbf_centres), np.array(p.rbf_spreads))
        f, rbf = self.fuzzy_k, self.rbf
        self.state_layout = StateLayout(StateField(
            "W", rbf.c.size * self.n, "the RBF network's output weights Ŵ (N·m), centre-major "
                                      "(the joints' weights for each centre)"))
        self.work_size = rbf.c.size
        self._packed = RBFNN_FSMC.pack(
            self.n, sigmoid_slope=p.sigmoid_slope, Ts_eta=period_s * p.eta,
            M=f.alpha.size // self.n,
            lam=self._lam, alpha=f.alpha,
            sigma=f.sigma, theta=f.theta, lo=f.lo, hi=f.hi, c=rbf.c,
            inv_two_sigma2=rbf.inv_two_sigma2)
