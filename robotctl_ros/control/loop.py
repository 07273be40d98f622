"""The controller side of one sample: reference + law + law state.

:class:`ControlLoop` is what both the offline runner and the ROS controller node call, so the
numbers cannot differ between them.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any, NamedTuple

import numpy as np

from robotctl_ros.bag import cdr
from robotctl_ros.control import LAWS, ControlLaw
from robotctl_ros.control.base import ControlLawError
from robotctl_ros.control.limits import CommandLimits, LimitExceeded, beyond_message, pack
from robotctl_ros.control.step import ControllerStep
from robotctl_ros.control.trajectories import TrajectoryFollower
from robotctl_ros.kernels.loop import LoopStatus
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
from robotctl_ros.retune import split_schedule
from robotctl_ros.sampling import period_ns


@dataclass(frozen=True)
class ControllerParams:
    """Controller-node parameters besides the ``law`` and ``reference`` sections."""

    period_s: float = spec(0.001, "sample period the law is discretised with", unit="s",
                           low=MIN_PERIOD_S, high=MAX_PERIOD_S)
    joint_names: tuple[str, ...] = spec(REQUIRED, "joints the law "
                                        "controls; incoming states are matched by name",
                                        min_size=1, unique=True)
    state_timeout_s: float = spec(0.5, "joint states older than this (sim or wall time, by "
                                  "use_sim_time) are refused as stale (and ones more than "
                                  "period_s ahead as from the future)", unit="s", low=0.0,
                                  strict_low=True)
    realtime: RealtimeParams = spec(RealtimeParams, "OS real-time setup of the controller's "
                                    "process (priority, lock_memory; spin_us is the plant's)")
    telemetry_every: int = spec(1, "reference and controller/state every this many answered "
                                "samples (1: every one); the command goes out for every one",
                                low=1)
    telemetry_ring: str = spec("", "the shared-memory ring the recorder takes the command, the "
                               "reference and controller/state from (robotctl run --mode "
                               "realtime names it; empty: the recorder subscribes)")
    autostart: bool = spec(True, "configure and activate at start (false: wait for the "
                           "lifecycle transitions, as a hardware bring-up does)")
    qos: ControllerQos = spec(ControllerQos, "QoS of the controller's topics")
    approach_s: float = spec(0.0, "soft start: at activation the reference starts at the "
                             "measured posture and blends into the trajectory over this long "
                             "(minimum jerk; 0: the trajectory from the first sample)",
                             unit="s", low=0.0, high=3600.0)
    limits: CommandLimits = spec(CommandLimits, "actuator limits on the command, soft "
                                 "position and velocity limits on the measured state")


class ControlOutput(NamedTuple):
    u: np.ndarray          # command, (n,) [N·m / N or V]
    desired: Desired       # the reference sample used
    signals: np.ndarray    # law internal signals, labelled by ControlLoop.signal_labels


#: the signal the law's signals end with where command limits apply: how many entries of
#: the sample's command were limited
LIMITED_SIGNAL = "limited"


class ControlLoop:
    """Steps a law against a reference, holding the law state between samples, inside the
    safety layer (:mod:`robotctl_ros.kernels.safety`): the measured state checked against its
    soft limits (:class:`LimitExceeded` beyond them), the reference taken from the posture at
    the first sample (``approach_s``, relative references), the law's command limited
    (``limits.effort``, ``limits.effort_rate``; the count as the last signal, ``limited``, and
    in :attr:`limited_samples`). The sample is the compiled controller step
    (:class:`~robotctl_ros.control.step.ControllerStep`, :attr:`stepper`), the one the node
    calls on each state."""

    def __init__(self, params: ControllerParams, law: ControlLaw, reference: Reference,
                 model=None):
        self.params = params
        self.law = law
        self.reference = reference
        self.model = model  # the nominal model, if the scenario names one
        self.joint_names = tuple(params.joint_names)
        self.reference_names = reference.names(self.joint_names)
        #: the packed limits and approach of the safety kernels
        self.pc = pack(params.limits, len(self.joint_names), params.approach_s,
                       reference.relative)
        self.stepper = ControllerStep(self, period_ns(params.period_s),
                                      round(params.state_timeout_s * 1e9))
        #: the trajectories it is sent, where its reference follows them (``trajectory``)
        self.trajectory = (TrajectoryFollower(self) if getattr(reference, "follows_messages",
                                                                False) else None)

    def reset(self) -> None:
        """A new run (a controller activated again starts afresh): the law state, the last
        command (0: the slew limit starts from rest), the posture of the first sample; no
        trajectory (``trajectory``: the posture held)."""
        self.stepper.reset()
        if self.trajectory is not None:
            self.trajectory.reset()

    def adopt(self, new: ControlLoop) -> None:
        """Run on with ``new``'s law, reference and limits (values changed while running,
        :mod:`robotctl_ros.retune`), keeping the law state, the last command and the first
        posture; a law state of another size is a ParameterError (such values stay fixed)."""
        if new.law.state_size != self.law.state_size or new.signal_labels != self.signal_labels:
            raise ParameterError("law", f"the new values change the law state's size "
                                 f"({self.law.state_size} -> {new.law.state_size}) or its "
                                 f"signals: they cannot change while it runs")
        self.params, self.law, self.reference, self.pc = (new.params, new.law, new.reference,
                                                          new.pc)
        self.stepper.adopt(self)
        if self.trajectory is not None:       # (the trajectory followed carries over)
            self.trajectory.apply()

    @property
    def signal_labels(self) -> tuple[str, ...]:
        limited = (LIMITED_SIGNAL,) if self.params.limits.limits_command else ()
        return self.law.signal_labels + limited

    @property
    def limited_samples(self) -> int:
        """Samples whose command the limits changed, since the reset."""
        return self.stepper.limited_samples

    @property
    def state(self) -> Any:
        """The law state z reached (the kernel's flat z, or a Python law's own)."""
        step = self.stepper
        return step.python_law.state if step.python_law is not None else step.s["z"]

    def warm_up(self) -> None:
        """Load (or compile) the steps now, not at the first sample: one step on a copy of
        the states, and the node's answer to a state it does not take yet (nothing kept)."""
        step = self.stepper
        keep = [a.copy() for a in step.states]
        n = len(self.joint_names)
        step.control(0, np.zeros(n), np.zeros(n))
        for a, b in zip(step.states, keep, strict=True):
            a[...] = b
        z = np.zeros(n)
        step.answer(np.frombuffer(cdr.joint_state(0, self.joint_names, z, z, z), np.uint8), 0,
                    0)

    def step(self, t: float, q: np.ndarray, dq: np.ndarray, effort: np.ndarray | None = None,
             wrench: np.ndarray | None = None) -> ControlOutput:
        """The sample at t [s] (a whole number of ns) on (q, q̇, effort, wrench); raises
        :class:`LimitExceeded` beyond a soft limit, :class:`ControlLawError` where the law
        refuses; a command that is not finite is returned for the caller's check."""
        step = self.stepper
        status = step.control(round(t * 1e9), q, dq, effort, wrench)
        s = step.s
        if status == LoopStatus.BEYOND_LIMITS:
            raise LimitExceeded(beyond_message(int(step.law_status[0]), s["q_meas"],
                                               s["dq_meas"], self.pc, self.joint_names))
        if status == LoopStatus.LAW_REFUSED:
            raise ControlLawError(step.failure(status))
        return ControlOutput(s["u"].copy(), Desired(s["qd"].copy(), s["dqd"].copy(),
                                                    s["ddqd"].copy()), s["signals"].copy())


def model_limits(limits: CommandLimits, model, flat: Mapping[str, Any]) -> CommandLimits:
    """``limits.*`` with the defaults a nominal model gives where the parameters set none (a
    URDF's effort, velocity and position limits: ``Model.default_limits``)."""
    defaults = model.default_limits()
    pair = {"position_lower": "position", "position_upper": "position"}   # (given together)
    given = {pair.get(key, key) for key in (k[len("limits."):] for k in flat
                                            if k.startswith("limits."))}
    return replace(limits, **{name: values for name, values in defaults.items()
                              if pair.get(name, name) not in given})


def parse_controller_node(flat: Mapping[str, Any], node: str = "controller",
                          law_kind: str | None = None,
                          ignore: tuple[str, ...] = ()) -> ControlLoop:
    """Validate a controller node's flat parameters into a ready :class:`ControlLoop`.

    ``law_kind`` is the law an executable is dedicated to: ``law.kind`` defaults to it, and a
    different ``law.kind`` is an error.
    """
    used: set[str] = set()
    try:
        flat = split_schedule(flat, "controller")[0]     # (the node's scheduled changes)
        params = build(ControllerParams, flat, "", used)
        law_cls, law_params = LAWS.build_section(flat, "law", used, default_kind=law_kind)
        if law_kind is not None and law_cls.kind != law_kind:
            raise ParameterError("law.kind", f"this executable runs '{law_kind}', the "
                                 f"parameters ask for '{law_cls.kind}'")
        ref_cls, ref_params = REFERENCES.build_section(flat, "reference", used)
        model = None
        if "nominal.kind" in flat:
            model_cls, model_params = MODELS.build_section(flat, "nominal", used)
            try:
                with numerically_sound("nominal"):
                    model = model_cls(model_params)
            except ParameterError as err:     # (a model's keys are its section's)
                raise (err if err.key.startswith("nominal") else err.under("nominal.")) \
                    from None
            params = replace(params, limits=model_limits(params.limits, model, flat))
        reject_unknown(flat, used, "", ignore)
        n = len(params.joint_names)
        with numerically_sound("law", ControlLawError):   # (one-off design work included)
            law = law_cls(law_params, params.joint_names, params.period_s, model=model)
        with numerically_sound("reference"):
            reference = ref_cls(ref_params, n, model=model)
        params.limits.check_sizes(n, "limits")
        if (params.approach_s > 0 or reference.relative) and \
                reference.names(params.joint_names) != params.joint_names:
            raise ParameterError("approach_s" if params.approach_s > 0 else "reference.kind",
                                 f"the reference '{ref_cls.kind}' gives task coordinates "
                                 f"{list(reference.names(params.joint_names))}; starting from "
                                 f"the measured posture needs a joint-space reference")
    except ParameterError as err:
        raise err.under(node + ".") from None
    return ControlLoop(params, law, reference, model)
