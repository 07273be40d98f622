"""A straight task-space segment with a quintic time law (docs/models/flexible_arms.md B.2.3,
the commanded x_c of the impedance trajectory):

    x_c(t) = start + (end - start) s(τ),  s = 10τ³ - 15τ⁴ + 6τ⁵,  τ = clip((t - t0)/T, 0, 1)

(rest to rest: ẋ_c = ẍ_c = 0 at both ends; start = end gives a constant command). The
coordinates are task coordinates the plant's ground truth names (``coordinates``) [m].
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robotctl_ros.kernels.references import TASK_LINE, task_line_sample
from robotctl_ros.params import REQUIRED, ParameterError, spec
from robotctl_ros.reference.base import Reference


@dataclass(frozen=True)
class TaskLineParams:
    coordinates: tuple[str, ...] = spec(REQUIRED, "task coordinate names (in the plant's "
                                        "ground truth)", min_size=1)
    start: tuple[float, ...] = spec(REQUIRED, "x_c before t0", unit="m")
    end: tuple[float, ...] = spec(REQUIRED, "x_c after t0 + T", unit="m")
    t0: float = spec(0.0, "motion start", unit="s", low=0.0)
    T: float = spec(1.0, "motion duration", unit="s", low=0.0, strict_low=True)


class TaskLine(Reference):
    kind = "task_line"
    Params = TaskLineParams
    sample_kernel = staticmethod(task_line_sample)
    param_layout = TASK_LINE

    def __init__(self, params: TaskLineParams, n: int, section: str = "reference",
                 model=None):
        super().__init__(params, n, section, model)
        for name in ("start", "end"):
            if len(getattr(params, name)) != len(params.coordinates):
                raise ParameterError(f"{section}.{name}", f"expected "
                                     f"{len(params.coordinates)} values (one per coordinate)")
        start = np.array(params.start, dtype=float)
        self._packed = TASK_LINE.pack(t0=params.t0, T=params.T, start=start,
                                      delta=np.array(params.end, dtype=float) - start)

    def names(self, joint_names: tuple[str, ...]) -> tuple[str, ...]:
        return tuple(self.params.coordinates)

    @property
    def size(self) -> int:
        return len(self.params.coordinates)

