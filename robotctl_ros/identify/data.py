"""A recorded run as identification data: the joints' positions and efforts from a bag's
``joint_states`` (or, where the driver publishes no effort, the commands), split where samples
are missing, low-passed both alike without phase lag (scipy's zero-phase Butterworth,
``sosfiltfilt``: Gautier's parallel filtering), q̇ and q̈ by central differences of the filtered
positions, the filter's edges left out.

An effort on ``joint_states`` is what was applied over the period that ended at its stamp
(docs/protocol.md), a command what is applied over the next: the torque at a sample instant is
the mean of the two periods that meet there, the pairing that makes the central difference q̈
consistent with it."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.signal

from robotctl_ros.bag.reader import read_topics, record_from_bag
from robotctl_ros.errors import UsageError


class DataError(UsageError, ValueError):
    """The record cannot give what identification needs (said with what to do)."""


@dataclass(frozen=True)
class Samples:
    """Identification rows: t [s], q, q̇, q̈, τ (N, n) in the chain's joint order."""

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau: np.ndarray
    source: str            # where τ came from: "joint_states effort" or the commands topic


@dataclass(frozen=True)
class Record:
    """The raw record: stamps [s], measured positions and the torque at each stamp."""

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    source: str


def read_record(bag: str | Path, joint_names: tuple[str, ...]) -> Record:
    """The chain's joints from ``bag`` (each stamp once, in time order)."""
    msgs = read_topics(bag, only=("/joint_states",)).get("/joint_states", [])
    if not msgs:
        raise DataError(f"{bag}: no /joint_states: record the arm's joint_states")
    names = list(msgs[0].name)
    missing = [j for j in joint_names if j not in names]
    if missing:
        raise DataError(f"{bag}: joint_states has no {missing} (it has {names}): give the "
                        f"URDF of the arm recorded, or --root/--tip of its chain")
    idx = [names.index(j) for j in joint_names]
    stamps = np.array([m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
                       for m in msgs])
    keep = np.sort(np.unique(stamps, return_index=True)[1])
    msgs, stamps = [msgs[i] for i in keep], stamps[keep]
    order = np.argsort(stamps, kind="stable")
    msgs, stamps = [msgs[i] for i in order], stamps[order]
    q = np.array([np.asarray(m.position)[idx] for m in msgs])
    if all(len(m.effort) == len(names) for m in msgs):
        e = np.array([np.asarray(m.effort)[idx] for m in msgs])
        tau = np.vstack([0.5 * (e[:-1] + e[1:]), e[-1:]])     # (the last one unpaired)
        return Record(stamps[:-1] * 1e-9, q[:-1], tau[:-1], "joint_states effort")
    return _from_commands(bag, joint_names, stamps, q)


def _from_commands(bag, joint_names, stamps, q) -> Record:
    """τ from the commands where joint_states carry no effort."""
    if not read_topics(bag, only=("/commands/effort",)).get("/commands/effort"):
        raise DataError(f"{bag}: joint_states carry no effort and there are no joint "
                        f"commands to take instead: record a driver that publishes effort")
    rec = record_from_bag(bag)
    if not len(rec.u) or rec.command_names != tuple(rec.joint_names):
        raise DataError(f"{bag}: joint_states carry no effort and there are no joint "
                        f"commands to take instead: record a driver that publishes effort")
    idx = [list(rec.command_names).index(j) for j in joint_names]
    u = rec.u[:, idx]
    tau = 0.5 * (u[:-1] + u[1:])
    t = rec.t[1:]
    origin = stamps[0] * 1e-9 - rec.t[0]
    at = np.searchsorted(stamps * 1e-9 - origin, t - 1e-12)
    ok = (at < len(stamps)) & np.isclose(stamps[np.minimum(at, len(stamps) - 1)] * 1e-9
                                         - origin, t, atol=1e-9)
    return Record(t[ok], q[at[ok]], tau[ok], "commands/effort (joint_states carry no effort)")


def prepare(record: Record, cutoff_hz: float, regressor_rows,
            trim_s: float | None = None) -> tuple[Samples, np.ndarray]:
    """Rows of ``record`` and their regressor: per stretch without missing samples, q low-passed
    at ``cutoff_hz`` (4th-order Butterworth, forwards and backwards), q̇ and q̈ by central
    differences, ``regressor_rows(q, q̇, q̈)`` (N, n, p); then that regressor's columns and τ
    filtered alike (parallel filtering: τ = Y θ holds for the filtered pair, the Coulomb steps
    included); ``trim_s`` (default: 3 / cutoff, at least 0.1 s) left out at each end."""
    t = record.t
    if t.size < 3:
        raise DataError(f"{t.size} samples: nothing to identify from")
    dt = float(np.median(np.diff(t)))
    if not 0 < cutoff_hz < 0.5 / dt:
        raise DataError(f"--cutoff-hz {cutoff_hz:g}: not between 0 and the Nyquist frequency "
                        f"{0.5 / dt:g} Hz of the record")
    trim = max(0.1, 3.0 / cutoff_hz) if trim_s is None else trim_s
    sos = scipy.signal.butter(4, cutoff_hz, fs=1.0 / dt, output="sos")
    edge = int(np.ceil(trim / dt))
    breaks = np.flatnonzero(np.abs(np.diff(t) - dt) > 0.25 * dt) + 1
    parts = []
    for lo, hi in zip(np.r_[0, breaks], np.r_[breaks, t.size], strict=True):
        if hi - lo > 2 * edge + 2 and hi - lo > 3 * sos.shape[0] * 6:
            parts.append(_stretch(t[lo:hi], record.q[lo:hi], record.tau[lo:hi], dt, sos,
                                  edge, regressor_rows))
    if not parts:
        raise DataError(f"{t[-1] - t[0]:.3f} s of record in stretches too short for the "
                        f"filter's edges ({trim:g} s each): record longer runs")
    *fields, Y = (np.concatenate(x) for x in zip(*parts, strict=True))
    return Samples(*fields, record.source), Y


def _stretch(t, q, tau, dt, sos, edge, regressor_rows):
    """One stretch's (t, q, q̇, q̈, τ, Y), filtered and trimmed."""
    q = scipy.signal.sosfiltfilt(sos, q, axis=0)
    dq = (q[2:] - q[:-2]) / (2 * dt)
    ddq = (q[2:] - 2 * q[1:-1] + q[:-2]) / dt**2
    q = q[1:-1]
    Y = scipy.signal.sosfiltfilt(sos, regressor_rows(q, dq, ddq), axis=0)
    tau = scipy.signal.sosfiltfilt(sos, tau[1:-1], axis=0)
    s = slice(edge, -edge)
    return t[1:-1][s], q[s], dq[s], ddq[s], tau[s], Y[s]
