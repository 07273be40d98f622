"""RunRecord: the aligned arrays of one closed-loop run, however it was produced."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class RunRecord:
    """Per-sample arrays of a run; row k belongs to sample time t[k].

    joint_names: the coordinates the reference tracks (the controller's joints, or task
    coordinates such as ``x``, ``phi_z`` for a task-space law); command_names: the entries of u.
    q, dq: the true state of those coordinates (the simulator's ground truth; a bag
    without one falls back to joint_states) (N, n); u: command answering sample k (N, n);
    qd, dqd: reference used at sample k (N, n); signals: law internals (N, len(signal_labels));
    outputs: the plant's extra outputs (N, len(output_labels)); dq_est: the observer's rate
    estimate of the controller's joints (N, n), None without an observer.
    """

    joint_names: tuple[str, ...]
    period_s: float
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    u: np.ndarray
    qd: np.ndarray
    dqd: np.ndarray
    signal_labels: tuple[str, ...]
    signals: np.ndarray
    output_labels: tuple[str, ...] = ()
    outputs: np.ndarray | None = None
    dq_est: np.ndarray | None = None
    command_names: tuple[str, ...] = ()

    def __post_init__(self):
        if not self.command_names:
            self.command_names = self.joint_names

    def output(self, label: str) -> np.ndarray:
        """The column of one plant output, (N,)."""
        return self.outputs[:, self.output_labels.index(label)]

    @property
    def error(self) -> np.ndarray:
        """Tracking error e = q - q_d, (N, n)."""
        return self.q - self.qd

    def signal(self, label: str) -> np.ndarray:
        """The column of one labelled internal signal, (N,)."""
        return self.signals[:, self.signal_labels.index(label)]


class RecordBuilder:
    """Collects samples into preallocated arrays (no per-step allocation beyond a row copy)."""

    def __init__(self, joint_names: tuple[str, ...], period_s: float,
                 signal_labels: tuple[str, ...], capacity: int,
                 output_labels: tuple[str, ...] = (), estimates: bool = False,
                 command_names: tuple[str, ...] = ()):
        n, m = len(joint_names), len(signal_labels)
        self.joint_names, self.period_s, self.signal_labels = joint_names, period_s, signal_labels
        self.output_labels, self.estimates = output_labels, estimates
        self.command_names = command_names or joint_names
        self.t = np.zeros(capacity)
        names = ("q", "dq", "qd", "dqd") + (("dq_est",) if estimates else ())
        self.arrays = {k: np.zeros((capacity, n)) for k in names}
        self.arrays["u"] = np.zeros((capacity, len(self.command_names)))
        self.signals = np.zeros((capacity, m))
        self.outputs = np.zeros((capacity, len(output_labels)))
        self.count = 0

    def add(self, t: float, q, dq, u, qd, dqd, signals, outputs=(), dq_est=None) -> None:
        k = self.count
        self.t[k] = t
        a = self.arrays
        a["q"][k], a["dq"][k], a["u"][k], a["qd"][k], a["dqd"][k] = q, dq, u, qd, dqd
        if self.estimates:
            a["dq_est"][k] = dq_est
        self.signals[k] = signals
        self.outputs[k] = outputs
        self.count = k + 1

    def build(self) -> RunRecord:
        k = self.count
        a = {name: arr[:k].copy() for name, arr in self.arrays.items()}
        return RunRecord(self.joint_names, self.period_s, self.t[:k].copy(), a["q"], a["dq"],
                         a["u"], a["qd"], a["dqd"], self.signal_labels, self.signals[:k].copy(),
                         self.output_labels, self.outputs[:k].copy(), a.get("dq_est"),
                         self.command_names)
