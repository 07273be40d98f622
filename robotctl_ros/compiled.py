"""A scenario's closed loop as one compiled function: single runs for ``robotctl simulate``,
batched runs (one compiled call, threads) for studies.

The loop (:mod:`robotctl_ros.kernels.loop`) is generated for the scenario's combination of
plant, observer, law and reference from their kernels, the same kernels the Python classes (and
so the nodes) call per sample, in the same order as :func:`robotctl_ros.runner.simulate`: a
compiled run equals the per-sample run bit for bit (``test_compiled.py``).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import make_dataclass

import numpy as np

from plant_sim.faults import REALTIME_ONLY, FaultInjector
from plant_sim.simulator import (
    STATE_LIMIT,
    CommandError,
    PlantDiverged,
    actuator_limit,
    check_command,
)
from robotctl_ros.control.base import ControlLawError, Measured
from robotctl_ros.control.limits import LimitExceeded, beyond_message
from robotctl_ros.kernels.bind import bind, entry, load
from robotctl_ros.kernels.integrate import no_outputs, no_truth
from robotctl_ros.kernels.loop import (
    ALL_STEPS,
    COLUMNS,
    INPUT_TOPICS,
    RUN_ARGS,
    RUN_INPUTS,
    SAMPLE_CONSTS,
    SAMPLE_PARAMS,
    SAMPLE_STATES,
    TEMPLATES,
    InputKind,
    LoopStatus,
    no_observer,
)
from robotctl_ros.kernels.safety import safety_parts
from robotctl_ros.record import RunRecord
from robotctl_ros.reference import Desired
from robotctl_ros.sampling import period_ns
from robotctl_ros.scenario import RunParts, Scenario


def unsupported(scenario: Scenario, parts: RunParts | None = None) -> str | None:
    """Why the scenario cannot run compiled (then the per-sample loop runs it), or None;
    ``parts``: the run's, if built already."""
    sim, plant, loop, observer = parts or scenario.build()
    if plant.derivative_kernel is None or plant.sensors_kernel is None:
        return f"plant '{plant.kind}' has no compiled sensors and derivative"
    if plant.output_labels and plant.outputs_kernel is None:
        return f"plant '{plant.kind}' has no compiled outputs"
    if plant.truth_labels and plant.truth_kernel is None:
        return f"plant '{plant.kind}' has no compiled ground truth"
    if loop.law.step_kernel is None:
        return f"law '{loop.law.kind}' has no compiled step"
    if (why := loop.law.compiled_unsupported()) is not None:
        return why
    if loop.reference.sample_kernel is None:
        return f"reference '{loop.reference.kind}' has no compiled sample"
    if observer is not None and observer.advance_kernel is None:
        return f"observer '{observer.kind}' has no compiled step"
    if observer is not None and observer.joint_names != plant.joint_names:
        return "an observer of other joints than the plant's"
    if any(getattr(sim.faults, key) for key in REALTIME_ONLY):
        return "message faults (realtime only)"
    if loop.trajectory is not None and loop.trajectory.listed:
        return "listed trajectories (reference.send_files) swap the reference between samples"
    if scenario.events:
        return "scheduled changes (robotctl.events) swap values between samples"
    return None


#: one run's packed inputs of the compiled loop: the per-run inputs of ``run``, by name
#: (:data:`~robotctl_ros.kernels.loop.RUN_INPUTS` declares them, with what each holds)
Packed = make_dataclass("Packed", [(name, np.ndarray) for name in RUN_INPUTS])


def loop_kernels(plant, law, reference, observer):
    """The closed loop's templates (:data:`~robotctl_ros.kernels.loop.TEMPLATES`) bound to
    this combination's kernels (:mod:`robotctl_ros.kernels.bind`)."""
    cls = type(plant)
    return bind(TEMPLATES, {
        "derivative": cls.derivative_kernel, "sensors": cls.sensors_kernel,
        "plant_outputs": cls.outputs_kernel if plant.output_labels else no_outputs,
        "plant_truth": cls.truth_kernel if plant.truth_labels else no_truth,
        "law_step": law.step_kernel, "ref_sample": type(reference).sample_kernel,
        "observer_advance": type(observer).advance_kernel if observer else no_observer})


def pack(parts: RunParts, n_samples: int) -> Packed:
    """The packed parameters, initial states and fault draws of one run of these parts (the
    fault generator's draws in the order the simulator makes them: per sample, position noise
    then velocity noise, each only where set and measured)."""
    sim, plant, loop, observer = parts
    faults = FaultInjector(sim.faults, plant.n, False)
    noise_dq = faults.noise_dq if plant.velocity_sensors else np.zeros(plant.n)
    cols = plant.n * (bool(faults.noise_q.any()) + bool(noise_dq.any()))
    return Packed(
        x0=plant.initial_state().astype(float), plant_p=plant.pack(),
        z0=np.asarray(loop.law.initial_state(), float).ravel(), law_p=loop.law.pack(),
        ref_p=loop.reference.pack(),
        obs_p=observer.pack() if observer is not None else np.zeros(0), safety_p=loop.pc,
        x_hat0=observer.x_hat.copy() if observer is not None else np.zeros(2 * plant.n),
        draws=faults.rng.standard_normal((n_samples, cols)), noise_q=faults.noise_q,
        noise_dq=noise_dq, q_step=np.where(faults.resolution > 0, faults.resolution, 1.0),
        quantised=(faults.resolution > 0).astype(float), limit=actuator_limit(sim, faults, plant))


class CompiledLoop:
    """The compiled closed loop of a scenario's combination of plant, observer, law and
    reference."""

    def __init__(self, scenario: Scenario, parts: RunParts | None = None):
        """``parts``: the scenario's, if built already (else built here, once)."""
        self.parts = parts or scenario.build()
        why = unsupported(scenario, self.parts)
        if why is not None:
            raise ValueError(f"no compiled loop for this scenario: {why}")
        self.scenario = scenario
        self.sim_params, self.plant = self.parts.sim, self.parts.plant
        self.loop, self.observer = self.parts.loop, self.parts.observer
        plant = self.plant
        #: the bound loop: ``sample``, ``run``, ``run_batch``, ``run_serial``
        self.module = loop_kernels(plant, self.loop.law, self.loop.reference, self.observer)
        self.period_ns = period_ns(self.sim_params.period_s)
        self.input_kind = INPUT_TOPICS[scenario.run.controller_input]
        n = plant.n
        self.n_signals, self.n_outputs = len(self.loop.signal_labels), len(plant.output_labels)
        self.n_truth = len(plant.truth_labels)
        self.n_ref = len(self.loop.reference_names)
        widths = {"nx": plant.initial_state().size, "n": n, "r": self.n_ref, "6": 6,
                  "m": self.n_signals,
                  "o": self.n_outputs, "g": self.n_truth,
                  "e": n if self.observer is not None else 0}
        # the ground-truth coordinates the record tracks: the reference's (joints or a pose)
        self.truth_names = plant.joint_names + plant.truth_labels
        self.tracked = [self.truth_names.index(c) for c in self.loop.reference_names]
        self.columns: dict[str, slice] = {}
        c = 0
        for name, width in COLUMNS:
            self.columns[name] = slice(c, c + widths[width])
            c += widths[width]
        self.width = c

    def pack(self, n_samples: int, scenario: Scenario | None = None) -> Packed:
        """A run's packed inputs: of this scenario (its parts, built once), or of a variant of
        it (same structure)."""
        return pack(self.parts if scenario is None else scenario.build(), n_samples)

    def _inputs(self, n_samples: int, packed: dict[str, np.ndarray], rec: np.ndarray,
                law_status: np.ndarray) -> list:
        """``run``'s arguments in :data:`~robotctl_ros.kernels.loop.RUN_ARGS` order: the
        packed inputs (one run's, or a batch's stacked), the loop's constants, the outputs."""
        values = {**packed, "period_ns": self.period_ns,
                  "substeps": self.sim_params.substeps, "n_samples": n_samples,
                  "input_kind": self.input_kind, "n_ref": self.n_ref,
                  "state_limit": STATE_LIMIT, "n_signals": self.n_signals,
                  "n_outputs": self.n_outputs, "n_truth": self.n_truth,
                  "law_work_size": self.loop.law.work_size,
                  "plant_work_size": self.plant.work_size, "rec": rec,
                  "law_status": law_status}
        return [values[name] for name in RUN_ARGS]

    def run_rows(self, n_samples: int, packed: Packed | None = None
                 ) -> tuple[np.ndarray, int, int]:
        """One run of n_samples: (record rows (n_samples, width), samples done, status); see
        :meth:`check` for what a status means."""
        p = packed or self.pack(n_samples)
        rec = np.zeros((n_samples, self.width))
        self._law_status = np.zeros(1, np.int64)
        done, status = self.module.run(*self._inputs(n_samples, vars(p), rec,
                                                     self._law_status))
        return rec, int(done), int(status)

    def cached(self) -> bool:
        """Whether the loop's compiled code is here already (loaded from the kernel cache if
        it is there), without compiling it."""
        p = self.pack(1)
        return load(self.module.run, *self._inputs(1, vars(p), np.zeros((1, self.width)),
                                                   np.zeros(1, np.int64)))

    def run_batch(self, n_samples: int, runs: Sequence[Packed], threads: bool = True
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """R runs in one compiled call: (records (R, n_samples, width), samples done (R,),
        status (R,)); a run that failed stops at its ``done`` with its status. ``threads``:
        on numba's threads (all cores), else one after the other with the GIL released."""
        s = {f: np.ascontiguousarray(np.stack([getattr(p, f) for p in runs]))
             for f in RUN_INPUTS}
        rec = np.zeros((len(runs), n_samples, self.width))
        done = np.zeros(len(runs), np.int64)
        status = np.zeros(len(runs), np.int64)
        self._batch_law_status = np.zeros((len(runs), 1), np.int64)
        run = self.module.run_batch if threads else self.module.run_serial
        run(*self._inputs(n_samples, s, rec, self._batch_law_status), done, status)
        return rec, done, status

    def error(self, rec: np.ndarray, done: int, status: int,
              law_status: int = 1) -> Exception | None:
        """The exception the per-sample runner raises for this outcome, or None."""
        c = self.columns
        status = LoopStatus(status)
        if status is LoopStatus.NON_FINITE_COMMAND:
            try:       # the plant node's check and message, on the offending command
                check_command(rec[done, c["u"]], self.plant.joint_names,
                              f"commands/{self.plant.input_kind}", self.plant.actuated)
            except CommandError as err:
                return err
        if status is LoopStatus.DIVERGED:
            u = rec[done, c["u"]]
            return PlantDiverged(
                f"plant '{self.plant.kind}': the state left the finite range (|x| > "
                f"{STATE_LIMIT:g} or not a number) integrating from t = "
                f"{done * self.period_ns * 1e-9:.6f} s with the command {u.tolist()}; the run "
                f"stops (a command or gain too large, or a step too coarse: substeps)")
        if status is LoopStatus.BEYOND_LIMITS:
            row = rec[done]
            q, dq = self._law_input(row)
            return LimitExceeded(beyond_message(law_status, q, dq, self.loop.pc,
                                                self.loop.joint_names))
        if status is LoopStatus.LAW_REFUSED:
            row = rec[done]
            q, dq = self._law_input(row)
            return ControlLawError(self.loop.law.failure(
                law_status, Measured(q, dq), Desired(row[c["qd"]], row[c["dqd"]], None)))
        return None

    def _law_input(self, row: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The q, q̇ the law read in a record row (by the controller's input topic)."""
        c = self.columns
        if self.input_kind is InputKind.TRUE_STATE:
            return row[c["q_true"]], row[c["dq_true"]]
        observed = self.input_kind is InputKind.OBSERVER
        return row[c["q"]], row[c["dq_est"]] if observed else row[c["dq"]]

    def check(self, rec: np.ndarray, done: int, status: int) -> None:
        """Raise what the per-sample runner raises for this outcome (CommandError,
        PlantDiverged, ControlLawError); nothing for a complete run."""
        law_status = int(getattr(self, "_law_status", [1])[0]) or 1
        err = self.error(rec, done, status, law_status)
        if err is not None:
            raise err

    def record(self, rec: np.ndarray) -> RunRecord:
        """The RunRecord of (complete) record rows, as the per-sample runner builds it."""
        c, n = self.columns, len(rec)
        t = (np.arange(n, dtype=np.int64) * self.period_ns) * 1e-9
        q_true, dq_true = self.truth(rec)
        return RunRecord(self.loop.reference_names, self.sim_params.period_s, t,
                         q_true[:, self.tracked], dq_true[:, self.tracked],
                         rec[:, c["u"]].copy(), rec[:, c["qd"]].copy(), rec[:, c["dqd"]].copy(),
                         self.loop.signal_labels, rec[:, c["signals"]].copy(),
                         self.plant.output_labels, rec[:, c["outputs"]].copy(),
                         rec[:, c["dq_est"]].copy() if self.observer is not None else None,
                         self.plant.joint_names)

    def truth(self, rec: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The ground truth of the rows: positions and rates of ``truth_names``."""
        c = self.columns
        return (np.hstack([rec[:, c["q_true"]], rec[:, c["truth_q"]]]),
                np.hstack([rec[:, c["dq_true"]], rec[:, c["truth_dq"]]]))


class Stepper:
    """The compiled loop one sample at a time (the in-process control loop on the simulated
    arm): the ``sample`` function ``run`` calls per k, its state and scratch kept here between
    calls (:func:`~robotctl_ros.kernels.loop.sample`), so sample k equals row k of
    :meth:`CompiledLoop.run_rows` bit for bit. Sensor noise is drawn in blocks of
    :data:`DRAW_BLOCK` samples from the generator the run would use."""

    DRAW_BLOCK = 65536

    def __init__(self, loop: CompiledLoop):
        self.loop = loop
        p = loop.pack(0)
        sim, plant = loop.sim_params, loop.plant
        self._rng = FaultInjector(sim.faults, plant.n, False).rng
        self._cols = p.draws.shape[1]
        self._draws, self._base = np.zeros((0 if self._cols else 1, self._cols)), 0
        self._rows = np.zeros((1, loop.width))
        self.row = self._rows[0]
        self._k = 0
        self.law_status = np.zeros(1, np.int64)
        module = loop.module
        parts = safety_parts(p.safety_p, plant.n)
        #: every argument of ``sample`` but k, the draws and their row, by name
        self._inputs = {
            **{f: getattr(p, f) for f in SAMPLE_PARAMS},
            "period_ns": loop.period_ns, "clock_ns": loop.period_ns,
            "substeps": loop.sim_params.substeps, "input_kind": loop.input_kind,
            "state_limit": STATE_LIMIT, "n_outputs": loop.n_outputs,
            "n_truth": loop.n_truth, "parts": parts,
            **dict(zip(SAMPLE_STATES, module.sample_states(
                p.x0, p.z0, p.x_hat0, plant.n, loop.n_ref, loop.n_signals, parts[2],
                loop.n_outputs, loop.n_truth, loop.loop.law.work_size, plant.work_size),
                strict=True))}
        self._bind()

    def _bind(self) -> None:
        """``sample``'s tuples (:data:`~robotctl_ros.kernels.loop.SAMPLE_PARAMS`, ...)."""
        self._samples = None                # (its entry point, at the first step)
        self._tuples = tuple(tuple(self._inputs[name] for name in names)
                             for names in (SAMPLE_PARAMS, SAMPLE_CONSTS, SAMPLE_STATES))

    def adopt(self, p: Packed) -> None:
        """Values changed while running (:mod:`robotctl_ros.retune`): the plant's, the law's,
        the reference's, the observer's and the limits' packed parameters from the next
        sample on; the states and scratch carry over."""
        self._inputs.update({f: getattr(p, f) for f in ("plant_p", "law_p", "ref_p", "obs_p",
                                                         "safety_p")})
        self._inputs["parts"] = safety_parts(p.safety_p, self.loop.plant.n)
        self._bind()

    def step(self, k: int) -> int:
        """Sample k into :attr:`row`; its :class:`~robotctl_ros.kernels.loop.LoopStatus` (OK:
        done, x at k + 1; else see :meth:`CompiledLoop.error`). Samples must come in order
        0, 1, 2, ..."""
        self._k = k
        if self._cols and k - self._base >= len(self._draws):
            self._base = k
            self._draws = self._rng.standard_normal((self.DRAW_BLOCK, self._cols))
        args = (k, 1, ALL_STEPS, *self._tuples, self._draws, self._base, self._rows,
                self.law_status)
        if self._samples is None:
            self._samples = entry(self.loop.module.samples, *args)
        return self._samples(*args)[1]

    def error(self, status: int) -> Exception | None:
        """The exception of a failed :meth:`step`, as the offline run raises it."""
        rows = np.broadcast_to(self.row, (self._k + 1, self.row.size))   # (row k: this one)
        return self.loop.error(rows, self._k, status, int(self.law_status[0]) or 1)
