"""The interface of a state observer and of the observer node's own settings.

An observer estimates the unmeasured rates of the plant's coordinates from the measured
positions and the input applied; the observer node's ``kind`` selects one by its name in the
entry-point group ``robotctl_ros.observers`` (:mod:`robotctl_ros.registry`). Its parameters sit
beside the node's own (``kind``, ``state_timeout_s``, ``autostart``, ``qos``) at the top level
of the observer node.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from robotctl_ros.kernels.layout import ParamLayout
from robotctl_ros.params import ParameterError, build, numerically_sound, reject_unknown, spec
from robotctl_ros.qos import ObserverQos
from robotctl_ros.registry import Registry
from robotctl_ros.retune import split_schedule


@dataclass(frozen=True)
class ObserverNodeParams:
    kind: str = spec("flexible_link", "the observer (its name in the entry-point group "
                     "robotctl_ros.observers)")
    state_timeout_s: float = spec(0.5, "joint states older than this are refused as stale",
                                  unit="s", low=0.0, strict_low=True)
    autostart: bool = spec(True, "configure and activate at start (false: wait for the "
                           "lifecycle transitions)")
    qos: ObserverQos = spec(ObserverQos, "QoS of the observer's topics")


class Observer:
    """Base of the state observers: from measured positions and the applied effort, the
    estimate x̂ = [x̂1 (n), x̂2 (n)] of positions and rates. Declared under its ``kind`` in
    the entry-point group ``robotctl_ros.observers``; the observer node publishes x̂ on
    ``observer/joint_states``.

    Attributes
    ----------
    Params : type
        The parameter schema (the observer node's section).
    joint_names : tuple of str
        The n coordinates it estimates, matched by name in ``joint_states``.
    x_hat : numpy.ndarray
        The estimate (2n,) [rad, m; rad/s, m/s].
    advance_kernel, param_layout
        The compiled step the closed loop inlines (:mod:`robotctl_ros.kernels.loop`) and the
        layout of its packed ``p`` (:meth:`pack`); None: a scenario with this observer runs
        sample by sample.

    Methods
    -------
    step(t_ns, x1, tau)
        x̂ at sample time t_ns [ns] from positions x1 and the applied effort τ.
    reset()
        x̂ back to x̂_0 (at each activation).
    adopt(new)
        Changed values from the next sample, the estimate kept.
    """

    kind: ClassVar[str]
    Params: ClassVar[type]
    advance_kernel: ClassVar = None
    #: the fields of the kernel's packed parameters (:meth:`pack`), declared beside the kernel
    param_layout: ClassVar[ParamLayout | None] = None
    joint_names: tuple[str, ...]
    n: int
    x_hat: np.ndarray

    def reset(self) -> None:
        """Back to x̂(0) with no previous sample (a new run)."""
        raise NotImplementedError

    def step(self, t_ns: int, x1: np.ndarray, tau: float) -> np.ndarray:
        """x̂ at stamp ``t_ns`` [ns] given the positions x1 (n,) measured then and the input
        τ applied since the previous sample; a repeated stamp returns the same estimate."""
        raise NotImplementedError

    def pack(self) -> np.ndarray:
        """The packed parameters of ``advance_kernel`` (laid out by ``param_layout``; packed
        once, in ``__init__``)."""
        return self._packed

    #: what the estimate carries from sample to sample (kept when values change while running)
    state_fields: ClassVar[tuple[str, ...]] = ("x_hat", "_last")

    def adopt(self, new: Observer) -> None:
        """Estimate on with ``new``'s values (changed while running, :mod:`robotctl_ros.retune`),
        from the estimate reached: its state fields kept, everything else ``new``'s."""
        kept = {k: self.__dict__[k] for k in self.state_fields if k in self.__dict__}
        self.__dict__.update(new.__dict__)
        self.__dict__.update(kept)


OBSERVERS: Registry[Observer] = Registry("observer", "observers", Observer)


def parse_observer_node(flat: Mapping[str, Any], node: str = "observer",
                        ignore: tuple[str, ...] = ()) -> tuple[ObserverNodeParams, Observer]:
    """Validate an observer node's flat parameters into its settings and a ready observer."""
    used: set[str] = set()
    try:
        flat = split_schedule(flat, "observer")[0]       # (the node's scheduled changes)
        settings = build(ObserverNodeParams, flat, "", used)
        cls = OBSERVERS.get(settings.kind, "kind")
        params = build(cls.Params, flat, "", used)
        reject_unknown(flat, used, "", ignore)
        with numerically_sound("model"):
            return settings, cls(params)
    except ParameterError as err:
        raise err.under(node + ".") from None
