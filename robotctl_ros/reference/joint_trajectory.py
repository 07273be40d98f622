"""``trajectory_msgs/JointTrajectory`` as the ``trajectory`` reference takes it: decoded from its
CDR bytes (what the controller's raw subscription receives, what a bag holds) or read from a
YAML or CSV file, bounded, and checked against the controller's joints and soft limits with the
joint trajectory controller's rules (docs/trajectories.md). Pure: no rclpy.

A refusal is a :class:`TrajectoryRefused` whose one line names the message's field
(``points[3].time_from_start``, ``joint_names[1]``, ...).
"""
from __future__ import annotations

import csv
import io
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import yaml

from robotctl_ros.bag.writer import TYPESTORE
from robotctl_ros.errors import UsageError

MSGTYPE = "trajectory_msgs/msg/JointTrajectory"
#: a message or file larger than this is refused before it is decoded
MAX_BYTES = 8 * 2**20
#: points of one trajectory
MAX_POINTS = 10_000
_T = TYPESTORE.types


class TrajectoryRefused(UsageError, ValueError):
    """A trajectory the controller does not take: ``field`` of the message and why."""

    def __init__(self, field: str, problem: str):
        self.field, self.problem = field, problem
        super().__init__(f"{field}: {problem}")


@dataclass(frozen=True)
class TrajectoryMessage:
    """One JointTrajectory: m points over the j joints it names.

    ``velocities`` / ``accelerations`` are (m, j) with a row of NaN where a point carries none
    (``has_velocity`` / ``has_acceleration`` say which); ``effort`` of a point is not used (the
    law computes the torque)."""

    stamp_ns: int                       # header.stamp [ns]; 0: start on arrival
    joint_names: tuple[str, ...]
    time_from_start: np.ndarray         # (m,) [s]
    positions: np.ndarray               # (m, j) [rad, m]
    velocities: np.ndarray              # (m, j) [rad/s, m/s]
    accelerations: np.ndarray           # (m, j) [rad/s², m/s²]
    frame_id: str = ""

    @property
    def has_velocity(self) -> np.ndarray:
        return ~np.isnan(self.velocities[:, 0]) if self.joint_names else np.zeros(0, bool)

    @property
    def has_acceleration(self) -> np.ndarray:
        return ~np.isnan(self.accelerations[:, 0]) if self.joint_names else np.zeros(0, bool)

    def restamped(self, stamp_ns: int, kept: np.ndarray, shift_s: float) -> TrajectoryMessage:
        """The points ``kept`` (a bool mask), their times less ``shift_s``, stamped
        ``stamp_ns``: what the controller records of a trajectory it took."""
        return replace(self, stamp_ns=stamp_ns, time_from_start=self.time_from_start[kept]
                       - shift_s, positions=self.positions[kept],
                       velocities=self.velocities[kept], accelerations=self.accelerations[kept])

    def to_cdr(self) -> bytes:
        """The message, CDR-serialized (as rclpy publishes it)."""
        sec, nsec = divmod(self.stamp_ns, 1_000_000_000)
        header = _T["std_msgs/msg/Header"](
            stamp=_T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec),
            frame_id=self.frame_id)
        points = []
        for i, t in enumerate(self.time_from_start):
            s, ns = divmod(round(float(t) * 1e9), 1_000_000_000)
            v, a = self.velocities[i], self.accelerations[i]
            points.append(_T["trajectory_msgs/msg/JointTrajectoryPoint"](
                positions=np.array(self.positions[i], float),
                velocities=v if not np.isnan(v).any() else np.zeros(0),
                accelerations=a if not np.isnan(a).any() else np.zeros(0),
                effort=np.zeros(0),
                time_from_start=_T["builtin_interfaces/msg/Duration"](sec=s, nanosec=ns)))
        msg = _T[MSGTYPE](header=header, joint_names=list(self.joint_names), points=points)
        return bytes(TYPESTORE.serialize_cdr(msg, MSGTYPE))


def from_cdr(raw: bytes) -> TrajectoryMessage:
    """The message of ``raw`` (bounded, decoded, the points' fields checked)."""
    if len(raw) > MAX_BYTES:
        raise TrajectoryRefused("message", f"{len(raw)} bytes, more than {MAX_BYTES}")
    try:
        msg = TYPESTORE.deserialize_cdr(bytes(raw), MSGTYPE)
    except Exception as err:        # noqa: BLE001 - (whatever the bytes are not)
        raise TrajectoryRefused("message", f"not a {MSGTYPE} ({type(err).__name__}: {err})") \
            from None
    stamp = msg.header.stamp
    if stamp.sec < 0:
        raise TrajectoryRefused("header.stamp", f"{stamp.sec} s is negative")
    if len(msg.points) > MAX_POINTS:
        raise TrajectoryRefused("points", f"{len(msg.points)} points, more than {MAX_POINTS}")
    times = [p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in msg.points]
    return make_message(stamp.sec * 1_000_000_000 + stamp.nanosec, list(msg.joint_names),
                        times, [p.positions for p in msg.points],
                        [p.velocities for p in msg.points],
                        [p.accelerations for p in msg.points], msg.header.frame_id)


def _rows(values, m: int, j: int, name: str, required: bool) -> np.ndarray:
    """(m, j) of a field given per point (a row of NaN where a point has none)."""
    out = np.full((m, j), np.nan)
    for i, row in enumerate(values):
        row = np.asarray(row, float).ravel()
        if row.size == 0 and not required:
            continue
        if row.size != j:
            raise TrajectoryRefused(f"points[{i}].{name}", f"{row.size} values for {j} joints"
                                    + ("" if required else " (give one per joint, or none)"))
        bad = np.flatnonzero(~np.isfinite(row))
        if bad.size:
            raise TrajectoryRefused(f"points[{i}].{name}[{bad[0]}]",
                                    f"{row[bad[0]]} is not finite")
        out[i] = row
    return out


def make_message(stamp_ns: int, names: list[str], times, positions, velocities,
                 accelerations, frame_id: str = "") -> TrajectoryMessage:
    """The message of these fields (per point: its time [s] from the start, its positions,
    velocities and accelerations, each [] where it has none), checked field by field."""
    m, j = len(times), len(names)
    if not j:
        raise TrajectoryRefused("joint_names", "empty: name the joints the points move")
    t = np.array(times, float)
    for i in range(m):
        if not (np.isfinite(t[i]) and t[i] >= 0.0):
            raise TrajectoryRefused(f"points[{i}].time_from_start", f"{t[i]} s: must be "
                                    f"finite and >= 0")
        if i and t[i] <= t[i - 1]:
            raise TrajectoryRefused(f"points[{i}].time_from_start", f"{t[i]:.9g} s is not "
                                    f"after points[{i - 1}]'s {t[i - 1]:.9g} s")
    v = _rows(velocities, m, j, "velocities", False)
    a = _rows(accelerations, m, j, "accelerations", False)
    for i in range(m):
        if np.isnan(v[i, 0]) and not np.isnan(a[i, 0]):
            raise TrajectoryRefused(f"points[{i}].accelerations", "given without velocities "
                                    "(a quintic segment needs both)")
    return TrajectoryMessage(stamp_ns, tuple(names), t, _rows(positions, m, j, "positions", True),
                             v, a, frame_id)


def check(msg: TrajectoryMessage, joint_names: tuple[str, ...], lower: np.ndarray,
          upper: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """The index of each of the message's joints in ``joint_names`` (the controller's), once
    the message is checked: its joints known and named once, its positions within the soft
    limits [lower, upper] and its velocities within ±velocity [rad/s, m/s] (per controller
    joint, ±inf where none), the last point at rest (it is held)."""
    index = []
    for i, name in enumerate(msg.joint_names):
        if name not in joint_names:
            raise TrajectoryRefused(f"joint_names[{i}]", f"'{name}' is not one of the "
                                    f"controller's joints {list(joint_names)}")
        if name in msg.joint_names[:i]:
            raise TrajectoryRefused(f"joint_names[{i}]", f"'{name}' is named twice")
        index.append(joint_names.index(name))
    index = np.array(index, np.int64)
    lo, hi, vmax = lower[index], upper[index], velocity[index]
    for i in range(msg.positions.shape[0]):
        for c, name in enumerate(msg.joint_names):
            q, v = msg.positions[i, c], msg.velocities[i, c]
            if not lo[c] <= q <= hi[c]:
                raise TrajectoryRefused(f"points[{i}].positions[{c}]", f"{q:.6g} ({name}) is "
                                        f"outside the soft limits [{lo[c]:.6g}, {hi[c]:.6g}]")
            if abs(v) > vmax[c]:        # (NaN: none given)
                raise TrajectoryRefused(f"points[{i}].velocities[{c}]", f"{v:.6g} ({name}) is "
                                        f"beyond the velocity limit ±{vmax[c]:.6g}")
    last = msg.positions.shape[0] - 1
    if last >= 0 and msg.has_velocity[last] and np.any(msg.velocities[last] != 0.0):
        raise TrajectoryRefused(f"points[{last}].velocities", f"{msg.velocities[last].tolist()}"
                                f": the last point is held, its velocities must be 0")
    return index


# -- files ------------------------------------------------------------------------------------

def load(path: str | Path) -> TrajectoryMessage:
    """A trajectory from a YAML file (the message's fields: ``joint_names``, ``points`` with
    ``time_from_start`` [s], ``positions``, optional ``velocities`` and ``accelerations``;
    optional ``stamp_s``) or a CSV file (a header ``time_from_start,<joint>,...`` with optional
    ``<joint>/velocity`` and ``<joint>/acceleration`` columns, a row per point). A problem is a
    :class:`TrajectoryRefused` naming the file and the field."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_BYTES:
            raise TrajectoryRefused(str(path), f"{size} bytes, more than {MAX_BYTES}")
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise TrajectoryRefused(str(path), f"cannot read it ({err.strerror or err})") from None
    try:
        return _from_csv(text) if path.suffix.lower() == ".csv" else _from_yaml(text)
    except TrajectoryRefused as err:
        raise TrajectoryRefused(f"{path}: {err.field}", err.problem) from None


def _from_yaml(text: str) -> TrajectoryMessage:
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise TrajectoryRefused("yaml", str(err).replace("\n", " ")) from None
    if not isinstance(doc, dict):
        raise TrajectoryRefused("file", "expected a mapping with joint_names and points")
    unknown = sorted(set(doc) - {"joint_names", "points", "stamp_s", "frame_id"})
    if unknown:
        raise TrajectoryRefused(unknown[0], "unknown (expected joint_names, points, stamp_s, "
                                "frame_id)")
    points = doc.get("points")
    if not isinstance(points, list):
        raise TrajectoryRefused("points", "expected a list of points")
    if len(points) > MAX_POINTS:
        raise TrajectoryRefused("points", f"{len(points)} points, more than {MAX_POINTS}")
    fields = ("time_from_start", "positions", "velocities", "accelerations")
    for i, p in enumerate(points):
        if not isinstance(p, dict) or "positions" not in p or "time_from_start" not in p:
            raise TrajectoryRefused(f"points[{i}]", "expected time_from_start and positions")
        if extra := sorted(set(p) - set(fields)):
            raise TrajectoryRefused(f"points[{i}].{extra[0]}", f"unknown (expected {fields})")
    stamp = doc.get("stamp_s", 0.0)
    if isinstance(stamp, bool) or not isinstance(stamp, (int, float)) or not 0 <= stamp < 1e9:
        raise TrajectoryRefused("stamp_s", f"{stamp!r}: a time >= 0 s")
    names = doc.get("joint_names")
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise TrajectoryRefused("joint_names", "expected a list of joint names")
    try:
        return make_message(round(stamp * 1e9), names,
                            [float(p["time_from_start"]) for p in points],
                            [p["positions"] for p in points],
                            [p.get("velocities", []) for p in points],
                            [p.get("accelerations", []) for p in points],
                            str(doc.get("frame_id", "")))
    except (TypeError, ValueError) as err:
        if isinstance(err, TrajectoryRefused):
            raise
        raise TrajectoryRefused("points", f"values that are not numbers ({err})") from None


def _from_csv(text: str) -> TrajectoryMessage:
    rows = list(csv.reader(io.StringIO(text)))
    if not rows or not rows[0] or rows[0][0].strip() != "time_from_start":
        raise TrajectoryRefused("header", "the first row must be time_from_start,<joint>,...")
    header = [h.strip() for h in rows[0]]
    names = [h for h in header[1:] if "/" not in h]
    cols = {h: c for c, h in enumerate(header)}
    for h in header[1:]:
        joint, _, kind = h.partition("/")
        if kind and (kind not in ("velocity", "acceleration") or joint not in names):
            raise TrajectoryRefused(f"header '{h}'", "expected <joint>, <joint>/velocity or "
                                    "<joint>/acceleration of a joint with a position column")
    body = [r for r in rows[1:] if any(c.strip() for c in r)]
    if len(body) > MAX_POINTS:
        raise TrajectoryRefused("rows", f"{len(body)} points, more than {MAX_POINTS}")

    def column(r: int, key: str) -> float:
        try:
            return float(body[r][cols[key]])
        except (IndexError, ValueError):
            raise TrajectoryRefused(f"row {r + 2}, column '{key}'", "not a number") from None

    def block(suffix: str):
        keys = [f"{n}{suffix}" for n in names]
        given = [k in cols for k in keys]
        if not any(given):
            return [[] for _ in body]
        if not all(given):
            raise TrajectoryRefused(f"header: {keys[given.index(False)]}", f"missing: give "
                                    f"a {suffix[1:]} column for every joint, or none")
        return [[column(r, k) for k in keys] for r in range(len(body))]
    return make_message(0, names, [column(r, "time_from_start") for r in range(len(body))],
                        block(""), block("/velocity"), block("/acceleration"))
