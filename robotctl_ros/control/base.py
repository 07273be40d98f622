"""The interface every control law implements.

A law is a pure discrete-time system ``step(t, state, measured, desired) -> (state, u, signals)``:
its state is explicit data passed in and returned, it reads no clock, topic or global, so the
offline runner, the lockstep ROS run and a replay give the same numbers.
"""
from __future__ import annotations

from typing import Any, ClassVar, NamedTuple

import numpy as np

from robotctl_ros.params import ParameterError
from robotctl_ros.reference import Desired
from robotctl_ros.registry import Registry


class ControlLawError(ValueError):
    """The law cannot produce a command for this sample (e.g. a barrier Lyapunov function's
    constraint is violated, where the law is undefined); the message says why."""


class Measured(NamedTuple):
    """Measured joint positions [rad or m] and velocities [rad/s or m/s], each (n,); the
    ``effort`` of joint_states (torques, or armature currents [A] of a motor-driven plant) and
    the external ``wrench`` (fx, fy, fz, tx, ty, tz) [N, N·m], for the laws that read them."""

    q: np.ndarray
    dq: np.ndarray
    effort: np.ndarray | None = None
    wrench: np.ndarray | None = None


class ControlLaw:
    """Base of the laws. Subclasses set ``Params`` and ``signal_names`` and implement
    :meth:`initial_state` and :meth:`step`.

    ``signal_names`` are per-joint internal signals (published as ``<name>.<joint>``);
    ``scalar_signal_names`` are signals that are not per joint (published as ``<name>``).
    """

    Params: ClassVar[type]
    kind: ClassVar[str]
    output: ClassVar[str] = "effort"
    signal_names: ClassVar[tuple[str, ...]] = ()
    scalar_signal_names: ClassVar[tuple[str, ...]] = ()

    #: whether the law needs a nominal model (the controller's ``nominal`` section)
    needs_model: ClassVar[bool] = False
    #: whether the law reads the effort of joint_states / the ``wrench`` topic
    needs_effort: ClassVar[bool] = False
    needs_wrench: ClassVar[bool] = False

    def __init__(self, params, joint_names: tuple[str, ...], period_s: float,
                 section: str = "law", model=None):
        self.params = params
        self.joint_names = tuple(joint_names)
        self.n = len(joint_names)
        self.Ts = period_s
        if self.needs_model and model is None:
            raise ParameterError("nominal.kind", f"law '{self.kind}' needs a nominal model")
        self.model = model

    @property
    def signal_labels(self) -> tuple[str, ...]:
        """Labels of the flat signal vector returned by :meth:`step`, joint-major per name."""
        return tuple(f"{s}.{j}" for s in self.signal_names for j in self.joint_names) + \
            self.scalar_signal_names

    def initial_state(self) -> Any:
        raise NotImplementedError

    def safe_command(self) -> np.ndarray:
        """What a controller sends once when it stops commanding (deactivation): zero effort
        or zero voltage, (n,)."""
        return np.zeros(self.n)

    def step(self, t: float, state: Any, measured: Measured,
             desired: Desired) -> tuple[Any, np.ndarray, np.ndarray]:
        """(next state, u (n,), signals (len(signal_labels),)) for the sample at time t [s]."""
        raise NotImplementedError


LAWS: Registry[ControlLaw] = Registry("control law")
