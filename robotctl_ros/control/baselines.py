"""The model-based baselines of arm control, on any nominal model with compiled inverse
dynamics (the URDF arms, the SCARA, the planar arm):

    PD + gravity:      τ = -K_p (q - q_d) - K_d (q̇ - q̇_d) + ĝ(q)
    computed torque:   τ = M̂(q) v + Ĉ(q, q̇) q̇ + ĝ(q),  v = q̈_d - K_d ė - K_p e

(computed torque makes ë + K_d ė + K_p e = 0 where the nominal model is exact: K_p = ω², K_d =
2ζω per joint). The sample is a kernel of :mod:`robotctl_ros.kernels.baselines`, instantiated
for the nominal model's inverse dynamics.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from robotctl_ros.control.base import ControlLaw
from robotctl_ros.kernels import baselines as kernels
from robotctl_ros.kernels.bind import bind
from robotctl_ros.models import Model
from robotctl_ros.params import REQUIRED, ParameterError, spec


def model_kernel(law: ControlLaw, template):
    """The law's step ``template`` bound to its nominal model's inverse dynamics (compiled
    once per model kind and law, cached); a ParameterError where the model has none or other
    joints."""
    model = law.model
    kernel = type(model).inverse_dynamics_kernel
    if kernel is None:
        raise ParameterError("nominal.kind", f"law '{law.kind}' needs a nominal model with "
                             f"compiled inverse dynamics (urdf, scara, planar3), got "
                             f"'{model.kind}'")
    if model.n != law.n:
        raise ParameterError("nominal", f"the nominal '{model.kind}' model has {model.n} "
                             f"joints, the controller {law.n}")
    bound = bind([template], {"inverse_dynamics": kernel})
    return getattr(bound, template.__name__)


@dataclass(frozen=True)
class PdGravityParams:
    kp: tuple[float, ...] = spec(REQUIRED, "proportional gain K_p per joint",
                                 unit="N·m/rad (N/m)", low=0.0, min_size=1, per="joint",
                                 symbol="K_p")
    kd: tuple[float, ...] = spec(REQUIRED, "derivative gain K_d per joint",
                                 unit="N·m·s/rad (N·s/m)", low=0.0, min_size=1, per="joint",
                                 symbol="K_d")


@dataclass(frozen=True)
class ComputedTorqueParams:
    kp: tuple[float, ...] = spec(REQUIRED, "K_p per joint: ω² of the error dynamics",
                                 unit="1/s^2", low=0.0, min_size=1, per="joint",
                                 symbol="K_p")
    kd: tuple[float, ...] = spec(REQUIRED, "K_d per joint: 2ζω", unit="1/s", low=0.0,
                                 min_size=1, per="joint", symbol="K_d")


class ModelBaseline(ControlLaw):
    """A baseline on the nominal model's inverse dynamics (the class's ``TEMPLATE``)."""

    model_type = Model
    param_layout = kernels.BASELINE
    TEMPLATE: ClassVar

    def __init__(self, params, joint_names, period_s, section="law", model=None):
        super().__init__(params, joint_names, period_s, section, model)
        self.step_kernel = model_kernel(self, type(self).TEMPLATE)
        self.work_size = 2 * self.n + model.work_size
        self._packed = kernels.BASELINE.pack(self.n, kp=params.kp, kd=params.kd,
                                             model=model.pack())


class PdGravity(ModelBaseline):
    kind = "pd_gravity"
    Params = PdGravityParams
    signal_names = ("e", "g")
    TEMPLATE = kernels.pd_gravity_step


class ComputedTorque(ModelBaseline):
    kind = "computed_torque"
    Params = ComputedTorqueParams
    signal_names = ("e", "v")
    TEMPLATE = kernels.computed_torque_step
