"""A minimum-jerk move from q_start to q_goal in T seconds, then rest at q_goal:

    q_d(t) = q_start + (q_goal - q_start) s(τ),  s = 10 τ³ - 15 τ⁴ + 6 τ⁵,  τ = min(t / T, 1)
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robotctl_ros.params import REQUIRED, spec
from robotctl_ros.reference import Desired, Reference


@dataclass(frozen=True)
class MinJerkParams:
    q_start: tuple[float, ...] = spec(REQUIRED, "start per joint", unit="rad or m", per="joint")
    q_goal: tuple[float, ...] = spec(REQUIRED, "goal per joint", unit="rad or m", per="joint")
    duration_s: float = spec(REQUIRED, "duration T of the move", unit="s", low=0.0,
                             strict_low=True)


class MinJerk(Reference):
    Params = MinJerkParams

    def sample(self, t: float) -> Desired:
        p = self.params
        T = p.duration_s
        tau = min(max(t / T, 0.0), 1.0)
        s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
        ds = 30.0 * tau**2 * (1.0 - tau) ** 2 / T
        dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / T**2
        d = np.array(p.q_goal) - np.array(p.q_start)
        return Desired(np.array(p.q_start) + d * s, d * ds, d * dds)
