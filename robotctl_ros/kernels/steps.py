"""The nodes' per-sample steps, each one call per sample: the controller's answer to a state
(:func:`answer`) and the plant's tick (:func:`tick`). Templates (:mod:`robotctl_ros.kernels.bind`)
over the closed loop's :func:`~robotctl_ros.kernels.loop.samples`, taking its controller's and
its plant's steps, so a node computes what the fused loop computes, in the same order; the
messages are read and written in the same call (:mod:`robotctl_ros.kernels.cdr`).

The controller's topic protocol (docs/protocol.md) lives in its int64 array ``proto``
(:data:`PROTOCOL`): each stamp answered once, and a re-send of the last one answered again only
when more command subscribers are matched than at the answer (lockstep discovery races); the
freshness window; the time origin (the laws' t = 0 is the first stamp answered); the period
check; the telemetry decimation.
"""
from __future__ import annotations

from enum import IntEnum

from robotctl_ros.kernels.bind import template
from robotctl_ros.kernels.cdr import (
    SIZE,
    START,
    ReadStatus,
    put_stamp,
    put_values,
    read_joint_state,
    stamp_of,
)
from robotctl_ros.kernels.loop import LoopStatus, Step, samples
from robotctl_ros.kernels.ring import ring_put

#: the controller's protocol state and settings (an int64 array), by index
PROTOCOL = ("last_ns", "matched_at_answer", "origin_ns", "answered", "telemetry_every",
            "period_ns", "mismatches", "gap_ns", "timeout_ns", "need_velocity", "need_effort",
            "stamp_ns", "age_ns", "first", "telemetry")
(LAST_NS, MATCHED_AT_ANSWER, ORIGIN_NS, ANSWERED, TELEMETRY_EVERY, PERIOD_NS, MISMATCHES,
 GAP_NS, TIMEOUT_NS, NEED_VELOCITY, NEED_EFFORT, STAMP_NS, AGE_NS, FIRST,
 TELEMETRY) = range(len(PROTOCOL))

#: the controller's messages in its outbox, by index
COMMAND, REFERENCE, SIGNALS = range(3)
#: the plant's messages in its outbox, by index
JOINT_STATES, WRENCH, TRUTH, OUTPUTS, CLOCK = range(5)

_CONTROL = int(Step.CONTROL)
_SENSE = int(Step.SENSE | Step.TRUTH)
_ACTUATE = int(Step.ACTUATE)


class Answer(IntEnum):
    """What the controller's step did with a state."""

    ANSWERED = 0            # the command (and, due, the telemetry) is in the outbox
    REPUBLISH = 1           # a re-send a new subscriber may have missed: the last command again
    IGNORED = 2             # answered already, or older than the last answered
    MALFORMED = 3           # not a JointState: its fields run past its end
    NEW_NAMES = 4           # a name block the joint index was not made for
    SIZES = 5               # names and positions (or velocities) differ in number
    NON_FINITE = 6          # a position or velocity is not finite
    STALE = 7               # older than the freshness window on the node clock
    FUTURE = 8              # ahead of the node clock by more than one period
    UNMATCHED = 9           # nobody would receive the command: left unanswered
    NO_EFFORT = 10          # the law reads the effort, the message carries none
    NON_FINITE_EFFORT = 11  # an effort is not finite
    BEYOND_LIMITS = 12      # the state is beyond a soft limit (the code in law_status)
    LAW_REFUSED = 13        # the law cannot answer (its code in law_status)
    NON_FINITE_COMMAND = 14  # the law's command is not finite


#: a :class:`~robotctl_ros.kernels.cdr.ReadStatus` of the state as an :class:`Answer`
_READ = (Answer.ANSWERED, Answer.MALFORMED, Answer.NEW_NAMES, Answer.SIZES, Answer.NON_FINITE,
         Answer.NO_EFFORT, Answer.NON_FINITE_EFFORT)


@template(nogil=True)
def hand_off(outbox, layout, ring, channels, due, log_ns):
    """The outbox's messages that are ``due`` (a bool per message) and have a channel
    (``channels``: -1 for none) into the ring (``ring``: (header, area); a capacity 0: no
    ring), logged at ``log_ns``."""
    header, area = ring
    for m in range(channels.size):
        if due[m] and channels[m] >= 0:
            ring_put(header, area, channels[m], log_ns, outbox, layout[m, START],
                     layout[m, SIZE])


@template(nogil=True)
def answer(raw, now_ns, matched, proto, names, index, params, consts, states, law_status,
           box, ring, channels, one, one_bytes, none):
    """The controller's answer to the JointState ``raw`` (uint8) at ``now_ns`` on its clock
    with ``matched`` command subscribers: its :class:`Answer`. In order: the joints read by
    name (``names``: the name block ``index`` maps; sizes and finiteness), the stamp against
    the last answered (re-sends), the freshness window (no older than the timeout, no more
    than one period ahead), a subscriber to answer, the effort
    where the law reads it, then the controller's step of the loop at t = stamp - origin
    (:data:`~robotctl_ros.kernels.loop.Step` CONTROL: the reference, the safety layer, the
    law), and, answered, the command and the due telemetry written to the outbox (``box``:
    its bytes, float64 and int32 views, layout) and handed to the recorder's ring (where
    ``channels`` has one; :func:`hand_off`, logged at ``now_ns``). ``none``: an empty (1, 0)
    array for the loop's unused arguments."""
    buffer, f64, i32, layout = box
    (x, x_next, z, z_next, x_hat, q_true, dq_true, q_meas, dq_meas, effort, u, u_applied,
     u_last, q_first, dq_est, x1_prev, wrench, qd, dqd, ddqd, signals, law_signals, outputs,
     truth_q, truth_dq, obs_work, rk4_work, law_work, plant_work, saturated) = states
    read = read_joint_state(raw, names, index, proto[NEED_VELOCITY] != 0,
                            proto[NEED_EFFORT] != 0, q_meas, dq_meas, effort, one, one_bytes)
    if read != ReadStatus.OK and read < ReadStatus.NO_EFFORT:
        return _READ[read.value]
    stamp = stamp_of(raw)
    proto[STAMP_NS] = stamp
    last = proto[LAST_NS]
    if stamp <= last:
        if stamp == last and matched > proto[MATCHED_AT_ANSWER]:
            proto[MATCHED_AT_ANSWER] = matched
            return Answer.REPUBLISH
        return Answer.IGNORED
    age = now_ns - stamp
    proto[AGE_NS] = age
    if age > proto[TIMEOUT_NS]:
        return Answer.STALE
    if -age > proto[PERIOD_NS]:
        return Answer.FUTURE
    if matched == 0:
        return Answer.UNMATCHED
    if read != ReadStatus.OK:
        return _READ[read.value]
    origin = proto[ORIGIN_NS] if proto[ORIGIN_NS] >= 0 else stamp
    status = samples(stamp - origin, 1, _CONTROL, params, consts, states, none, 0, none,
                     law_status)[1]
    if status == LoopStatus.BEYOND_LIMITS:
        return Answer.BEYOND_LIMITS
    if status == LoopStatus.LAW_REFUSED:
        return Answer.LAW_REFUSED
    if status != LoopStatus.OK:
        return Answer.NON_FINITE_COMMAND
    proto[GAP_NS] = 0
    if last >= 0:
        gap = stamp - last
        if 2 * abs(gap - proto[PERIOD_NS]) > proto[PERIOD_NS]:
            proto[GAP_NS] = gap
            proto[MISMATCHES] += 1
    proto[FIRST] = proto[ORIGIN_NS] < 0
    proto[ORIGIN_NS] = origin
    proto[LAST_NS] = stamp
    proto[MATCHED_AT_ANSWER] = matched
    put_values(f64, layout, COMMAND, 0, 0, u, u.size)
    due = proto[ANSWERED] % proto[TELEMETRY_EVERY] == 0
    proto[ANSWERED] += 1
    proto[TELEMETRY] = due
    if due:
        put_stamp(i32, layout, REFERENCE, stamp)
        put_values(f64, layout, REFERENCE, 0, 0, qd, qd.size)
        put_values(f64, layout, REFERENCE, 1, 0, dqd, dqd.size)
        put_stamp(i32, layout, SIGNALS, stamp)
        put_values(f64, layout, SIGNALS, 0, 0, signals, signals.size)
    hand_off(buffer, layout, ring, channels, (True, due, due), now_ns)
    return Answer.ANSWERED


@template(nogil=True)
def tick(k, stamp_ns, advance_first, u_hold, params, consts, states, draws, draw_from,
         law_status, box, ring, channels, velocity, due, log_ns, none):
    """The plant's sample k: first (``advance_first``) the period that ends at it with the
    command ``u_hold`` (:data:`~robotctl_ros.kernels.loop.Step` ACTUATE: saturated, RK4, the
    state bound), then its sensors and ground truth (SENSE, TRUTH), written to the outbox
    stamped ``stamp_ns``: joint_states (q̇ where ``velocity``), and where ``due`` says so (a
    bool per message of :data:`JOINT_STATES`... :data:`CLOCK`) the wrench, the ground truth
    (joints then further coordinates; effort: the input applied), the outputs and /clock (the
    simulated time k·T), then handed to the recorder's ring where ``channels`` has one
    (:func:`hand_off`, logged at ``log_ns``). Its :class:`~robotctl_ros.kernels.loop.LoopStatus`
    (DIVERGED: x is the state before the period)."""
    buffer, f64, i32, layout = box
    (x, x_next, z, z_next, x_hat, q_true, dq_true, q_meas, dq_meas, effort, u, u_applied,
     u_last, q_first, dq_est, x1_prev, wrench, qd, dqd, ddqd, signals, law_signals, outputs,
     truth_q, truth_dq, obs_work, rk4_work, law_work, plant_work, saturated) = states
    period_ns, n = consts[0], u.size
    if advance_first:
        for i in range(n):
            u[i] = u_hold[i]
        status = samples(k - 1, 1, _ACTUATE, params, consts, states, none, 0, none,
                         law_status)[1]
        if status != LoopStatus.OK:
            return status
    samples(k, 1, _SENSE, params, consts, states, draws, draw_from, none, law_status)
    put_stamp(i32, layout, JOINT_STATES, stamp_ns)
    put_values(f64, layout, JOINT_STATES, 0, 0, q_meas, n)
    if velocity:
        put_values(f64, layout, JOINT_STATES, 1, 0, dq_meas, n)
    put_values(f64, layout, JOINT_STATES, 2, 0, effort, n)
    if due[WRENCH]:
        put_stamp(i32, layout, WRENCH, stamp_ns)
        put_values(f64, layout, WRENCH, 0, 0, wrench, 6)
    if due[TRUTH]:
        put_stamp(i32, layout, TRUTH, stamp_ns)
        put_values(f64, layout, TRUTH, 0, 0, q_true, n)
        put_values(f64, layout, TRUTH, 0, n, truth_q, truth_q.size)
        put_values(f64, layout, TRUTH, 1, 0, dq_true, n)
        put_values(f64, layout, TRUTH, 1, n, truth_dq, truth_dq.size)
        put_values(f64, layout, TRUTH, 2, 0, u_applied, n)
    if due[OUTPUTS]:
        put_stamp(i32, layout, OUTPUTS, stamp_ns)
        put_values(f64, layout, OUTPUTS, 0, 0, outputs, outputs.size)
    if due[CLOCK]:
        put_stamp(i32, layout, CLOCK, k * period_ns)
    hand_off(buffer, layout, ring, channels, due, log_ns)
    return LoopStatus.OK


#: the templates of each node's step, bound with :data:`robotctl_ros.kernels.loop.TEMPLATES`
CONTROLLER_TEMPLATES = (hand_off, answer)
PLANT_TEMPLATES = (hand_off, tick)
