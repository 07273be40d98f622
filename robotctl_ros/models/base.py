"""The interface of a model: what a plant integrates and what a controller may assume as its
nominal model (``nominal.kind``; its values may differ from the plant's true ones)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from robotctl_ros.kernels.layout import ParamLayout


@dataclass
class ModelData:
    """What a model's algorithms write: the scratch of its kernels (``work_size`` entries),
    owned by the caller (:meth:`Model.create_data`), as Pinocchio's ``Data`` beside its
    ``Model``: the model itself never changes once loaded, so one model serves any number of
    callers, each with its own data."""

    work: np.ndarray


class Model:
    """Base of the models. ``Params`` is the schema of the values, ``n`` the coordinates (joints
    and, for a flexible arm, modes); :meth:`pack` the values as the kernels read them. A law
    that needs a model declares the class it needs (``ControlLaw.model_type``): this base for
    any model, or a subclass for a law that reads a particular arm's kinematics."""

    kind: ClassVar[str]
    Params: ClassVar[type]
    n: int
    #: the fields of :meth:`pack`'s vector, declared beside the model's kernels
    param_layout: ClassVar[ParamLayout | None] = None
    #: compiled τ = M(q) a + C(q, q̇) q̇ + g(q), ``(mp, q, dq, a, w, tau)`` with ``w`` a scratch
    #: of :attr:`work_size` entries; None where the model has none (the baselines and the
    #: integral sliding mode need it: :mod:`robotctl_ros.kernels.baselines`)
    inverse_dynamics_kernel: ClassVar = None
    #: compiled ``(mp, q, w, x, xo, J, jo)``: the tool pose x = [p, φ] (R = Rz Ry Rx) and its
    #: analytical Jacobian J_a (6 × n, row-major); None where the model has no tool frame (the
    #: task-space laws need it)
    task_kinematics_kernel: ClassVar = None
    #: scratch entries of the model's kernels
    work_size: int = 0
    #: the joints the model is of, in its order, where it names them (a URDF chain's): a
    #: controller's joints must be these
    joint_names: tuple[str, ...] | None = None

    def __init__(self, p) -> None:
        self.p = p

    def pack(self) -> np.ndarray:
        """The packed parameters of the model's kernels (laid out by ``param_layout``)."""
        raise NotImplementedError

    def create_data(self) -> ModelData:
        """A new data object for this model's algorithms (one per caller that keeps it)."""
        return ModelData(np.zeros(self.work_size))

    def _work(self, data: ModelData | None) -> np.ndarray:
        """The caller's scratch, or a fresh one for a call that brings none."""
        return (data if data is not None else self.create_data()).work

    def default_limits(self) -> dict[str, tuple[float, ...]]:
        """Defaults of the controller's ``limits.*`` the model knows (a URDF's), by field of
        :class:`~robotctl_ros.control.limits.CommandLimits`; none by default."""
        return {}
