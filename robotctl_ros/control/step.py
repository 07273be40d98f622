"""The controller's per-sample step as one compiled call: the closed loop's controller step
(:func:`robotctl_ros.kernels.loop.samples`, Step CONTROL) bound to a law and a reference
(:mod:`robotctl_ros.kernels.bind`), with its states and scratch, its protocol state and its
outbox (:mod:`robotctl_ros.kernels.steps`). What the controller node calls per state
(:meth:`ControllerStep.answer`, from the message's bytes) and what the in-process loop and the
offline runner call per sample (:meth:`ControllerStep.control`, from arrays): the same numbers
in the same order as the fused loop.

A law or a reference without a kernel (a user's plugin in Python) is bound through an adapter
(:class:`PythonLaw`, :class:`PythonReference`), and the same step then runs interpreted.
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from robotctl_ros.bag import cdr
from robotctl_ros.bag.handoff import MessageRing, no_ring
from robotctl_ros.control.base import ControlLawError, Measured
from robotctl_ros.kernels import loop as kernels
from robotctl_ros.kernels.bind import bind, entry
from robotctl_ros.kernels.cdr import name_block
from robotctl_ros.kernels.integrate import no_outputs, no_truth
from robotctl_ros.kernels.loop import (
    SAMPLE_PARAMS,
    SAMPLE_STATES,
    InputKind,
    LoopStatus,
    Step,
    no_derivative,
    no_observer,
    no_sensors,
)
from robotctl_ros.kernels.safety import safety_parts
from robotctl_ros.kernels.steps import (
    ANSWERED,
    CONTROLLER_TEMPLATES,
    LAST_NS,
    MATCHED_AT_ANSWER,
    NEED_EFFORT,
    NEED_VELOCITY,
    ORIGIN_NS,
    PERIOD_NS,
    PROTOCOL,
    TELEMETRY_EVERY,
    TIMEOUT_NS,
)
from robotctl_ros.reference import Desired

#: the plant's slots of a controller's family (it has no plant)
NO_PLANT = {"sensors": no_sensors, "derivative": no_derivative, "plant_outputs": no_outputs,
            "plant_truth": no_truth, "observer_advance": no_observer}
_CONTROL = int(Step.CONTROL)
_REF_P = SAMPLE_PARAMS.index("ref_p")


class PythonLaw:
    """A law without a kernel in the law slot of an interpreted family: its ``step`` with
    the law state kept here (committed by :meth:`commit` once the sample is answered)."""

    def __init__(self, law):
        self.law = law
        self.reset()

    def reset(self) -> None:
        self.state = self.pending = self.law.initial_state()
        self.error = ""

    def __call__(self, t, z, q, dq, effort, wrench, qd, dqd, ddqd, p, w, z_next, u, signals):
        reads = self.law.reads
        measured = Measured(q.copy(), dq.copy(), effort.copy() if "effort" in reads else None,
                            wrench.copy() if "wrench" in reads else None)
        try:
            self.pending, command, values = self.law.step(
                t, self.state, measured, Desired(qd.copy(), dqd.copy(), ddqd.copy()))
        except ControlLawError as err:
            self.error = str(err)
            return 1
        u[:] = command
        signals[:] = values
        return 0

    def commit(self) -> None:
        self.state = self.pending


class PythonReference:
    """A reference without a kernel in the reference slot of an interpreted family."""

    def __init__(self, reference):
        self.reference = reference

    def __call__(self, t, p, qd, dqd, ddqd):
        d = self.reference.sample(t)
        qd[:], dqd[:], ddqd[:] = d.q, d.dq, d.ddq


def controller_kernels(law, reference) -> tuple[SimpleNamespace, PythonLaw | None]:
    """The controller's step (:data:`~robotctl_ros.kernels.steps.CONTROLLER_TEMPLATES` and
    the loop's) bound to the law and the reference, and the Python law's adapter where the
    law has no kernel (the family then interpreted)."""
    python_law = (PythonLaw(law) if law.step_kernel is None or law.compiled_unsupported()
                  else None)
    ref_kernel = type(reference).sample_kernel
    names = {**NO_PLANT, "law_step": python_law or law.step_kernel,
             "ref_sample": ref_kernel or PythonReference(reference)}
    return bind(kernels.TEMPLATES + CONTROLLER_TEMPLATES, names), python_law


class ControllerStep:
    """One controller's compiled step: its family, its states (the loop's
    :data:`~robotctl_ros.kernels.loop.SAMPLE_STATES`), its protocol state and its outbox
    (the command, the reference, the controller's signals)."""

    def __init__(self, loop, period_ns: int, timeout_ns: int = 0):
        """``loop``: the :class:`~robotctl_ros.control.loop.ControlLoop` (law, reference,
        packed limits); ``timeout_ns``: the freshness window of :meth:`answer`. The laws' t is
        a stamp's ns from the time origin: ``t_ns`` of :meth:`control`."""
        law, n = loop.law, len(loop.joint_names)
        self._bind(loop)
        self.n, self.period_ns = n, period_ns
        self.n_ref, self.n_signals = len(loop.reference_names), len(loop.signal_labels)
        self._none = np.zeros((1, 0))
        self.law_status = np.zeros(1, np.int64)
        self.proto = np.zeros(len(PROTOCOL), np.int64)
        self.proto[PERIOD_NS] = period_ns
        self.proto[TIMEOUT_NS] = timeout_ns
        self.proto[TELEMETRY_EVERY] = loop.params.telemetry_every
        self.proto[NEED_VELOCITY] = 1
        self.proto[NEED_EFFORT] = int("effort" in law.reads)
        self._one = np.zeros(1)
        self._one_bytes = self._one.view(np.uint8)
        self.names = np.zeros(0, np.uint8)       # the name block ``index`` maps
        self.index = np.zeros(n, np.int64)
        self.outbox = cdr.Outbox(
            [cdr.float64_multi_array_template(n, cdr.joint_label(loop.joint_names)),
             cdr.joint_state_template(loop.reference_names, self.n_ref, self.n_ref, 0),
             cdr.joint_state_template(loop.signal_labels, self.n_signals, 0, 0)],
            [False, True, True])
        #: the recorder's ring and the channel of each message (-1: none), where the node
        #: hands its telemetry off (:meth:`hand_off`)
        self.ring = no_ring()
        self.channels = np.full(3, -1, np.int64)
        self.adopt(loop)
        self.reset()

    def hand_off(self, ring: MessageRing, topics: list[str]) -> None:
        """Hand the command, the reference and the signals (as ``topics``, the ring's
        channels by absolute name; an absent name: not handed off) to ``ring``."""
        self.ring = ring.ring
        self.channels[:] = [ring.channels.get(t, -1) for t in topics]

    def _bind(self, loop) -> None:
        self.kernels, self.python_law = controller_kernels(loop.law, loop.reference)
        self._bound = (loop.law.step_kernel, type(loop.reference).sample_kernel)
        self._answer = self._samples = None      # (the entry points, at their first call)

    def adopt(self, loop) -> None:
        """The packed values of ``loop`` (a retune) from the next sample; states kept."""
        law = loop.law
        if (law.step_kernel, type(loop.reference).sample_kernel) != self._bound or \
                self.python_law is not None:
            state = self.python_law.state if self.python_law is not None else None
            self._bind(loop)
            if self.python_law is not None and state is not None:
                self.python_law.state = state
        self.loop = loop
        empty = np.zeros(0)
        packed = {"plant_p": empty,
                  "law_p": law.pack() if self.python_law is None else empty,
                  "ref_p": (loop.reference.pack() if type(loop.reference).sample_kernel
                            else empty),
                  "obs_p": empty, "safety_p": loop.pc, "noise_q": np.zeros(self.n),
                  "noise_dq": np.zeros(self.n), "q_step": np.ones(self.n),
                  "quantised": np.zeros(self.n), "limit": np.full(self.n, np.inf)}
        self.params = tuple(packed[name] for name in SAMPLE_PARAMS)
        self.parts = safety_parts(loop.pc, self.n)
        self.consts = (self.period_ns, 1, 1, InputKind.MEASURED, np.inf, 0, 0, self.parts)

    def swap_reference(self, ref_p: np.ndarray) -> None:
        """The reference's packed p from the next sample on (a trajectory taken: the same
        kernel, new values)."""
        params = list(self.params)
        params[_REF_P] = np.ascontiguousarray(ref_p, float)
        self.params = tuple(params)

    def reset(self) -> None:
        """A new run (an activation): the law state from z(0), the last command 0 (the slew
        limit starts from rest), no posture, no stamp answered, no time origin."""
        law = self.loop.law
        z0 = (np.asarray(law.initial_state(), float).ravel() if self.python_law is None
              else np.zeros(0))
        self.states = kernels.sample_states(        # (plain numpy here: nothing compiled)
            np.zeros(0), z0, np.zeros(2 * self.n), self.n, self.n_ref, self.n_signals,
            self.parts[2], 0, 0, law.work_size if self.python_law is None else 0, 0)
        self.s = dict(zip(SAMPLE_STATES, self.states, strict=True))
        if self.python_law is not None:
            self.python_law.reset()
        self.proto[[LAST_NS, MATCHED_AT_ANSWER, ORIGIN_NS, ANSWERED]] = (-1, 0, -1, 0)
        self.law_status[0] = 0
        #: samples whose command the limits changed, since the reset
        self.limited_samples = 0

    # -- from arrays (the in-process loop, the offline runner) -----------------------------
    def control(self, t_ns: int, q, dq, effort=None, wrench=None) -> int:
        """The controller's step at t = t_ns·1e-9 on (q, q̇, effort, wrench): its
        :class:`~robotctl_ros.kernels.loop.LoopStatus`; on OK the command, the reference and
        the signals in :attr:`s` (``u``, ``qd``, ``dqd``, ``signals``), the state moved."""
        s = self.s
        s["q_meas"][:], s["dq_meas"][:] = q, dq
        s["effort"][:] = 0.0 if effort is None else effort
        s["wrench"][:] = 0.0 if wrench is None else wrench
        args = (t_ns, 1, _CONTROL, self.params, self.consts, self.states, self._none, 0,
                self._none, self.law_status)
        if self._samples is None:
            self._samples = entry(self.kernels.samples, *args)
        return self._committed(self._samples(*args)[1])

    def _committed(self, status) -> int:
        if status == LoopStatus.OK:
            if self.python_law is not None:
                self.python_law.commit()
            if self.parts[2]:
                self.limited_samples += self.s["signals"][-1] > 0
        return status

    # -- from a message (the node) ---------------------------------------------------------
    def answer(self, raw: np.ndarray, now_ns: int, matched: int) -> int:
        """The step on the JointState ``raw`` (uint8): its
        :class:`~robotctl_ros.kernels.steps.Answer` (NEW_NAMES: :meth:`map_names` first)."""
        if raw.flags.writeable:       # (one type for every caller: the bytes of a message)
            raw = raw.view()
            raw.flags.writeable = False
        args = (raw, now_ns, matched, self.proto, self.names, self.index, self.params,
                self.consts, self.states, self.law_status, self.outbox.box, self.ring,
                self.channels, self._one, self._one_bytes, self._none)
        if self._answer is None:
            self._answer = entry(self.kernels.answer, *args)
        status = self._answer(*args)
        if status == 0:
            self._committed(LoopStatus.OK)
        return status

    def map_names(self, raw: np.ndarray, names: list[str]) -> None:
        """The index of the controller's joints in ``names``, the decoded name list of the
        JointState ``raw`` (its joints all there, none twice: checked by the caller), kept
        for every message with the same name block."""
        start, end = name_block(raw)
        self.names = np.array(raw[start:end], np.uint8)
        self.index[:] = [names.index(j) for j in self.loop.joint_names]

    def failure(self, status: int) -> str:
        """Why the law refused the sample (LAW_REFUSED), in the law's words."""
        if self.python_law is not None:
            return self.python_law.error
        s = self.s
        return self.loop.law.failure(int(self.law_status[0]) or 1,
                                     Measured(s["q_meas"], s["dq_meas"]),
                                     Desired(s["qd"], s["dqd"], None))
