"""Integral sliding-mode control with a nominal computed-torque part (seed 001, 3.2), and its
adaptive fuzzy version (AFISMC).

    e = θ - θ_d, ė = θ̇ - θ̇_d
    s = ė + z,  ż = K_p ė + K_i e,  z(0) = -ė(0)  =>  s(0) = 0       (3.46, 3.47, 3.49-3.53)
    τ_eq = M0(θ)(θ̈_d - K_p ė - K_i e) + C0(θ, θ̇) θ̇ + G0(θ)            (3.51, 3.57, 3.58)
    τ_1  = -K_s sat(s/Φ)                                             (3.48, 3.55)
    τ    = τ_eq + τ_1                                                (3.59, 3.60)

ISMC: fixed K_p, K_i, K_s, Φ. AFISMC (3.2.2): K_p, K_i from a Mamdani tuner on (e, ė) with
the 25 printed rules, and τ_1 = -(K̄_s / y_Ks(s_max)) y_Ks(s) from a Mamdani tuner on s with seven
sets (its output is the saturated switching term itself: a signed output cannot multiply sat(s),
docs/models/scara_and_planar.md B.3 item 8). The reconstruction divides by the universe bound 0.01
instead; the centroid of the edge set is only 0.891 of it, so that reading caps the switching
torque at 0.891 K̄_s and lets joint 1 of the perturbed arm leave the boundary layer (README).
Law state: z, (n,) (and a flag: started); z is set to -ė at the first sample.
Discretisation: z_{k+1} = z_k + Ts (K_p ė_k + K_i e_k), with the gains of sample k.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robotctl_ros.blocks.mamdani import Mamdani, TriangularSets
from robotctl_ros.control.base import ControlLaw
from robotctl_ros.control.baselines import model_kernel
from robotctl_ros.control.state import StateField, StateLayout
from robotctl_ros.kernels.planar import ISMC, ismc_step
from robotctl_ros.models import Model
from robotctl_ros.params import REQUIRED, ParameterError, check_rule_table, spec


@dataclass(frozen=True)
class IsmcParams:
    kp: tuple[float, ...] = spec(REQUIRED, "K_p of the integral surface, per joint", unit="1/s",
                                 low=0.0, strict_low=True, min_size=1, per="joint",
                                 symbol="K_p, seed 001 (3.47)")
    ki: tuple[float, ...] = spec(REQUIRED, "K_i of the integral surface, per joint",
                                 unit="1/s^2", low=0.0, strict_low=True, min_size=1, per="joint",
                                 symbol="K_i, seed 001 (3.47)")
    ks: tuple[float, ...] = spec(REQUIRED, "switching gain K_s, per joint", unit="N·m",
                                 low=0.0, min_size=1, per="joint", symbol="K_s, seed 001")
    phi: float = spec(REQUIRED, "boundary layer Φ of sat(s/Φ)", unit="rad/s", low=0.0,
                      strict_low=True, symbol="Φ, seed 001")


class IntegralSmcBase(ControlLaw):
    """The integral-sliding-mode structure (the template ``ismc_step`` on the nominal model's
    inverse dynamics: the planar arm's, a URDF arm's, any model's with a compiled one);
    subclasses choose the gains and the switching."""

    model_type = Model
    signal_names = ("s", "Kp", "Ki", "tau_eq", "tau_1")
    param_layout = ISMC
    state_layout = StateLayout(
        StateField("z", "joint", "the integral term of s = ė + z, ż = K_p ė + K_i e (rad/s), "
                                 "-ė(0) at the first sample"),
        StateField("started", 1, "0 before the first sample, then 1"))

    def _pack(self, phi: float, kp, ki, ks, tuners: tuple = (), kp_offset=0.0, kp_scale=0.0,
              ki_offset=0.0, ki_scale=0.0) -> None:
        """Pack :data:`~robotctl_ros.kernels.planar.ISMC`: adaptive (AFISMC) with tuners."""
        blocks = [t.pack() for t in tuners] or [()] * 3
        self.step_kernel = model_kernel(self, ismc_step)
        work_at = 3 * self.n + max([t.work_size for t in tuners], default=0)
        self.work_size = work_at + self.model.work_size
        self._packed = ISMC.pack(
            self.n, adaptive=float(bool(tuners)), Ts=self.Ts, Phi=phi, kp_offset=kp_offset,
            kp_scale=kp_scale, ki_offset=ki_offset, ki_scale=ki_scale, model=self.model.pack(),
            kp=kp, ki=ki, ks=ks, kp_tuner=blocks[0], ki_tuner=blocks[1], ks_tuner=blocks[2],
            work_at=work_at)


class Ismc(IntegralSmcBase):
    kind = "ismc"
    Params = IsmcParams

    def __init__(self, params: IsmcParams, joint_names, period_s, section="law", model=None):
        super().__init__(params, joint_names, period_s, section, model)
        self._pack(params.phi, params.kp, params.ki, params.ks)


@dataclass(frozen=True)
class AfismcParams:
    gain_input_centres: tuple[float, ...] = spec(REQUIRED, "centres of the 5 sets NB, N, Z, P, "
                                                 "PB on e and ė (inputs clipped to their "
                                                 "range)", unit="rad, rad/s", min_size=2)
    gain_input_half_width: float = spec(REQUIRED, "half-width of the e, ė sets",
                                        unit="rad, rad/s", low=0.0, strict_low=True)
    gain_output_centres: tuple[float, ...] = spec(REQUIRED, "centres of the output sets Z, PS, "
                                                  "PM, P, PB on the normalised gain y",
                                                  min_size=2)
    gain_output_half_width: float = spec(REQUIRED, "half-width of the output sets", low=0.0,
                                         strict_low=True)
    kp_rules: tuple[int, ...] = spec(REQUIRED, "K_p rule table, ė-major (row ė, column e), "
                                     "entries index gain_output_centres", low=0, min_size=1)
    ki_rules: tuple[int, ...] = spec(REQUIRED, "K_i rule table, same layout", low=0,
                                     min_size=1)
    kp_offset: float = spec(REQUIRED, "K_p = kp_offset + kp_scale·y_p", unit="1/s", low=0.0)
    kp_scale: float = spec(REQUIRED, "see kp_offset", unit="1/s", low=0.0)
    ki_offset: float = spec(REQUIRED, "K_i = ki_offset + ki_scale·y_i", unit="1/s^2", low=0.0)
    ki_scale: float = spec(REQUIRED, "see ki_offset", unit="1/s^2", low=0.0)
    ks_centres: tuple[float, ...] = spec(REQUIRED, "centres of the 7 sets on s and on y_Ks "
                                         "(NB..PB, LL..LR)", unit="rad/s", min_size=2)
    ks_half_width: float = spec(REQUIRED, "half-width of the s and y_Ks sets", unit="rad/s",
                                low=0.0, strict_low=True)
    ks_rules: tuple[int, ...] = spec(REQUIRED, "K_s rule table: output set of each s set",
                                     low=0, min_size=1)
    ks_bar: tuple[float, ...] = spec(REQUIRED, "K̄_s: τ_1 = -(K̄_s / y_Ks(s_max))·y_Ks(s), "
                                     "per joint", unit="N·m", low=0.0, min_size=1, per="joint")

    def check(self) -> None:
        m = len(self.gain_input_centres)
        for key in ("kp_rules", "ki_rules"):
            check_rule_table(key, getattr(self, key), m * m, f"pair of the {m}×{m} e and ė "
                             "sets", len(self.gain_output_centres), "gain_output_centres")
        check_rule_table("ks_rules", self.ks_rules, len(self.ks_centres), "s set",
                         len(self.ks_centres), "the s output sets")
        for key in ("gain_input_centres", "gain_output_centres", "ks_centres"):
            values = getattr(self, key)
            if any(b <= a for a, b in zip(values, values[1:], strict=False)):
                raise ParameterError(key, "centres must increase strictly")


class Afismc(IntegralSmcBase):
    kind = "afismc"
    Params = AfismcParams

    def __init__(self, params: AfismcParams, joint_names, period_s, section="law", model=None):
        super().__init__(params, joint_names, period_s, section, model)
        p = params
        m = len(p.gain_input_centres)
        e_sets = TriangularSets(p.gain_input_centres, p.gain_input_half_width)
        out = TriangularSets(p.gain_output_centres, p.gain_output_half_width)
        # the printed tables are ė-major; Mamdani's first input indexes rows, so inputs (ė, e)
        self.kp_tuner = Mamdani([e_sets, e_sets], np.reshape(p.kp_rules, (m, m)), out)
        self.ki_tuner = Mamdani([e_sets, e_sets], np.reshape(p.ki_rules, (m, m)), out)
        s_sets = TriangularSets(p.ks_centres, p.ks_half_width)
        self.ks_tuner = Mamdani([s_sets], p.ks_rules, s_sets)
        # normalise by the largest output the tuner reaches (the edge set's centroid, 0.891 of
        # the universe here), so that K̄_s is the switching authority, as K_s is for ISMC
        y_max = float(self.ks_tuner(np.array([p.ks_centres[-1]]))[0])
        if not y_max > 0:
            raise ParameterError(f"{section}.ks_rules", "the K_s tuner's output at s = "
                                 f"{p.ks_centres[-1]} is {y_max}, not > 0")
        self._ks_gain = np.array(p.ks_bar) / y_max
        zeros = np.zeros(self.n)
        self._pack(1.0, zeros, zeros, self._ks_gain, (self.kp_tuner, self.ki_tuner, self.ks_tuner),
                   p.kp_offset, p.kp_scale, p.ki_offset, p.ki_scale)

    def gains(self, e, de):
        """(K_p, K_i) the tuners give at errors e, ė (what the kernel computes)."""
        p = self.params
        return (p.kp_offset + p.kp_scale * self.kp_tuner(de, e),
                p.ki_offset + p.ki_scale * self.ki_tuner(de, e))
