"""A task-space circle in a horizontal plane at constant orientation (seed 003, section 5):

    x_d(t) = [c_x + ρ sin ωt, c_y - ρ cos ωt, c_z, φ_x, φ_y, φ_z]

(starts at (c_x, c_y - ρ) heading +x, counter-clockwise seen from +z). Task coordinates
x = [p, φ] with R = Rz(φ_z) Ry(φ_y) Rx(φ_x) [m, rad]; seed 003: ρ = 0.2 m, x_d(0) = [0.4, -0.2,
0.4, π/2, π/4, 0]; the reconstruction's centre (0.4, 0, 0.4) and ω = π rad/s (contact at 0.27 s).
"""
from __future__ import annotations

from dataclasses import dataclass

from robotctl_ros.kernels.references import TASK_CIRCLE, task_circle_sample
from robotctl_ros.models.task_space import TASK_COORDINATES
from robotctl_ros.params import REQUIRED, spec
from robotctl_ros.reference.base import Reference


@dataclass(frozen=True)
class TaskCircleParams:
    centre: tuple[float, ...] = spec(REQUIRED, "circle centre (c_x, c_y, c_z)", unit="m", size=3)
    radius: float = spec(REQUIRED, "radius ρ", unit="m", low=0.0)
    omega: float = spec(REQUIRED, "angular rate ω", unit="rad/s")
    orientation: tuple[float, ...] = spec(REQUIRED, "constant (φ_x, φ_y, φ_z), ZYX",
                                          unit="rad", size=3)


class TaskCircle(Reference):
    kind = "task_circle"
    Params = TaskCircleParams
    sample_kernel = staticmethod(task_circle_sample)
    param_layout = TASK_CIRCLE

    def __init__(self, params: TaskCircleParams, n: int, section: str = "reference",
                 model=None):
        super().__init__(params, n, section, model)
        self._packed = TASK_CIRCLE.pack(centre=params.centre, radius=params.radius,
                                        omega=params.omega, orientation=params.orientation)

    def names(self, joint_names: tuple[str, ...]) -> tuple[str, ...]:
        return TASK_COORDINATES

    @property
    def size(self) -> int:
        """The six task coordinates, whatever the joint count."""
        return len(TASK_COORDINATES)

