"""The closed loop of one scenario as compiled code (a template, instantiated per combination of
plant, observer, law and reference by :func:`robotctl_ros.kernels.codegen.loop_module`).

Per sample k, in the order the nodes react to each other (as ``robotctl_ros.runner``): the
plant's sensors at x_k, sensor faults (noise from the pre-drawn ``draws[k]``: position noise in
the first n columns when ``noise_q`` is set, then velocity noise; then encoder quantisation),
the observer's estimate (where the scenario has one) from the measured positions and the
applied hub torque, the reference at t_k, the law on the controller's input (measured, the true
joint state, or the observer's rates: ``input_kind``), the command through the safety layer
(:mod:`robotctl_ros.kernels.safety`: the controller's input against its soft limits, the
reference from the first sample's posture, the command within the actuator limits
``safety_p``), checked finite, the plant's actuator saturation to ±``limit``, RK4 to x_{k+1},
the state checked inside ±``state_limit``. Times are k·period_ns·1e-9 and periods
period_ns·1e-9, as the simulator's.

Row k of ``rec`` receives, in :data:`COLUMNS` order: x_k, the input applied over the last
period, the true and the measured q and q̇, effort, wrench (6), command u, q_d, q̇_d, the law's
signals, the plant's outputs, the plant's further ground-truth coordinates and their rates (a
task pose, where the plant's ground truth has one), the observer's rate estimate. ``run``
returns (samples done, :class:`LoopStatus`); the row of sample ``done`` is recorded in every
case. ``sample`` does one k of it with the state kept by the caller, what the in-process
control loop calls once per tick (:class:`robotctl_ros.compiled.Stepper`); both are
instantiated from one text (:data:`BODY`), so they compute the same.

Their arguments are declared once, here (:data:`RUN_INPUTS`, :data:`SAMPLE_INPUTS`): the
templates' signatures, the batch entries and the Python call sites are generated from them.

``run_batch`` runs R loops in parallel threads (``prange``), one per leading index of every
per-run argument; each is the same ``run`` call, so a batch equals R single runs bit for bit.
``run_serial`` runs them one after the other without the GIL, for callers that bring their own
threads (a Dask worker: numba's default thread pool must not be entered from several threads
at once).
"""
from __future__ import annotations

from enum import IntEnum
from textwrap import indent
from typing import NamedTuple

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


class LoopInput(NamedTuple):
    """One argument of ``run``: its name, whether a batch gives one per run (leading index r),
    and what it holds."""

    name: str
    per_run: bool
    doc: str


#: ``run``'s arguments, in order. The per-run inputs but ``rec`` and ``law_status`` are a run's
#: packed inputs (:class:`robotctl_ros.compiled.Packed`)
RUN_INPUTS = tuple(LoopInput(*a) for a in (
    ("x0", True, "plant state x(0)"),
    ("plant_p", True, "the plant's packed parameters"),
    ("z0", True, "law state z(0)"),
    ("law_p", True, "the law's packed parameters"),
    ("ref_p", True, "the reference's packed parameters"),
    ("obs_p", True, "the observer's packed parameters (empty without one)"),
    ("safety_p", True, "the controller's limits and soft start (kernels.safety)"),
    ("x_hat0", True, "the observer's initial estimate [x̂1; x̂2]"),
    ("period_ns", False, "sample period [ns]"),
    ("substeps", False, "RK4 steps per period"),
    ("n_samples", False, "samples to run"),
    ("input_kind", False, "the controller's input: 0 measured, 1 true state, 2 observer rates"),
    ("n_ref", False, "reference coordinates"),
    ("draws", True, "sensor-noise draws, a row per sample"),
    ("noise_q", True, "position noise σ per joint [rad or m]"),
    ("noise_dq", True, "velocity noise σ per joint [rad/s or m/s]"),
    ("q_step", True, "encoder step per joint [rad or m] (1 where none)"),
    ("quantised", True, "1 where the encoder quantises, else 0"),
    ("limit", True, "the plant's actuator limit |u_i| (inf: none)"),
    ("state_limit", False, "the largest |state| the plant may reach"),
    ("n_signals", False, "the controller's signals (the law's, and 'limited')"),
    ("n_outputs", False, "plant outputs"),
    ("n_truth", False, "further ground-truth coordinates"),
    ("rec", True, "the record rows (n_samples, width), written"),
    ("law_status", True, "(1,): the law's or the limits' code when one stops the run"),
))
#: the run inputs a run's packed inputs hold (the rest are the loop's constants and outputs)
PACKED = tuple(a.name for a in RUN_INPUTS if a.per_run and a.name not in ("rec", "law_status"))

#: per-joint scratch rows of ``joint_buf`` (n each), by name
JOINT_ROWS = ("q_true", "dq_true", "q_meas", "dq_meas", "effort", "u", "u_applied", "u_last",
              "q_first", "dq_est", "x1_prev")
#: ``sample``'s arguments, in order: the loop's constants, the draws' row, the states and the
#: scratch it keeps between samples (:class:`robotctl_ros.compiled.Stepper`)
SAMPLE_INPUTS = ("k", "plant_p", "law_p", "ref_p", "obs_p", "safety_p", "period_ns",
                 "substeps", "input_kind", "draws", "draw_row", "noise_q", "noise_dq", "q_step",
                 "quantised", "limit", "state_limit", "n_outputs", "n_truth", "x", "x_next",
                 "z", "z_next", "x_hat", "joint_buf", "wrench", "ref_buf", "signals",
                 "outputs", "truth_buf", "obs_work", "rk4_work", "law_work", "plant_work",
                 "row", "law_status")

#: one sample's work, written once and instantiated twice: as the body of ``sample`` (its
#: failures returned as a status) and inlined in ``run``'s loop (numba does not inline a call
#: with this many arguments, and the call cost 4-18 % per sample). ``{stop}``: how a failure
#: ends it; ``row``, ``draw_row``: the record row and the draws' row of sample k; the
#: observer's lines at ``{OBSERVE}``
BODY = '''
t = (k * period_ns) * 1e-9
sensors(t, x, u_applied, plant_p, plant_work, q_true, dq_true, effort, wrench)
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
{OBSERVE}
ref_sample(t, ref_p, qd, dqd, ddqd)
if input_kind == 1:
    q_in, dq_in = q_true, dq_true
elif input_kind == 2:
    q_in, dq_in = q_meas, dq_est
else:
    q_in, dq_in = q_meas, dq_meas
beyond = state_beyond_limits(q_in, dq_in, safety_p) if state_limited else 0
if k == 0:
    q_first[:] = q_in
if from_posture:
    approach(t, safety_p, q_first, qd, dqd, ddqd)
law_code = law_step(t, z, q_in, dq_in, effort, wrench, qd, dqd, ddqd, law_p, law_work, z_next,
                    u, law_signals)
if limited_signal:
    signals[signals.size - 1] = limit_command(u, u_last, safety_p, period)
    u_last[:] = u
if n_outputs:
    plant_outputs(t, x, plant_p, plant_work, outputs)
if n_truth:
    plant_truth(x, plant_p, plant_work, truth_q, truth_dq)
col = put(row, 0, x, nx)
for a in (u_applied, q_true, dq_true, q_meas, dq_meas, effort):
    col = put(row, col, a, n)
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
if beyond != 0:
    law_status[0] = beyond
    {stop}{BEYOND_LIMITS}
if law_code != 0:
    law_status[0] = law_code
    {stop}{LAW_REFUSED}
for i in range(n):
    if not np.isfinite(u[i]):
        {stop}{NON_FINITE_COMMAND}
for i in range(n):
    u_applied[i] = min(max(u[i], -limit[i]), limit[i])
advance(t, x, u_applied, plant_p, period, substeps, rk4_work, plant_work, x_next)
for i in range(nx):
    if not -state_limit <= x_next[i] <= state_limit:
        {stop}{DIVERGED}
x[:] = x_next
z[:] = z_next
'''

#: the observer's lines of the sample (``{OBSERVE}``), where the scenario has one
OBSERVE = '''
if k > 0:
    observer_advance(period, x1_prev, q_meas, effort[0], obs_p, x_hat, obs_work)
x1_prev[:] = q_meas
for i in range(n):
    dq_est[i] = x_hat[n + i]
'''

#: the per-run constants and the named views both instantiations derive first
PREAMBLE = '''
    n = limit.size
    nx = x.size
    period = period_ns * 1e-9
    noisy_q = noise_q.max() > 0.0
    noisy_dq = noise_dq.max() > 0.0
    dq_draws_at = n if noisy_q else 0
    # the safety layer's parts this run has (decided once): soft state limits, a reference
    # from the first posture, command limits (with their count as the last signal)
    state_limited, from_posture, limited_signal = safety_parts(safety_p, n)
    law_signals = signals[:signals.size - int(limited_signal)]
''' + "".join(f"    {name} = joint_buf[{i}]\n" for i, name in enumerate(JOINT_ROWS)) + '''
    qd, dqd, ddqd = ref_buf[0], ref_buf[1], ref_buf[2]
    truth_q, truth_dq = truth_buf[0], truth_buf[1]
'''

#: one sample, what the in-process loop calls once per tick (the state x, z, the observer's
#: and the scratch kept by the caller); row: the record row; returns the status
SAMPLE = '''
@njit(cache=True, nogil=True)
def sample(''' + ", ".join(SAMPLE_INPUTS) + '''):
''' + PREAMBLE + "{BODY}" + '''
    return 0
'''

#: ``run``: the scratch made once, then the body per sample
LOOP = '''
@njit(cache=True, nogil=True)
def run(''' + ", ".join(a.name for a in RUN_INPUTS) + '''):
    x = x0.copy()
    x_next = np.empty(x0.size)
    z = z0.copy()
    z_next = np.empty(z0.size)
    x_hat = x_hat0.copy()
    joint_buf = np.zeros((''' + str(len(JOINT_ROWS)) + ''', limit.size))
    wrench = np.empty(6)
    ref_buf = np.empty((3, n_ref))
    signals = np.empty(n_signals)
    outputs = np.empty(n_outputs)
    truth_buf = np.empty((2, n_truth))
    obs_work = np.zeros((8, 2 * limit.size))
    rk4_work = np.zeros((5, x0.size))
    law_work = np.zeros(LAW_WORK)
    plant_work = np.zeros(PLANT_WORK)
''' + PREAMBLE + '''
    for k in range(n_samples):
        row = rec[k]
        draw_row = k
{BODY}
    return n_samples, 0
'''


def instantiate(observer: bool) -> str:
    """``sample`` and ``run`` of one combination: the same body in both, with or without the
    observer's lines."""
    body = BODY.replace("{OBSERVE}", OBSERVE if observer else "")
    for status in LoopStatus:
        body = body.replace("{" + status.name + "}", str(int(status)))
    return (SAMPLE.replace("{BODY}", indent(body.replace("{stop}", "return "), "    ")) +
            LOOP.replace("{BODY}", indent(body.replace("{stop}", "return k, "), " " * 8)))


def batch(name: str, flags: str, loop: str) -> str:
    """R runs of ``run`` (the per-run inputs indexed by the run r): ``run_batch`` (numba's
    threads, ``prange``) or ``run_serial`` (one after the other, the GIL released)."""
    args = ", ".join(a.name for a in RUN_INPUTS)
    call = ", ".join(f"{a.name}[r]" if a.per_run else a.name for a in RUN_INPUTS)
    return f'''
@njit(cache=True, {flags})
def {name}({args}, done, status):
    for r in {loop}(x0.shape[0]):
        d, s = run({call})
        done[r] = d
        status[r] = s
'''
