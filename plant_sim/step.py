"""The plant's per-sample step as one compiled call: the closed loop's plant steps
(:func:`robotctl_ros.kernels.loop.samples`, Step ACTUATE then SENSE and TRUTH) bound to a
plant's kernels (:mod:`robotctl_ros.kernels.bind`), with its state, its scratch and its outbox
(:func:`robotctl_ros.kernels.steps.tick`: joint_states, wrench, ground truth, outputs, /clock).
What the plant node calls per tick, what the offline per-sample runner and the simulated arm
of the in-process loop call per sample.

A plant engine without kernels (MuJoCo, a user's plant in Python) is bound through its
adapters (:class:`EngineSlots`), and the same step then runs interpreted around the engine's
own integration.
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from plant_sim.plants import Plant
from robotctl_ros.bag import cdr
from robotctl_ros.bag.handoff import MessageRing, no_ring
from robotctl_ros.kernels import loop as kernels
from robotctl_ros.kernels.bind import bind, entry
from robotctl_ros.kernels.integrate import no_outputs, no_truth
from robotctl_ros.kernels.loop import (
    SAMPLE_PARAMS,
    SAMPLE_STATES,
    InputKind,
    Step,
    no_law,
    no_observer,
    no_reference,
)
from robotctl_ros.kernels.steps import PLANT_TEMPLATES

ACTUATE = int(Step.ACTUATE)
#: the controller's slots of a plant's family (it has no controller)
NO_CONTROLLER = {"law_step": no_law, "ref_sample": no_reference,
                 "observer_advance": no_observer}


class EngineSlots:
    """A plant without kernels in the plant slots of an interpreted family: its sensors
    (``ground_truth``, ``measured_effort``, ``wrench``), outputs, ground-truth coordinates and
    its own integration (``integrate``, with the run's work object)."""

    def __init__(self, plant: Plant):
        self.plant = plant

    def sensors(self, t, x, u_applied, p, w, q, dq, effort, wrench):
        plant = self.plant
        _, q_true, dq_true = plant.ground_truth(x, w)
        q[:], dq[:] = q_true[:plant.n], dq_true[:plant.n]
        effort[:] = plant.measured_effort(x, u_applied)
        wrench[:] = plant.wrench(t, x, w)

    def outputs(self, t, x, p, w, out):
        out[:] = self.plant.outputs(t, x, w)

    def truth(self, x, p, w, pos, vel):
        _, q_true, dq_true = self.plant.ground_truth(x, w)
        pos[:], vel[:] = q_true[self.plant.n:], dq_true[self.plant.n:]

    def advance(self, t, x, u, p, period, substeps, work, w, out):
        out[:] = self.plant.integrate(t, x, u, period, substeps, w)


def plant_kernels(plant: Plant) -> SimpleNamespace:
    """The plant's step (:data:`~robotctl_ros.kernels.steps.PLANT_TEMPLATES` and the loop's)
    bound to the plant's kernels, or to its :class:`EngineSlots` (interpreted)."""
    cls = type(plant)
    if cls.derivative_kernel is not None and cls.sensors_kernel is not None and not (
            plant.output_labels and cls.outputs_kernel is None) and not (
            plant.truth_labels and cls.truth_kernel is None):
        return bind(kernels.TEMPLATES + PLANT_TEMPLATES, {
            **NO_CONTROLLER, "derivative": cls.derivative_kernel,
            "sensors": cls.sensors_kernel,
            "plant_outputs": cls.outputs_kernel if plant.output_labels else no_outputs,
            "plant_truth": cls.truth_kernel if plant.truth_labels else no_truth})
    engine = EngineSlots(plant)
    return bind([t for t in kernels.TEMPLATES if t is not kernels.advance] + list(
        PLANT_TEMPLATES), {**NO_CONTROLLER, "advance": engine.advance,
                           "sensors": engine.sensors, "plant_outputs": engine.outputs,
                           "plant_truth": engine.truth})


def plant_outbox(plant: Plant) -> cdr.Outbox:
    """The plant's messages (:data:`~robotctl_ros.kernels.steps.JOINT_STATES`, ...,
    ``CLOCK``) as templates: what the plant node publishes, as the offline bag writes it."""
    n, truth = plant.n, plant.joint_names + plant.truth_labels
    return cdr.Outbox(
        [cdr.joint_state_template(plant.joint_names, n, n if plant.velocity_sensors else 0, n),
         cdr.wrench_stamped_template(plant.wrench_frame),
         cdr.joint_state_template(truth, len(truth), len(truth), n),
         (cdr.joint_state_template(plant.output_labels, len(plant.output_labels), 0, 0)
          if plant.output_labels else None),
         cdr.clock_template()],
        [True] * 5)


class PlantStep:
    """One plant's step: its family, its states (the loop's
    :data:`~robotctl_ros.kernels.loop.SAMPLE_STATES`: x, the measured and true joint state,
    the applied input, the plant's work) and its outbox."""

    def __init__(self, plant: Plant, period_ns: int, substeps: int, limit: np.ndarray,
                 noise_q: np.ndarray, noise_dq: np.ndarray, resolution: np.ndarray,
                 state_limit: float):
        self.plant, self.n = plant, plant.n
        self.period_ns = period_ns
        self.kernels = plant_kernels(plant)
        self.compiled = type(plant).derivative_kernel is not None
        self._tick = self._samples = None      # (the entry points, at their first call)
        self._none = np.zeros((1, 0))
        self.law_status = np.zeros(1, np.int64)
        self.outbox = plant_outbox(plant)
        n_truth, n_outputs = len(plant.truth_labels), len(plant.output_labels)
        self._packed = {"law_p": np.zeros(0), "ref_p": np.zeros(0), "obs_p": np.zeros(0),
                        "safety_p": np.zeros(0), "noise_q": noise_q, "noise_dq": noise_dq,
                        "q_step": np.where(resolution > 0, resolution, 1.0),
                        "quantised": (resolution > 0).astype(float), "limit": limit}
        self.consts = (period_ns, period_ns, substeps, InputKind.MEASURED, state_limit,
                       n_outputs, n_truth, (False, False, False))
        x0 = plant.initial_state().astype(float)
        self.states = kernels.sample_states(     # (plain numpy here: nothing compiled)
            x0, np.zeros(0), np.zeros(2 * self.n), self.n, 0, 0, False, n_outputs, n_truth,
            0, plant.work_size)
        self.s = dict(zip(SAMPLE_STATES, self.states, strict=True))
        #: the recorder's ring and each message's channel (-1: none), where the node hands
        #: its telemetry off (:meth:`hand_off`)
        self.ring = no_ring()
        self.channels = np.full(5, -1, np.int64)
        self.adopt(plant)

    def hand_off(self, ring: MessageRing, topics: list[str | None]) -> None:
        """Hand the messages to ``ring`` (``topics``: each message's absolute name, None or a
        name the ring has no channel for: not handed off)."""
        self.ring = ring.ring
        self.channels[:] = [ring.channels.get(t, -1) if t else -1 for t in topics]

    def adopt(self, plant: Plant) -> None:
        """Integrate on with ``plant``'s values (a step in the true plant), the state kept."""
        self.plant = plant
        if not self.compiled:
            self.s["plant_work"] = plant.make_work(self.s["x"].size)
            self.states = tuple(self.s[name] for name in SAMPLE_STATES)
        self.params = tuple(plant.pack() if name == "plant_p" and self.compiled
                            else self._packed.get(name, np.zeros(0)) for name in SAMPLE_PARAMS)

    def tick(self, k: int, stamp_ns: int, u_hold: np.ndarray | None, draws: np.ndarray,
             due: np.ndarray, log_ns: int = 0) -> int:
        """Sample k stamped ``stamp_ns``: first the period ending at it with ``u_hold`` (None:
        sample 0, nothing to integrate), then its messages into the outbox (``due``: which,
        :func:`robotctl_ros.kernels.steps.tick`); ``draws``: its sensor-noise row (1, cols).
        Handed off to the recorder's ring, if any, logged at ``log_ns``. Its
        :class:`~robotctl_ros.kernels.loop.LoopStatus`."""
        args = (k, stamp_ns, u_hold is not None, self._none[0] if u_hold is None else u_hold,
                self.params, self.consts, self.states, draws, k, self.law_status,
                self.outbox.box, self.ring, self.channels, self.plant.velocity_sensors, due,
                log_ns, self._none)
        if self._tick is None:
            self._tick = entry(self.kernels.tick, *args)
        return self._tick(*args)

    def actuate(self, k: int, u: np.ndarray) -> int:
        """The period from sample k with ``u`` held (saturated, RK4, the state bound): its
        :class:`~robotctl_ros.kernels.loop.LoopStatus`."""
        self.s["u"][:] = u
        args = (k, 1, ACTUATE, self.params, self.consts, self.states, self._none, 0,
                self._none, self.law_status)
        if self._samples is None:
            self._samples = entry(self.kernels.samples, *args)
        return self._samples(*args)[1]
