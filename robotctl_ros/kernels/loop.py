"""The closed loop of one scenario: a sample in four steps, and whole runs of it (templates,
bound per combination of plant, observer, law and reference by
:func:`robotctl_ros.compiled.loop_kernels`, :mod:`robotctl_ros.kernels.bind`).

A sample k, in the order the nodes react to each other, each step the one the nodes call:

1. :func:`sense` (the plant): its sensors at x_k, then the sensor faults (noise from the draws'
   row ``draw_row``: position noise in its first n columns where ``noise_q`` is set, then
   velocity noise; then encoder quantisation);
2. :func:`observe` (the observer, where the scenario has one): its estimate from the measured
   positions and the applied hub torque;
3. :func:`control` (the controller) on its input (:class:`InputKind`): the reference at t_k,
   the safety layer (:mod:`robotctl_ros.kernels.safety`: the input against its soft limits,
   the reference from the first sample's posture), the law, the command limits;
4. :func:`actuate` (the plant): the command checked finite, saturated to ±``limit``, RK4 to
   x_{k+1} (:func:`robotctl_ros.kernels.integrate.advance`), the state checked inside
   ±``state_limit``.

:func:`sample` is the four in a row with the sample's record row written between the third and
the fourth (:func:`record`, :data:`COLUMNS`), what the in-process loop calls once per tick
(:class:`robotctl_ros.compiled.Stepper`); :func:`run` calls it per k, :func:`run_batch` runs R
runs on numba's threads (``prange``), :func:`run_serial` one after the other without the GIL
(a Dask worker's threads must not enter numba's pool at once). A run of a batch is the same
``run`` call, so a batch equals R single runs bit for bit. Times are k·period_ns·1e-9 and
periods period_ns·1e-9, as the simulator's.
"""
from __future__ import annotations

from enum import IntEnum, IntFlag

import numpy as np
from numba import njit, prange

from robotctl_ros.kernels.bind import slot, template
from robotctl_ros.kernels.integrate import advance, put
from robotctl_ros.kernels.safety import (
    approach,
    limit_command,
    safety_parts,
    state_beyond_limits,
)

#: the kernels a combination binds (:mod:`robotctl_ros.kernels.bind`)
sensors = slot("sensors", "(t, x, u_applied, p, w, q, dq, effort, wrench)")
plant_outputs = slot("plant_outputs", "(t, x, p, w, out)")
plant_truth = slot("plant_truth", "(x, p, w, pos, vel)")
law_step = slot("law_step", "(t, z, q, dq, effort, wrench, qd, dqd, ddqd, p, w, z_next, u, "
                            "signals) -> status")
ref_sample = slot("ref_sample", "(t, p, qd, dqd, ddqd)")
observer_advance = slot("observer_advance", "(period, x1_prev, x1, tau, p, x_hat, work)")



@njit(cache=True, nogil=True)
def no_observer(period, x1_prev, x1, tau, p, x_hat, work):
    """The observer slot of a scenario without one (never called: its ``obs_p`` is empty)."""


@njit(cache=True, nogil=True)
def no_sensors(t, x, u_applied, p, w, q, dq, effort, wrench):
    """The sensors slot of a node that has no plant (the controller's step)."""


@njit(cache=True, nogil=True)
def no_derivative(t, x, u, p, w, out):
    """The derivative slot of a node that has no plant."""


@njit(cache=True, nogil=True)
def no_law(t, z, q, dq, effort, wrench, qd, dqd, ddqd, p, w, z_next, u, signals):
    """The law slot of a node that has no controller (the plant's step)."""
    return 0


@njit(cache=True, nogil=True)
def no_reference(t, p, qd, dqd, ddqd):
    """The reference slot of a node that has no controller."""


#: the blocks of a record row, with their widths by (nx: state, n: joints, r: reference
#: coordinates (the joints, or a task's), m: signals,
#: o: plant outputs, g: further ground-truth coordinates, e: observer estimates)
COLUMNS = (("x", "nx"), ("u_applied", "n"), ("q_true", "n"), ("dq_true", "n"),
           ("q", "n"), ("dq", "n"), ("effort", "n"), ("wrench", "6"), ("u", "n"),
           ("qd", "r"), ("dqd", "r"), ("signals", "m"), ("outputs", "o"), ("truth_q", "g"),
           ("truth_dq", "g"), ("dq_est", "e"))


class LoopStatus(IntEnum):
    """How a run (or a sample) ended; the sample ``done`` is the one it names."""

    OK = 0
    NON_FINITE_COMMAND = 1      # the command of sample ``done`` is not finite
    DIVERGED = 2                # the state left the bound integrating from sample ``done``
    LAW_REFUSED = 3             # the law refused sample ``done`` (its status in law_status)
    BEYOND_LIMITS = 4           # the controller's input is beyond a soft limit (the code of
    #                             safety.state_beyond_limits in law_status)

    @property
    def message(self) -> str:
        return {0: "complete", 1: "a command that is not finite",
                2: "the plant's state left its finite range",
                3: "the law could not answer a sample",
                4: "a measured state beyond the controller's soft limits"}[self.value]


class InputKind(IntEnum):
    """What the controller reads (``robotctl.controller_input``)."""

    MEASURED = 0        # joint_states: the sensors, faults included
    TRUE_STATE = 1      # ground_truth/joint_states
    OBSERVER = 2        # observer/joint_states: measured positions, estimated rates


#: the controller's input topic -> its :class:`InputKind`
INPUT_TOPICS = {"joint_states": InputKind.MEASURED,
                "ground_truth/joint_states": InputKind.TRUE_STATE,
                "observer/joint_states": InputKind.OBSERVER}

#: per-joint scratch rows of ``joint_buf`` (n each), by name
JOINT_ROWS = ("q_true", "dq_true", "q_meas", "dq_meas", "effort", "u", "u_applied", "u_last",
              "q_first", "dq_est", "x1_prev")
(Q_TRUE, DQ_TRUE, Q_MEAS, DQ_MEAS, EFFORT, U, U_APPLIED, U_LAST, Q_FIRST, DQ_EST,
 X1_PREV) = range(len(JOINT_ROWS))


class Step(IntFlag):
    """The steps of a sample (:func:`samples` takes those its ``steps`` names): the fused loop
    takes them all, a node its own (the plant :data:`SENSE` and :data:`ACTUATE`, the
    controller :data:`CONTROL`, the observer :data:`OBSERVE`)."""

    SENSE = 1       # the plant's sensors at x_k, the sensor faults
    TRUTH = 2       # the plant's outputs and further ground-truth coordinates at x_k
    OBSERVE = 4     # the observer's estimate from the measured positions and the hub torque
    CONTROL = 8     # the controller's answer on its input (reference, safety layer, law)
    RECORD = 16     # the sample's record row
    ACTUATE = 32    # the command saturated, RK4 to x_{k+1}, the state bound
    ALL = SENSE | TRUTH | OBSERVE | CONTROL | RECORD | ACTUATE


#: the steps as the plain ints the kernel tests (numba has no ``&`` on an IntFlag)
_SENSE, _TRUTH, _OBSERVE, _CONTROL, _RECORD, _ACTUATE = (int(s) for s in Step if s is not Step.ALL)
#: every step, as the int :func:`samples` takes
ALL_STEPS = int(Step.ALL)


@template(nogil=True, inline="always")
def samples(k0, count, steps, params, consts, states, draws, draw_from, rec,
            law_status):
    """Samples k0, ..., k0 + count - 1 on the caller's states and scratch (the tuples
    :data:`SAMPLE_PARAMS`, :data:`SAMPLE_CONSTS`, :data:`SAMPLE_STATES`, made once by
    :func:`sample_states`: a view made per sample costs a reference-count round trip), each
    sample the ``steps`` (:class:`Step`, as an int: where the caller gives a constant and
    the call is inlined, the others are compiled away), in this order:

    - SENSE: the sensors at x_k (true q, q̇, effort, wrench), then the sensor faults (noise
      from row k - ``draw_from`` of ``draws``: position noise in its first n columns where
      ``noise_q`` is set, then velocity noise; then encoder quantisation); TRUTH: the plant's
      outputs and ground-truth coordinates;
    - OBSERVE: the observer's estimate (where ``obs_p`` is not empty) from the measured
      positions and the hub torque applied since k - 1;
    - CONTROL at t = k·clock_ns·1e-9 on the input ``input_kind`` (:class:`InputKind`): the
      reference, the safety layer (:mod:`robotctl_ros.kernels.safety`: the input against its
      soft limits, the reference from the posture of sample 0, the command limits with their
      count as the last signal), the law, the command checked finite;
    - RECORD: row k - k0 of ``rec`` (:data:`COLUMNS`);
    - then, the sample answered (OK), the law state and command committed (CONTROL) and
      ACTUATE: the command saturated to ±``limit``, RK4 to x_{k+1}, the state checked inside
      ±``state_limit``.

    (samples done, :class:`LoopStatus`): the first that failed, or k0 + count. The fused
    loop takes every step (:func:`run`; the in-process loop one sample per tick,
    :class:`robotctl_ros.compiled.Stepper`); the nodes take theirs, each one call per sample
    (:mod:`robotctl_ros.kernels.steps`), so every path computes the same numbers in the same
    order. ``clock_ns``: the period, or 1 where k is a stamp's nanoseconds (a node's time
    origin); ``saturated[0]`` counts the samples whose command the actuators saturated."""
    plant_p, law_p, ref_p, obs_p, safety_p, noise_q, noise_dq, q_step, quantised, limit = params
    period_ns, clock_ns, substeps, input_kind, state_limit, n_outputs, n_truth, parts = consts
    (x, x_next, z, z_next, x_hat, q_true, dq_true, q_meas, dq_meas, effort, u, u_applied,
     u_last, q_first, dq_est, x1_prev, wrench, qd, dqd, ddqd, signals, law_signals, outputs,
     truth_q, truth_dq, obs_work, rk4_work, law_work, plant_work, saturated) = states
    n = limit.size
    period = period_ns * 1e-9
    noisy_q = noise_q.max() > 0.0
    noisy_dq = noise_dq.max() > 0.0
    dq_draws_at = n if noisy_q else 0
    state_limited, from_posture, limited_signal = parts
    q_in, dq_in = q_meas, dq_meas
    if input_kind == InputKind.TRUE_STATE:
        q_in, dq_in = q_true, dq_true
    elif input_kind == InputKind.OBSERVER:
        dq_in = dq_est
    for k in range(k0, k0 + count):
        t = (k * clock_ns) * 1e-9
        status = LoopStatus.OK
        if steps & _SENSE:
            sensors(t, x, u_applied, plant_p, plant_work, q_true, dq_true, effort, wrench)
            draw_row = k - draw_from
            for i in range(n):
                v = q_true[i]
                if noisy_q:
                    v = v + noise_q[i] * draws[draw_row, i]
                if quantised[i] != 0.0:
                    v = np.rint(v / q_step[i]) * q_step[i]
                q_meas[i] = v
                w = dq_true[i]
                if noisy_dq:
                    w = w + noise_dq[i] * draws[draw_row, dq_draws_at + i]
                dq_meas[i] = w
        if steps & _OBSERVE and obs_p.size:
            if k > 0:
                observer_advance(period, x1_prev, q_meas, effort[0], obs_p, x_hat, obs_work)
            for i in range(n):
                x1_prev[i] = q_meas[i]
                dq_est[i] = x_hat[n + i]
        if steps & _CONTROL:
            ref_sample(t, ref_p, qd, dqd, ddqd)
            beyond = state_beyond_limits(q_in, dq_in, safety_p) if state_limited else 0
            if k == 0:
                for i in range(n):
                    q_first[i] = q_in[i]
            if from_posture:
                approach(t, safety_p, q_first, qd, dqd, ddqd)
            law_code = law_step(t, z, q_in, dq_in, effort, wrench, qd, dqd, ddqd, law_p,
                                law_work, z_next, u, law_signals)
            if limited_signal:
                signals[signals.size - 1] = limit_command(u, u_last, safety_p, period)
            if beyond != 0:
                law_status[0] = beyond
                status = LoopStatus.BEYOND_LIMITS
            elif law_code != 0:
                law_status[0] = law_code
                status = LoopStatus.LAW_REFUSED
            else:
                for i in range(n):
                    if not np.isfinite(u[i]):
                        status = LoopStatus.NON_FINITE_COMMAND
                        break
        if steps & _TRUTH:
            if n_outputs:
                plant_outputs(t, x, plant_p, plant_work, outputs)
            if n_truth:
                plant_truth(x, plant_p, plant_work, truth_q, truth_dq)
        if steps & _RECORD:
            row = rec[k - k0]
            col = put(row, 0, x, x.size)
            col = put(row, col, u_applied, n)
            col = put(row, col, q_true, n)
            col = put(row, col, dq_true, n)
            col = put(row, col, q_meas, n)
            col = put(row, col, dq_meas, n)
            col = put(row, col, effort, n)
            col = put(row, col, wrench, 6)
            col = put(row, col, u, n)
            col = put(row, col, qd, qd.size)
            col = put(row, col, dqd, dqd.size)
            col = put(row, col, signals, signals.size)
            col = put(row, col, outputs, n_outputs)
            col = put(row, col, truth_q, n_truth)
            col = put(row, col, truth_dq, n_truth)
            if col < row.size:
                put(row, col, dq_est, n)
        if status != LoopStatus.OK:
            return k, status
        if steps & _CONTROL:
            for i in range(z.size):
                z[i] = z_next[i]
            for i in range(n):
                u_last[i] = u[i]
        if steps & _ACTUATE:
            clipped = False
            for i in range(n):
                v = min(max(u[i], -limit[i]), limit[i])
                clipped = clipped or v != u[i]
                u_applied[i] = v
            saturated[0] += clipped
            advance(t, x, u_applied, plant_p, period, substeps, rk4_work, plant_work, x_next)
            for i in range(x.size):
                if not -state_limit <= x_next[i] <= state_limit:
                    return k, LoopStatus.DIVERGED
            for i in range(x.size):
                x[i] = x_next[i]
    return k0 + count, LoopStatus.OK


@template(nogil=True, inline="always")
def sample_states(x0, z0, x_hat0, n, n_ref, n_signals, limited_signal, n_outputs, n_truth,
                  law_work_size, plant_work_size):
    """The states (copies of x(0), z(0), x̂(0)) and scratch of :func:`samples`, as its tuple
    :data:`SAMPLE_STATES`."""
    joint_buf = np.zeros((len(JOINT_ROWS), n))
    ref_buf, truth_buf = np.empty((3, n_ref)), np.empty((2, n_truth))
    signals = np.empty(n_signals)
    return (x0.copy(), np.empty(x0.size), z0.copy(), np.empty(z0.size), x_hat0.copy(),
            joint_buf[Q_TRUE], joint_buf[DQ_TRUE], joint_buf[Q_MEAS], joint_buf[DQ_MEAS],
            joint_buf[EFFORT], joint_buf[U], joint_buf[U_APPLIED], joint_buf[U_LAST],
            joint_buf[Q_FIRST], joint_buf[DQ_EST], joint_buf[X1_PREV], np.empty(6),
            ref_buf[0], ref_buf[1], ref_buf[2], signals,
            signals[:n_signals - int(limited_signal)], np.empty(n_outputs), truth_buf[0],
            truth_buf[1], np.zeros((8, 2 * n)), np.zeros((5, x0.size)),
            np.zeros(law_work_size), np.zeros(plant_work_size), np.zeros(1, np.int64))


#: :func:`samples`' tuples, by what they hold: the run's packed inputs, its constants, and
#: the states and scratch the caller keeps between samples (:func:`sample_states`)
SAMPLE_PARAMS = ("plant_p", "law_p", "ref_p", "obs_p", "safety_p", "noise_q", "noise_dq",
                 "q_step", "quantised", "limit")
SAMPLE_CONSTS = ("period_ns", "clock_ns", "substeps", "input_kind", "state_limit", "n_outputs",
                 "n_truth", "parts")
SAMPLE_STATES = ("x", "x_next", "z", "z_next", "x_hat") + JOINT_ROWS[:8] + (
    "q_first", "dq_est", "x1_prev", "wrench", "qd", "dqd", "ddqd", "signals", "law_signals",
    "outputs", "truth_q", "truth_dq", "obs_work", "rk4_work", "law_work", "plant_work",
    "saturated")


@template(nogil=True)
def run(x0, plant_p, z0, law_p, ref_p, obs_p, safety_p, x_hat0, period_ns, substeps,
        n_samples, input_kind, n_ref, draws, noise_q, noise_dq, q_step, quantised, limit,
        state_limit, n_signals, n_outputs, n_truth, law_work_size, plant_work_size, rec,
        law_status):
    """A run of ``n_samples`` from x(0), z(0), x̂(0): (samples done, :class:`LoopStatus`); the
    row of sample ``done`` is recorded in every case."""
    parts = safety_parts(safety_p, limit.size)
    params = (plant_p, law_p, ref_p, obs_p, safety_p, noise_q, noise_dq, q_step, quantised,
              limit)
    consts = (period_ns, period_ns, substeps, input_kind, state_limit, n_outputs, n_truth,
              parts)
    states = sample_states(x0, z0, x_hat0, limit.size, n_ref, n_signals, parts[2], n_outputs,
                           n_truth, law_work_size, plant_work_size)
    return samples(0, n_samples, ALL_STEPS, params, consts, states, draws, 0, rec, law_status)


@template(parallel=True)
def run_batch(x0, plant_p, z0, law_p, ref_p, obs_p, safety_p, x_hat0, period_ns, substeps,
              n_samples, input_kind, n_ref, draws, noise_q, noise_dq, q_step, quantised,
              limit, state_limit, n_signals, n_outputs, n_truth, law_work_size,
              plant_work_size, rec, law_status, done, status):
    """R runs of :func:`run` on numba's threads, one per leading index of every per-run
    argument (:data:`RUN_INPUTS`); each run's samples done and status into ``done``,
    ``status``."""
    for r in prange(x0.shape[0]):
        d, s = run(x0[r], plant_p[r], z0[r], law_p[r], ref_p[r], obs_p[r], safety_p[r],
                   x_hat0[r], period_ns, substeps, n_samples, input_kind, n_ref, draws[r],
                   noise_q[r], noise_dq[r], q_step[r], quantised[r], limit[r], state_limit,
                   n_signals, n_outputs, n_truth, law_work_size, plant_work_size, rec[r],
                   law_status[r])
        done[r] = d
        status[r] = s


@template(nogil=True)
def run_serial(x0, plant_p, z0, law_p, ref_p, obs_p, safety_p, x_hat0, period_ns, substeps,
               n_samples, input_kind, n_ref, draws, noise_q, noise_dq, q_step, quantised,
               limit, state_limit, n_signals, n_outputs, n_truth, law_work_size,
               plant_work_size, rec, law_status, done, status):
    """:func:`run_batch` one run after the other, the GIL released (for callers that bring
    their own threads)."""
    for r in range(x0.shape[0]):
        d, s = run(x0[r], plant_p[r], z0[r], law_p[r], ref_p[r], obs_p[r], safety_p[r],
                   x_hat0[r], period_ns, substeps, n_samples, input_kind, n_ref, draws[r],
                   noise_q[r], noise_dq[r], q_step[r], quantised[r], limit[r], state_limit,
                   n_signals, n_outputs, n_truth, law_work_size, plant_work_size, rec[r],
                   law_status[r])
        done[r] = d
        status[r] = s


#: the templates of a scenario's closed loop (bound together)
TEMPLATES = (advance, samples, sample_states, run, run_batch, run_serial)

#: ``run``'s per-run inputs (a batch gives one per run, leading index r), by what they hold:
#: a run's packed inputs (:class:`robotctl_ros.compiled.Packed`)
RUN_INPUTS = {
    "x0": "plant state x(0)",
    "plant_p": "the plant's packed parameters",
    "z0": "law state z(0)",
    "law_p": "the law's packed parameters",
    "ref_p": "the reference's packed parameters",
    "obs_p": "the observer's packed parameters (empty without one)",
    "safety_p": "the controller's limits and soft start (kernels.safety)",
    "x_hat0": "the observer's initial estimate [x̂1; x̂2]",
    "draws": "sensor-noise draws, a row per sample",
    "noise_q": "position noise σ per joint [rad or m]",
    "noise_dq": "velocity noise σ per joint [rad/s or m/s]",
    "q_step": "encoder step per joint [rad or m] (1 where none)",
    "quantised": "1 where the encoder quantises, else 0",
    "limit": "the plant's actuator limit |u_i| (inf: none)",
}
#: ``run``'s arguments, in order: the per-run inputs above, the loop's constants and its
#: outputs (``rec``, ``law_status``: per run too)
RUN_ARGS = run.__code__.co_varnames[:run.__code__.co_argcount]
