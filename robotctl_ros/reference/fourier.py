"""``fourier``: periodic excitation for identification, the finite Fourier series of Swevers et
al. (1997) per joint (the kernel ``fourier_sample``):

    q_d,i(t) = q_i0 + Σ_{l=1..L} (a_il sin(l ω_f t) - b_il cos(l ω_f t)) / (l ω_f)

``robotctl excite`` designs the coefficients for an arm (:mod:`robotctl_ros.identify.
excitation`): the stacked regressor well conditioned, the motion inside the limits, starting
at rest at q_i0.
"""
from __future__ import annotations

from dataclasses import dataclass

from robotctl_ros.kernels.references import FOURIER, fourier_sample
from robotctl_ros.params import REQUIRED, ParameterError, spec
from robotctl_ros.reference.base import Reference


@dataclass(frozen=True)
class FourierParams:
    omega_f: float = spec(REQUIRED, "ω_f, the base frequency (period 2π/ω_f)", unit="rad/s",
                          low=0.0, strict_low=True, high=1e4, symbol="ω_f")
    offset: tuple[float, ...] = spec(REQUIRED, "q_i0 per joint, the motion's centre",
                                     unit="rad or m", per="joint", symbol="q_i0")
    a: tuple[float, ...] = spec(REQUIRED, "a_il, L per joint (joint-major)", unit="rad/s or "
                                "m/s", min_size=1, symbol="a_il")
    b: tuple[float, ...] = spec(REQUIRED, "b_il, L per joint (joint-major)", unit="rad/s or "
                                "m/s", min_size=1, symbol="b_il")


class FourierSeries(Reference):
    kind = "fourier"
    Params = FourierParams
    sample_kernel = staticmethod(fourier_sample)
    param_layout = FOURIER

    def __init__(self, params: FourierParams, n: int, section: str = "reference",
                 model=None):
        super().__init__(params, n, section, model)
        if len(params.a) % n or len(params.b) != len(params.a):
            raise ParameterError(f"{section}.b" if len(params.a) % n == 0 else f"{section}.a",
                                 f"a and b need L values per joint ({n} joints) each, got "
                                 f"{len(params.a)} and {len(params.b)}")
        self.harmonics = len(params.a) // n
        self._packed = FOURIER.pack(n, omega_f=params.omega_f, offset=params.offset,
                                    coefficients=list(params.a) + list(params.b))
