"""q_d,i(t) = offset_i + amplitude_i sin(omega_i t + phase_i).

Seed 000 (docs/models/scara_and_planar.md A.2): offset 1, amplitude 0.1, omega π for all three
SCARA joints.
"""
from __future__ import annotations

from dataclasses import dataclass

from robotctl_ros.kernels.references import SINUSOID, sinusoid_sample
from robotctl_ros.params import REQUIRED, spec
from robotctl_ros.reference.base import Reference


@dataclass(frozen=True)
class SinusoidParams:
    offset: tuple[float, ...] = spec(REQUIRED, "offset per joint", unit="rad or m", per="joint")
    amplitude: tuple[float, ...] = spec(REQUIRED, "amplitude per joint",
                                        unit="rad or m", per="joint")
    omega: tuple[float, ...] = spec(REQUIRED, "angular frequency per joint",
                                    unit="rad/s", per="joint")
    phase: tuple[float, ...] = spec((0.0, 0.0, 0.0), "phase per joint", unit="rad", per="joint")


class Sinusoid(Reference):
    kind = "sinusoid"
    Params = SinusoidParams
    sample_kernel = staticmethod(sinusoid_sample)
    param_layout = SINUSOID

    def __init__(self, params: SinusoidParams, n: int, section: str = "reference", model=None):
        super().__init__(params, n, section, model)
        self._packed = SINUSOID.pack(self.n, offset=params.offset, amplitude=params.amplitude,
                                     omega=params.omega, phase=params.phase)
