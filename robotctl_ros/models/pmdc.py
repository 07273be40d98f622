"""Permanent-magnet DC motors with gears, one per joint (seed 003, eq. 2-4;
docs/models/puma_pmdc.md 1.4):

    J_m r⁻¹ q̈ + B_m r⁻¹ q̇ + r τ_l = K_m I_a          (mechanical, at the motor shaft)
    L İ_a + R I_a + K_b r⁻¹ q̇ = u_a,  u_a = sat(v)    (armature circuit, amplifier limit v_max)

q = r θ_m (r < 1: joint/motor speed ratio). At the joint the motor delivers
τ_l = K_m r⁻¹ I_a - J_m r⁻² q̈ - B_m r⁻² q̇: the rotor inertia J_m r⁻² is the armature the link
dynamics carry on their diagonal. Every value is per joint and comes from the scenario YAML
(the reconstruction's set S2 is PROPOSED; the paper's motor table [38] was not recovered).
Units: Ω, H, V·s/rad, N·m/A, kg·m², N·m·s/rad, V, A.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robotctl_ros.params import REQUIRED, require_size, spec


@dataclass(frozen=True)
class PmdcParams:
    R: tuple[float, ...] = spec(REQUIRED, "armature resistance", unit="Ω", low=0.0,
                                strict_low=True, min_size=1)
    L: tuple[float, ...] = spec(REQUIRED, "armature inductance", unit="H", low=0.0,
                                strict_low=True, min_size=1)
    K_b: tuple[float, ...] = spec(REQUIRED, "back-EMF constant", unit="V·s/rad", low=0.0,
                                  strict_low=True, min_size=1)
    K_m: tuple[float, ...] = spec(REQUIRED, "torque constant", unit="N·m/A", low=0.0,
                                  strict_low=True, min_size=1)
    J_m: tuple[float, ...] = spec(REQUIRED, "rotor inertia", unit="kg·m^2", low=0.0,
                                  min_size=1)
    B_m: tuple[float, ...] = spec(REQUIRED, "motor viscous friction", unit="N·m·s/rad",
                                  low=0.0, min_size=1)
    r: tuple[float, ...] = spec(REQUIRED, "gear ratio r = q / θ_m", low=0.0, strict_low=True,
                                min_size=1)
    v_max: float = spec(REQUIRED, "amplifier limit |u_a| <= v_max (seed 003: 60 V)", unit="V",
                        low=0.0, strict_low=True)


class PmdcDrives:
    """The motors of all joints as arrays, with the joint-side values the equations use (the
    equations themselves run in the kernels of :mod:`robotctl_ros.kernels.puma`)."""

    def __init__(self, p: PmdcParams, n: int, section: str = "motors"):
        for name in ("R", "L", "K_b", "K_m", "J_m", "B_m", "r"):
            require_size(f"{section}.{name}", getattr(p, name), n, "joint")
        self.p = p
        self.R, self.L = np.array(p.R), np.array(p.L)
        self.K_b, self.K_m, self.r = np.array(p.K_b), np.array(p.K_m), np.array(p.r)
        self.armature = np.array(p.J_m) / self.r**2            # J_m r⁻² [kg·m²]
        self.viscous = np.array(p.B_m) / self.r**2              # B_m r⁻² [N·m·s/rad]
        self.torque_per_amp = self.K_m / self.r                 # K_m r⁻¹ [N·m/A]
        self.emf_per_rate = self.K_b / self.r                   # K_b r⁻¹ [V·s/rad]
