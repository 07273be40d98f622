"""The controller side of one sample: reference + law + law state.

:class:`ControlLoop` is what both the offline runner and the ROS controller node call, so the
numbers cannot differ between them.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from robotctl_ros.control import LAWS, ControlLaw, Measured
from robotctl_ros.control.base import ControlLawError
from robotctl_ros.models import MODELS
from robotctl_ros.params import (
    MAX_PERIOD_S,
    MIN_PERIOD_S,
    REQUIRED,
    ParameterError,
    build,
    numerically_sound,
    reject_unknown,
    spec,
)
from robotctl_ros.qos import ControllerQos
from robotctl_ros.realtime import RealtimeParams
from robotctl_ros.reference import REFERENCES, Desired, Reference


@dataclass(frozen=True)
class ControllerParams:
    """Controller-node parameters besides the ``law`` and ``reference`` sections."""

    period_s: float = spec(0.001, "sample period the law is discretised with", unit="s",
                           low=MIN_PERIOD_S, high=MAX_PERIOD_S)
    joint_names: tuple[str, ...] = spec(REQUIRED, "joints the law "
                                        "controls; incoming states are matched by name",
                                        min_size=1, unique=True)
    state_timeout_s: float = spec(0.5, "joint states older than this (sim or wall time, by "
                                  "use_sim_time) are refused as stale", unit="s", low=0.0,
                                  strict_low=True)
    realtime: RealtimeParams = spec(RealtimeParams, "OS real-time setup of the controller's "
                                    "process (priority, lock_memory; spin_us is the plant's)")
    telemetry_every: int = spec(1, "reference and controller/state every this many answered "
                                "samples (1: every one); the command goes out for every one",
                                low=1)
    autostart: bool = spec(True, "configure and activate at start (false: wait for the "
                           "lifecycle transitions, as a hardware bring-up does)")
    qos: ControllerQos = spec(ControllerQos, "QoS of the controller's topics")


class ControlOutput(NamedTuple):
    u: np.ndarray          # command, (n,) [N·m / N or V]
    desired: Desired       # the reference sample used
    signals: np.ndarray    # law internal signals, labelled by ControlLoop.signal_labels


class ControlLoop:
    """Steps a law against a reference, holding the law state between samples."""

    def __init__(self, params: ControllerParams, law: ControlLaw, reference: Reference,
                 model=None):
        self.params = params
        self.law = law
        self.reference = reference
        self.model = model  # the nominal model, if the scenario names one
        self.joint_names = tuple(params.joint_names)
        self.state: Any = law.initial_state()
        self.reference_names = reference.names(self.joint_names)
        if law.step_kernel is not None:   # load (or compile) the kernels now, not at sample 0
            law.warm_up(reference.sample(0.0))

    def reset(self) -> None:
        """The law state of a new run (a controller activated again starts afresh)."""
        self.state = self.law.initial_state()

    @property
    def signal_labels(self) -> tuple[str, ...]:
        return self.law.signal_labels

    def step(self, t: float, q: np.ndarray, dq: np.ndarray, effort: np.ndarray | None = None,
             wrench: np.ndarray | None = None) -> ControlOutput:
        desired = self.reference.sample(t)
        self.state, u, signals = self.law.step(t, self.state, Measured(q, dq, effort, wrench),
                                               desired)
        return ControlOutput(u, desired, signals)


def parse_controller_node(flat: Mapping[str, Any], node: str = "controller",
                          law_kind: str | None = None,
                          ignore: tuple[str, ...] = ()) -> ControlLoop:
    """Validate a controller node's flat parameters into a ready :class:`ControlLoop`.

    ``law_kind`` is the law an executable is dedicated to: ``law.kind`` defaults to it, and a
    different ``law.kind`` is an error.
    """
    used: set[str] = set()
    try:
        params = build(ControllerParams, flat, "", used)
        law_cls, law_params = LAWS.build_section(flat, "law", used, default_kind=law_kind)
        if law_kind is not None and law_cls.kind != law_kind:
            raise ParameterError("law.kind", f"this executable runs '{law_kind}', the "
                                 f"parameters ask for '{law_cls.kind}'")
        ref_cls, ref_params = REFERENCES.build_section(flat, "reference", used)
        model = None
        if "nominal.kind" in flat:
            model_cls, model_params = MODELS.build_section(flat, "nominal", used)
            with numerically_sound("nominal"):
                model = model_cls(model_params)
        reject_unknown(flat, used, "", ignore)
        n = len(params.joint_names)
        with numerically_sound("law", ControlLawError):   # (one-off design work included)
            law = law_cls(law_params, params.joint_names, params.period_s, model=model)
        with numerically_sound("reference"):
            reference = ref_cls(ref_params, n, model=model)
    except ParameterError as err:
        raise err.under(node + ".") from None
    return ControlLoop(params, law, reference, model)
