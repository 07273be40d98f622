"""A task-space circle of the planar arm turned into joint references through the inverse
kinematics (seed 001 method; circle PROPOSED in the docs/models/scara_and_planar.md B.2):

    X = cx + r cos(ωt), Y = cy + r sin(ωt), φ = φ0
    θ_d = IK(X, Y, φ; elbow),  θ̇_d = J⁻¹ ẋ_d,  θ̈_d = J⁻¹ (ẍ_d - J̇ θ̇_d)
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robotctl_ros.kernels.planar import PLANAR_CIRCLE, circle_sample
from robotctl_ros.models.planar3 import KinematicsError, Planar3Model
from robotctl_ros.params import REQUIRED, ParameterError, spec
from robotctl_ros.reference.base import Reference


@dataclass(frozen=True)
class PlanarCircleParams:
    centre: tuple[float, ...] = spec(REQUIRED, "circle centre (cx, cy)", unit="m", size=2)
    radius: float = spec(REQUIRED, "circle radius r", unit="m", low=0.0)
    omega: float = spec(REQUIRED, "angular rate ω along the circle", unit="rad/s")
    phi: float = spec(REQUIRED, "end-effector orientation φ0", unit="rad")
    elbow: int = spec(REQUIRED, "IK branch: +1 (θ2 in [0, π]) or -1", low=-1, high=1)

    def check(self) -> None:
        if self.elbow not in (1, -1):
            raise ParameterError("elbow", f"must be +1 or -1, got {self.elbow}")


class PlanarCircle(Reference):
    kind = "planar_circle"
    Params = PlanarCircleParams
    sample_kernel = staticmethod(circle_sample)
    param_layout = PLANAR_CIRCLE

    def __init__(self, params: PlanarCircleParams, n: int, section: str = "reference",
                 model=None):
        super().__init__(params, n, section, model)
        if not isinstance(model, Planar3Model):
            raise ParameterError("nominal.kind", "reference 'planar_circle' needs the "
                                 "'planar3' nominal model")
        self._packed = PLANAR_CIRCLE.pack(centre=params.centre, radius=params.radius,
                                          omega=params.omega, phi=params.phi,
                                          elbow=params.elbow, L=model.p.L)
        # the whole circle must be reachable and away from singularities
        for t in np.linspace(0.0, 2 * np.pi / max(abs(params.omega), 1e-9), 73):
            try:
                model.check_regular(self._ik(t)[0])
            except KinematicsError as err:
                raise ParameterError(section, f"circle not trackable: {err}") from None

    def _ik(self, t: float):
        """θ on the circle at t (the Python kinematics, for the trackability check)."""
        p = self.params
        x = np.array([p.centre[0] + p.radius * np.cos(p.omega * t),
                      p.centre[1] + p.radius * np.sin(p.omega * t), p.phi])
        return (self.model.inverse_kinematics(x, p.elbow),)
