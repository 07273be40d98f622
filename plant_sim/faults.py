"""Seeded fault injection in the simulated plant (pure numpy): what a real sensor, network or
actuator does to a control loop. One ``numpy.random.Generator`` per plant, drawn in a fixed
order per sample, so a seeded run is repeatable (and the offline runner and the lockstep plant
node, which draw the same way, agree sample for sample).

- ``sensor_noise_std`` / ``velocity_noise_std``: Gaussian noise on the published positions
  [rad or m] / velocities [rad/s or m/s] (one value for all joints or one per joint)
- ``encoder_resolution``: positions quantised to this step (an encoder's count), after the noise
- ``drop_probability``: a state sample is not published (realtime only)
- ``delay_samples``: state samples are published this many periods late (realtime only)
- ``command_loss_probability``: an arriving command is lost; the previous one stays applied
  (realtime only)
- ``saturation``: the actuator clamps |u_i| to this limit [N·m, N or V] (0: none; with the
  plant's own ``limits.effort`` the lower one applies, :func:`plant_sim.simulator.actuator_limit`)
Ground truth is never faulted: it is what the evaluation compares with.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robotctl_ros.params import ParameterError, spec

#: faults that need a wall-clock loop: in lockstep a missing message would stall the pairing
REALTIME_ONLY = ("drop_probability", "delay_samples", "command_loss_probability")


@dataclass(frozen=True)
class FaultParams:
    seed: int = spec(0, "seed of the fault generator", low=0)
    sensor_noise_std: tuple[float, ...] = spec((0.0,), "position noise σ, one or per joint",
                                               unit="rad or m", low=0.0, min_size=1)
    velocity_noise_std: tuple[float, ...] = spec((0.0,), "velocity noise σ, one or per joint",
                                                 unit="rad/s or m/s", low=0.0, min_size=1)
    encoder_resolution: tuple[float, ...] = spec((0.0,), "position quantisation step, one or "
                                                 "per joint (0: none)", unit="rad or m",
                                                 low=0.0, min_size=1)
    drop_probability: float = spec(0.0, "probability a state sample is not published",
                                   low=0.0, high=1.0)
    delay_samples: int = spec(0, "state samples published this many periods late", low=0,
                              high=10000)
    command_loss_probability: float = spec(0.0, "probability an arriving command is lost",
                                           low=0.0, high=1.0)
    saturation: tuple[float, ...] = spec((0.0,), "actuator limit |u_i|, one or per joint "
                                         "(0: none)", unit="N·m, N or V", low=0.0, min_size=1)


def _per_joint(key: str, values: tuple[float, ...], n: int) -> np.ndarray:
    if len(values) not in (1, n):
        raise ParameterError(key, f"give 1 or {n} values (one per joint), got {len(values)}")
    return np.broadcast_to(np.array(values, dtype=float), (n,)).copy()


class FaultInjector:
    def __init__(self, p: FaultParams, n: int, realtime: bool, section: str = "faults"):
        self.p = p
        if not realtime:
            for key in REALTIME_ONLY:
                if getattr(p, key):
                    raise ParameterError(f"{section}.{key}", "needs mode realtime (in lockstep "
                                         "a missing state or command stalls the sample pairing)")
        self.rng = np.random.default_rng(p.seed)
        self.noise_q = _per_joint(f"{section}.sensor_noise_std", p.sensor_noise_std, n)
        self.noise_dq = _per_joint(f"{section}.velocity_noise_std", p.velocity_noise_std, n)
        self.resolution = _per_joint(f"{section}.encoder_resolution", p.encoder_resolution, n)
        limit = _per_joint(f"{section}.saturation", p.saturation, n)
        self.limit = np.where(limit > 0, limit, np.inf)
        # decided once: with no fault set, measure() costs nothing per sample
        self._noisy_q, self._noisy_dq = bool(self.noise_q.any()), bool(self.noise_dq.any())
        self._quantised = self.resolution > 0
        self._step = np.where(self._quantised, self.resolution, 1.0)
        self._any_quantised = bool(self._quantised.any())

    def measure(self, q: np.ndarray, dq: np.ndarray | None):
        """The published (q, q̇): noise, then quantisation of q."""
        if self._noisy_q:
            q = q + self.noise_q * self.rng.standard_normal(q.size)
        if self._any_quantised:
            q = np.where(self._quantised, np.round(q / self._step) * self._step, q)
        if dq is not None and self._noisy_dq:
            dq = dq + self.noise_dq * self.rng.standard_normal(dq.size)
        return q, dq

    def drop_state(self) -> bool:
        return self.p.drop_probability > 0 and self.rng.random() < self.p.drop_probability

    def lose_command(self) -> bool:
        return (self.p.command_loss_probability > 0
                and self.rng.random() < self.p.command_loss_probability)
