"""What a desired-trajectory generator provides: q_d, q̇_d, q̈_d at time t."""
from __future__ import annotations

from typing import ClassVar, NamedTuple

import numpy as np

from robotctl_ros.kernels.layout import ParamLayout
from robotctl_ros.params import require_sizes
from robotctl_ros.registry import Registry


class Desired(NamedTuple):
    """Desired joint position, velocity and acceleration, each (n,)."""

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray


class Reference:
    """A desired trajectory: time t [s] to a :class:`Desired` sample (q_d, q̇_d, q̈_d); pure,
    no state. Declared under its ``kind`` in the entry-point group
    ``robotctl_ros.references``.

    Parameters
    ----------
    params : Params
        Its validated parameters (``reference.*`` of the controller node).
    n : int
        The coordinates it gives (the law's joints, or task coordinates).
    section : str
        The parameters' section, for errors.
    model : Model or None
        The nominal model, for a reference through the kinematics (an IK).

    Attributes
    ----------
    Params : type
        The parameter schema.
    relative : bool
        The samples are offsets from the posture measured at the first sample (``hold``).
    sample_kernel, param_layout
        The compiled ``sample(t, p, qd, dqd, ddqd)`` and the layout of its packed ``p``
        (:meth:`pack`), where it has one.

    Methods
    -------
    sample(t)
        The desired sample at t without a kernel.
    names(joint_names)
        The coordinates' names (the joints', or ``x``, ``y``, ... of a task-space one).

    Examples
    --------
    ::

        class MinJerk(Reference):
            Params = MinJerkParams

            def sample(self, t):
                ...
                return Desired(q, dq, ddq)
    """

    Params: ClassVar[type]
    kind: ClassVar[str]
    sample_kernel: ClassVar = None
    #: the fields of the kernel's packed parameters (:meth:`pack`), declared beside the kernel
    param_layout: ClassVar[ParamLayout | None] = None
    #: the samples are offsets from the posture the controller measures at its first sample
    #: (after each activation), not positions: ``hold`` (joint-space references only)
    relative: ClassVar[bool] = False

    def __init__(self, params, n: int, section: str = "reference", model=None):
        self.params = params
        self.n = n
        self.model = model
        require_sizes(params, {"joint": n}, section)

    def names(self, joint_names: tuple[str, ...]) -> tuple[str, ...]:
        """The coordinates the reference gives: the controller's joints (joint-space
        references) or task coordinates (task-space references override this)."""
        return tuple(joint_names)

    @property
    def size(self) -> int:
        """Entries of a sample: n, or the task coordinates of a task-space reference."""
        return self.n

    def pack(self) -> np.ndarray:
        """The packed parameters ``p`` of ``sample_kernel`` (laid out by ``param_layout``;
        packed once, in ``__init__``)."""
        return self._packed

    def sample(self, t: float) -> Desired:
        """q_d, q̇_d, q̈_d at t [s] (the kernel's, where the reference has one)."""
        out = np.empty((3, self.size))
        self.sample_kernel(float(t), self.pack(), out[0], out[1], out[2])
        return Desired(out[0], out[1], out[2])


REFERENCES: Registry[Reference] = Registry("reference", "references", Reference)
