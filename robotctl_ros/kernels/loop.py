"""The closed loop of one scenario as compiled code (a template, instantiated per combination of
plant, observer, law and reference by :func:`robotctl_ros.kernels.codegen.loop_module`).

Per sample k, in the order the nodes react to each other (as ``robotctl_ros.runner``): the
plant's sensors at x_k, sensor faults (noise from the pre-drawn ``draws[k]``: position noise in
the first n columns when ``noise_q`` is set, then velocity noise; then encoder quantisation),
the observer's estimate (where the scenario has one) from the measured positions and the
applied hub torque, the reference at t_k, the law on the controller's input (measured, the true
joint state with ``truth_input``, or the observer's rates with ``observer_input``), the command
through the safety layer (:mod:`robotctl_ros.kernels.safety`: the controller's input
against its soft limits, the reference from the first sample's posture, the command within the
actuator limits ``pc``), checked finite, the plant's actuator saturation to ±``limit``, RK4
to x_{k+1}, the state checked inside
±``state_limit``. Times are k·period_ns·1e-9 and periods period_ns·1e-9, as the simulator's.

Row k of ``rec`` receives, in :data:`COLUMNS` order: x_k, the input applied over the last
period, the true and the measured q and q̇, effort, wrench (6), command u, q_d, q̇_d, the law's
signals, the plant's outputs, the plant's further ground-truth coordinates and their rates (a
task pose, where the plant's ground truth has one), the observer's rate estimate. ``run``
returns (samples done, status): 0 ok; 1 the command of sample ``done`` is not finite; 2 the
state left the bound integrating from sample ``done``; 3 the law refused sample ``done`` (its
status in ``law``); 4 the controller's input of sample ``done`` is beyond a soft limit (the
:func:`~robotctl_ros.kernels.safety.state_beyond_limits` code in ``law``); the row of sample
``done`` is recorded in every case. ``sample`` does one
k of it with the state kept by the caller, what the in-process control loop calls once per
tick (:class:`robotctl_ros.compiled.Stepper`); both are instantiated from one text
(:data:`BODY`), so they compute the same.

``run_batch`` runs R loops in parallel threads (``prange``), one per leading index of every
per-run argument; each is the same ``run`` call, so a batch equals R single runs bit for bit.
``run_serial`` runs them one after the other without the GIL, for callers that bring their own
threads (a Dask worker: numba's default thread pool must not be entered from several threads
at once).
"""
from __future__ import annotations

from textwrap import indent

#: the blocks of a record row, with their widths by (nx: state, n: joints, r: reference
#: coordinates (the joints, or a task's), m: signals,
#: o: plant outputs, g: further ground-truth coordinates, e: observer estimates)
COLUMNS = (("x", "nx"), ("u_applied", "n"), ("q_true", "n"), ("dq_true", "n"),
           ("q", "n"), ("dq", "n"), ("effort", "n"), ("wrench", "6"), ("u", "n"),
           ("qd", "r"), ("dqd", "r"), ("signals", "m"), ("outputs", "o"), ("truth_q", "g"),
           ("truth_dq", "g"), ("dq_est", "e"))

#: one sample's work, written once and instantiated twice: as the body of ``sample`` (its
#: failures returned as a status) and inlined in ``run``'s loop (numba does not inline a call
#: with this many arguments, and the call cost 4-18 % per sample). ``{stop}``: how a failure
#: ends it; ``row``, ``d``: the record row and the draws' row of sample k; the observer's lines
#: at ``{OBSERVE}``
BODY = '''
t = (k * period_ns) * 1e-9
sensors(t, x, ua, pp, wp, qs, dqs, eff, wr)
for i in range(n):
    v = qs[i]
    if nq:
        v = v + noise_q[i] * draws[d, i]
    if quantised[i] != 0.0:
        v = np.rint(v / q_step[i]) * q_step[i]
    qm[i] = v
    w = dqs[i]
    if ndq:
        w = w + noise_dq[i] * draws[d, ndq_at + i]
    dqm[i] = w
{OBSERVE}
ref_sample(t, pr, qd, dqd, ddqd)
if input_kind == 1:
    qi, dqi = qs, dqs
elif input_kind == 2:
    qi, dqi = qm, dqe
else:
    qi, dqi = qm, dqm
beyond = state_beyond_limits(qi, dqi, pc) if state_limited else 0
if k == 0:
    q0[:] = qi
if from_posture:
    approach(t, pc, q0, qd, dqd, ddqd)
st = law_step(t, z, qi, dqi, eff, wr, qd, dqd, ddqd, pl, work_law, zn, u, sig_law)
if n_lim_sig:
    sig[sig.size - 1] = limit_command(u, uc, pc, period)
    uc[:] = u
if n_outputs:
    plant_outputs(t, x, pp, wp, outv)
if n_truth:
    plant_truth(x, pp, wp, tq, tdq)
c = put(row, 0, x, nx)
for a in (ua, qs, dqs, qm, dqm, eff):
    c = put(row, c, a, n)
c = put(row, c, wr, 6)
c = put(row, c, u, n)
c = put(row, c, qd, qd.size)
c = put(row, c, dqd, dqd.size)
c = put(row, c, sig, sig.size)
c = put(row, c, outv, n_outputs)
c = put(row, c, tq, n_truth)
c = put(row, c, tdq, n_truth)
if c < row.size:
    put(row, c, dqe, n)
if beyond != 0:
    law_status[0] = beyond
    {stop}4
if st != 0:
    law_status[0] = st
    {stop}3
for i in range(n):
    if not np.isfinite(u[i]):
        {stop}1
for i in range(n):
    ua[i] = min(max(u[i], -limit[i]), limit[i])
advance(t, x, ua, pp, period, substeps, work_plant, wp, xn)
for i in range(nx):
    if not -state_limit <= xn[i] <= state_limit:
        {stop}2
x[:] = xn
z[:] = zn
'''

#: the observer's lines of the sample (``{OBSERVE}``), where the scenario has one
OBSERVE = '''
if k > 0:
    observer_advance(period, x1_prev, qm, eff[0], po, xh, work_obs)
x1_prev[:] = qm
for i in range(n):
    dqe[i] = xh[n + i]
'''

#: the per-run constants both instantiations derive first
PREAMBLE = '''
    n = limit.size
    nx = x.size
    period = period_ns * 1e-9
    nq = noise_q.max() > 0.0
    ndq = noise_dq.max() > 0.0
    ndq_at = n if nq else 0
    # the safety layer's parts this run has (decided once): soft state limits, a reference
    # from the first posture, command limits (with their count as the last signal)
    state_limited = False
    for i in range(2 * n, 5 * n):
        if np.isfinite(pc[i]):
            state_limited = True
    from_posture = pc[5 * n] > 0.0 or pc[5 * n + 1] != 0.0
    n_lim_sig = int(pc[5 * n + 2])
'''

#: one sample, what the in-process loop calls once per tick (the state x, z, u_applied, the
#: observer's and the buffers kept by the caller); row: the record row; returns the status
SAMPLE = '''
@njit(cache=True, nogil=True)
def sample(k, pp, pl, pr, po, pc, period_ns, substeps, input_kind, draws, d, noise_q,
           noise_dq, q_step, quantised, limit, state_limit, n_outputs, n_truth, x, xn, z, zn,
           ua, uc, q0, xh, x1_prev, dqe, qs, dqs, qm, dqm, eff, wr, qd, dqd, ddqd, u, sig, outv,
           tq, tdq, work_obs, work_plant, work_law, wp, row, law_status):
''' + PREAMBLE + '''
    sig_law = sig[:sig.size - n_lim_sig]
''' + "{BODY}" + '''
    return 0
'''

LOOP = '''
@njit(cache=True, nogil=True)
def run(x0, pp, z0, pl, pr, po, pc, xh0, period_ns, substeps, n_samples, input_kind, n_ref,
        draws, noise_q, noise_dq, q_step, quantised, limit, state_limit, n_signals, n_outputs,
        n_truth, rec, law_status):
    x = x0.copy()
''' + PREAMBLE + '''
    xn = np.empty(nx)
    z = z0.copy()
    zn = np.empty(z0.size)
    ua, uc, q0 = np.zeros(n), np.zeros(n), np.empty(n)
    qs, dqs, qm, dqm = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    eff, wr = np.empty(n), np.empty(6)
    qd, dqd, ddqd = np.empty(n_ref), np.empty(n_ref), np.empty(n_ref)
    u, sig, outv = np.empty(n), np.empty(n_signals), np.empty(n_outputs)
    sig_law = sig[:n_signals - n_lim_sig]
    tq, tdq = np.empty(n_truth), np.empty(n_truth)
    xh, x1_prev, dqe = xh0.copy(), np.empty(n), np.zeros(n)
    work_obs = np.zeros((8, 2 * n))
    work_plant = np.zeros((5, nx))
    work_law = np.zeros(LAW_WORK)
    wp = np.zeros(PLANT_WORK)
    for k in range(n_samples):
        row = rec[k]
        d = k
{BODY}
    return n_samples, 0
'''


def instantiate(observer: bool) -> str:
    """``sample`` and ``run`` of one combination: the same body in both, with or without the
    observer's lines."""
    body = BODY.replace("{OBSERVE}", OBSERVE if observer else "")
    return (SAMPLE.replace("{BODY}", indent(body.replace("{stop}", "return "), "    ")) +
            LOOP.replace("{BODY}", indent(body.replace("{stop}", "return k, "), " " * 8)))


#: R runs of ``run``; instantiated as ``run_batch`` (numba threads) and ``run_serial``
BATCH = '''
@njit(cache=True, {flags})
def {name}(x0, pp, z0, pl, pr, po, pc, xh0, period_ns, substeps, n_samples, input_kind,
        n_ref, draws,
        noise_q, noise_dq, q_step, quantised, limit, state_limit, n_signals, n_outputs, n_truth,
        rec, law_status, done, status):
    for r in {loop}(x0.shape[0]):
        d, s = run(x0[r], pp[r], z0[r], pl[r], pr[r], po[r], pc[r], xh0[r], period_ns, substeps,
                   n_samples, input_kind, n_ref, draws[r], noise_q[r], noise_dq[r], q_step[r],
                   quantised[r], limit[r], state_limit, n_signals, n_outputs, n_truth, rec[r],
                   law_status[r])
        done[r] = d
        status[r] = s
'''

