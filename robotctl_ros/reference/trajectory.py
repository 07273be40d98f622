"""``trajectory``: the joint trajectories a planner sends (``trajectory_msgs/JointTrajectory`` on
``<controller>/joint_trajectory``), followed with the joint trajectory controller's semantics
(docs/trajectories.md); the arm holds its posture before the first one.

q_d is a :class:`Spline` (piecewise quintic, the kernel ``via_points_sample`` samples it): a
trajectory taken at time t_c = max(its start, the next sample) keeps the current spline up to
t_c and appends, from the current q_d, q̇_d, q̈_d at t_c, a segment to each of its points:
quintic between points that carry velocities and accelerations, cubic between points with
velocities, linear otherwise; joints the message does not name hold their q_d at t_c; the last
point is held. The spline is packed as offsets from the posture measured at the first sample
(``relative``, like ``hold``), so before any trajectory it holds that posture.

``send_at_s`` / ``send_files`` list trajectories a run sends itself, each taken at its sample as
if received then: a run with a trajectory mid-way is reproducible (lockstep == offline).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robotctl_ros.kernels.references import VIA_POINTS, via_points_sample
from robotctl_ros.paramfile import resolve_path
from robotctl_ros.params import ParameterError, spec
from robotctl_ros.reference.base import Reference
from robotctl_ros.reference.joint_trajectory import (
    TrajectoryMessage,
    TrajectoryRefused,
    load,
)
from robotctl_ros.reference.via_points import quintic

#: segments the spline may hold (what is still to come plus the new trajectory's points)
MAX_SEGMENTS = 20_000


@dataclass(frozen=True)
class TrajectoryParams:
    send_at_s: tuple[float, ...] = spec((), "times the run sends itself the trajectories of "
                                        "send_files (one per file; each a sample time)",
                                        unit="s", low=0.0, high=1e9)
    send_files: tuple[str, ...] = spec((), "trajectory files (YAML or CSV, docs/"
                                       "trajectories.md; package://robotctl_ros/... or a path)"
                                       " sent at send_at_s")


def cubic(p0, v0, p1, v1, T):
    """c_0..c_5 of the cubic from (p0, v0) at τ = 0 to (p1, v1) at τ = T."""
    h = p1 - p0
    return (p0, v0, (3 * h - (2 * v0 + v1) * T) / (T * T), (-2 * h + (v0 + v1) * T) / T**3,
            0.0 * p0, 0.0 * p0)


def linear(p0, p1, T):
    """c_0..c_5 of the line from p0 at τ = 0 to p1 at τ = T."""
    z = 0.0 * p0
    return (p0, (p1 - p0) / T, z, z, z, z)


class Spline:
    """q_d(t) [rad, m] of n joints: knots t_0 < .. < t_k [s] and per segment s and joint i the
    quintic's c_0..c_5 in τ = t - t_s (``coef``, (k, n, 6)); held outside [t_0, t_k]."""

    def __init__(self, knots: np.ndarray, coef: np.ndarray):
        self.knots, self.coef = knots, coef

    @classmethod
    def hold(cls, q: np.ndarray, t: float = 0.0) -> Spline:
        coef = np.zeros((1, q.size, 6))
        coef[0, :, 0] = q
        return cls(np.array([t, t + 1.0]), coef)

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q_d, q̇_d, q̈_d at t (the kernel's arithmetic)."""
        knots, k = self.knots, self.knots.size - 1
        s = max(0, min(int(np.searchsorted(knots, t, side="right")) - 1, k - 1))
        tau = min(max(t - knots[s], 0.0), knots[s + 1] - knots[s])
        c0, c1, c2, c3, c4, c5 = self.coef[s].T
        q = c0 + tau * (c1 + tau * (c2 + tau * (c3 + tau * (c4 + tau * c5))))
        if not knots[0] <= t <= knots[k]:
            return q, np.zeros_like(q), np.zeros_like(q)
        dq = c1 + tau * (2 * c2 + tau * (3 * c3 + tau * (4 * c4 + tau * 5 * c5)))
        ddq = 2 * c2 + tau * (6 * c3 + tau * (12 * c4 + tau * 20 * c5))
        return q, dq, ddq

    def until(self, t_c: float, t_now: float) -> Spline:
        """The segments that still matter at t_now, up to t_c (the last held to t_c)."""
        knots, coef = self.knots, self.coef
        if knots[-1] < t_c:                   # (ended before t_c: its last point held)
            end = Spline.hold(self.at(knots[-1])[0], knots[-1])
            knots, coef = np.append(knots, t_c), np.concatenate([coef, end.coef])
        keep = np.flatnonzero((knots[:-1] < t_c) & (np.minimum(knots[1:], t_c) > t_now))
        return Spline(np.append(knots[keep], t_c), coef[keep])

    def then(self, later: Spline) -> Spline:
        """This spline up to its last knot, ``later`` (starting there) after it."""
        return Spline(np.concatenate([self.knots[:-1], later.knots]),
                      np.concatenate([self.coef, later.coef]))

    def pack(self, posture: np.ndarray) -> np.ndarray:
        """The kernel's packed p: the offsets from ``posture`` (VIA_POINTS)."""
        coef = self.coef.copy()
        coef[:, :, 0] -= posture
        return VIA_POINTS.pack(times=self.knots, coefficients=coef.ravel())


def _segments(t, q, v, a) -> np.ndarray:
    """Per segment between the points (t_j; q_j, v_j, a_j per joint; v, a NaN where a point
    carries none) the coefficients by what both ends carry."""
    out = np.empty((t.size - 1, q.shape[1], 6))
    for s in range(t.size - 1):
        T, b = t[s + 1] - t[s], s + 1
        if not (np.isnan(a[s, 0]) or np.isnan(a[b, 0])):
            c = quintic(q[s], v[s], a[s], q[b], v[b], a[b], T)
        elif not (np.isnan(v[s, 0]) or np.isnan(v[b, 0])):
            c = cubic(q[s], v[s], q[b], v[b], T)
        else:
            c = linear(q[s], q[b], T)
        out[s] = np.stack(np.broadcast_arrays(*c), axis=-1)
    return out


def follow(current: Spline, msg: TrajectoryMessage, index: np.ndarray, t_start: float,
           t_now: float) -> tuple[Spline, np.ndarray, float]:
    """``msg`` (its joints at ``index`` of the spline's) starting at t_start [s], taken at
    t_now (the next sample): (the spline from then on, the points kept, t_c). Points before
    t_c = max(t_start, t_now) are dropped; a message whose every point is gone is refused;
    one without points holds q_d(t_c)."""
    t_c = max(t_start, t_now)
    times = t_start + msg.time_from_start
    kept = times >= t_c
    if msg.positions.shape[0] and not kept.any():
        raise TrajectoryRefused("points", f"every point is in the past: the last at t = "
                                f"{times[-1]:.6f} s, the controller is at t = {t_now:.6f} s "
                                f"(header.stamp 0 starts on arrival)")
    q0, v0, a0 = current.at(t_c)
    m, n = int(kept.sum()), q0.size
    first = 0 if m and times[kept][0] == t_c else 1     # (a point before the first: now)
    t = np.empty(m + first)
    q, v, a = (np.tile(x, (m + first, 1)) for x in (q0, np.zeros(n), np.zeros(n)))
    t[first:] = times[kept]
    q[first:, index] = msg.positions[kept]
    for full, given in ((v, msg.velocities[kept]), (a, msg.accelerations[kept])):
        full[first:, index] = given
        full[first:][np.isnan(given[:, 0])] = np.nan
    if first:
        t[0], v[0], a[0] = t_c, v0, a0
    after = (Spline(t, _segments(t, q, v, a)) if t.size > 1 else
             Spline.hold(q[-1], t_c))
    spline = current.until(t_c, t_now).then(after)
    if spline.coef.shape[0] > MAX_SEGMENTS:
        raise TrajectoryRefused("points", f"{spline.coef.shape[0]} segments to follow, more "
                                f"than {MAX_SEGMENTS}")
    return spline, kept, t_c


class Trajectory(Reference):
    kind = "trajectory"
    Params = TrajectoryParams
    sample_kernel = staticmethod(via_points_sample)
    param_layout = VIA_POINTS
    relative = True
    #: the controller takes trajectories from its topic (a TrajectoryFollower)
    follows_messages = True

    def __init__(self, params: TrajectoryParams, n: int, section: str = "reference",
                 model=None):
        super().__init__(params, n, section, model)
        if len(params.send_at_s) != len(params.send_files):
            raise ParameterError(f"{section}.send_files", f"{len(params.send_files)} files for "
                                 f"{len(params.send_at_s)} times in send_at_s: one each")
        #: the listed trajectories: (send time [s], message, the key that names it)
        self.listed: list[tuple[float, TrajectoryMessage, str]] = []
        for i, (t, name) in enumerate(zip(params.send_at_s, params.send_files, strict=True)):
            key = f"{section}.send_files[{i}]"
            try:
                msg = load(resolve_path(name, key))
            except TrajectoryRefused as err:
                raise ParameterError(key, str(err)) from None
            self.listed.append((t, msg, key))
        self._packed = Spline.hold(np.zeros(n)).pack(np.zeros(n))
