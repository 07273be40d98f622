"""The closed loop of one scenario as compiled code (a template, instantiated per combination of
plant, law and reference by :func:`robotctl_ros.kernels.codegen.loop_module`).

Per sample k, in the order the nodes react to each other (as ``robotctl_ros.runner``): the
plant's sensors at x_k, sensor faults (noise from the pre-drawn ``draws[k]``: position noise in
the first n columns when ``noise_q`` is set, then velocity noise; then encoder quantisation),
the reference at t_k, the law on the controller's input (measured, or the true joint state with
``truth_input``), the command checked finite, actuator saturation to ±``limit``, RK4 to
x_{k+1}, the state checked inside ±``state_limit``.

Row k of ``rec`` receives, in :data:`COLUMNS` order: x_k, the input applied over the last
period, the true and the measured q and q̇, effort, wrench (6), command u, q_d, q̇_d, signals.
``run`` returns (samples done, status): 0 ok; 1 the command of sample ``done`` is not finite
(its row holds it); 2 the state left the bound integrating from sample ``done`` (rows up to
``done`` are recorded).

``run_batch`` runs R loops in parallel threads (``prange``), one per leading index of every
per-run argument; each is the same ``run`` call, so a batch equals R single runs bit for bit.
``run_serial`` runs them one after the other without the GIL, for callers that bring their own
threads (a Dask worker: numba's default thread pool must not be entered from several threads
at once).
"""
from __future__ import annotations

#: the blocks of a record row, with their widths as a function of (nx, n, signals)
COLUMNS = (("x", "nx"), ("u_applied", "n"), ("q_true", "n"), ("dq_true", "n"),
           ("q", "n"), ("dq", "n"), ("effort", "n"), ("wrench", "6"), ("u", "n"),
           ("qd", "n"), ("dqd", "n"), ("signals", "m"))

LOOP = '''
@njit(cache=True, nogil=True)
def run(x0, pp, z0, pl, pr, period, period_ns, substeps, n_samples, truth_input,
        draws, noise_q, noise_dq, q_step, quantised, limit, state_limit, rec):
    n = limit.size
    nx = x0.size
    m = rec.shape[1] - nx - 9 * n - 6
    x = x0.copy()
    xn = np.empty(nx)
    z = z0.copy()
    zn = np.empty(z0.size)
    ua = np.zeros(n)
    qs, dqs, qm, dqm = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    eff, wr = np.empty(n), np.empty(6)
    qd, dqd, ddqd = np.empty(n), np.empty(n), np.empty(n)
    u, sig = np.empty(n), np.empty(m)
    work_plant = np.zeros((5, nx))
    work_law = np.zeros(LAW_WORK)
    nq = noise_q.max() > 0.0
    ndq = noise_dq.max() > 0.0
    ndq_at = n if nq else 0
    for k in range(n_samples):
        t = (k * period_ns) * 1e-9
        sensors(t, x, ua, pp, qs, dqs, eff, wr)
        for i in range(n):
            v = qs[i]
            if nq:
                v = v + noise_q[i] * draws[k, i]
            if quantised[i] != 0.0:
                v = np.rint(v / q_step[i]) * q_step[i]
            qm[i] = v
            w = dqs[i]
            if ndq:
                w = w + noise_dq[i] * draws[k, ndq_at + i]
            dqm[i] = w
        ref_sample(t, pr, qd, dqd, ddqd)
        if truth_input:
            law_step(t, z, qs, dqs, eff, wr, qd, dqd, ddqd, pl, work_law, zn, u, sig)
        else:
            law_step(t, z, qm, dqm, eff, wr, qd, dqd, ddqd, pl, work_law, zn, u, sig)
        for i in range(nx):
            rec[k, i] = x[i]
        c = nx
        for i in range(n):
            rec[k, c + i] = ua[i]
            rec[k, c + n + i] = qs[i]
            rec[k, c + 2 * n + i] = dqs[i]
            rec[k, c + 3 * n + i] = qm[i]
            rec[k, c + 4 * n + i] = dqm[i]
            rec[k, c + 5 * n + i] = eff[i]
        c += 6 * n
        for i in range(6):
            rec[k, c + i] = wr[i]
        c += 6
        for i in range(n):
            rec[k, c + i] = u[i]
            rec[k, c + n + i] = qd[i]
            rec[k, c + 2 * n + i] = dqd[i]
        c += 3 * n
        for i in range(m):
            rec[k, c + i] = sig[i]
        for i in range(n):
            if not np.isfinite(u[i]):
                return k, 1
        for i in range(n):
            ua[i] = min(max(u[i], -limit[i]), limit[i])
        advance(t, x, ua, pp, period, substeps, work_plant, xn)
        for i in range(nx):
            if not -state_limit <= xn[i] <= state_limit:
                return k, 2
        x[:] = xn
        z[:] = zn
    return n_samples, 0


@njit(cache=True, parallel=True)
def run_batch(x0, pp, z0, pl, pr, period, period_ns, substeps, n_samples, truth_input,
              draws, noise_q, noise_dq, q_step, quantised, limit, state_limit, rec, done,
              status):
    for r in prange(x0.shape[0]):
        d, s = run(x0[r], pp[r], z0[r], pl[r], pr[r], period, period_ns, substeps, n_samples,
                   truth_input, draws[r], noise_q[r], noise_dq[r], q_step[r], quantised[r],
                   limit[r], state_limit, rec[r])
        done[r] = d
        status[r] = s


@njit(cache=True, nogil=True)
def run_serial(x0, pp, z0, pl, pr, period, period_ns, substeps, n_samples, truth_input,
               draws, noise_q, noise_dq, q_step, quantised, limit, state_limit, rec, done,
               status):
    for r in range(x0.shape[0]):
        d, s = run(x0[r], pp[r], z0[r], pl[r], pr[r], period, period_ns, substeps, n_samples,
                   truth_input, draws[r], noise_q[r], noise_dq[r], q_step[r], quantised[r],
                   limit[r], state_limit, rec[r])
        done[r] = d
        status[r] = s
'''
