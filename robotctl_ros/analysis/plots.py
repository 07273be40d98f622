"""The papers' figures of a run, and overlays of several runs, as PNG (headless matplotlib)."""
from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from robotctl_ros.record import RunRecord  # noqa: E402


def _grid(n: int, title: str, height: float = 2.2):
    fig, axes = plt.subplots(n, 1, figsize=(8, height * n + 0.6), sharex=True, squeeze=False)
    fig.suptitle(title)
    return fig, axes[:, 0]


def _save(fig, path: Path) -> Path:
    axes = fig.get_axes()
    axes[-1].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def signal_groups(labels: tuple[str, ...]) -> dict[str, list[int]]:
    """Signal columns grouped by name: ``s.joint1``, ``s.joint2`` -> ``s``; ``W_norm`` alone."""
    groups: dict[str, list[int]] = {}
    for i, label in enumerate(labels):
        groups.setdefault(label.split(".", 1)[0], []).append(i)
    return groups


def run_figures(rec: RunRecord, out: Path, title: str) -> list[Path]:
    """positions, errors, control, and one figure of the law's internal signals."""
    out.mkdir(parents=True, exist_ok=True)
    n = len(rec.joint_names)
    paths = []
    fig, axes = _grid(n, f"{title}: joint positions")
    for j, ax in enumerate(axes):
        ax.plot(rec.t, rec.q[:, j], label="q")
        ax.plot(rec.t, rec.qd[:, j], "--", label="q_d")
        ax.set_ylabel(rec.joint_names[j])
        ax.legend(loc="lower right")
    paths.append(_save(fig, out / "positions.png"))
    fig, axes = _grid(n, f"{title}: tracking error e = q - q_d")
    for j, ax in enumerate(axes):
        ax.plot(rec.t, rec.error[:, j])
        ax.set_ylabel(rec.joint_names[j])
    paths.append(_save(fig, out / "errors.png"))
    fig, axes = _grid(len(rec.command_names), f"{title}: control input u")
    for j, ax in enumerate(axes):
        ax.plot(rec.t, rec.u[:, j], lw=0.8)
        ax.set_ylabel(rec.command_names[j])
    paths.append(_save(fig, out / "control.png"))
    if rec.output_labels:
        fig, axes = _grid(len(rec.output_labels), f"{title}: plant outputs", 1.8)
        for ax, label in zip(axes, rec.output_labels, strict=True):
            ax.plot(rec.t, rec.output(label), lw=0.8)
            ax.set_ylabel(label)
        paths.append(_save(fig, out / "outputs.png"))
    if rec.dq_est is not None:
        fig, axes = _grid(n, f"{title}: rates, true and observed")
        for j, ax in enumerate(axes):
            ax.plot(rec.t, rec.dq[:, j], label="true")
            ax.plot(rec.t, rec.dq_est[:, j], "--", label="observer")
            ax.set_ylabel(rec.joint_names[j])
            ax.legend(loc="upper right", fontsize="small")
        paths.append(_save(fig, out / "observer.png"))
    groups = signal_groups(rec.signal_labels)
    if groups:
        fig, axes = _grid(len(groups), f"{title}: controller signals", 1.8)
        for ax, (name, cols) in zip(axes, groups.items(), strict=True):
            for c in cols:
                ax.plot(rec.t, rec.signals[:, c], lw=0.8, label=rec.signal_labels[c])
            ax.set_ylabel(name)
            ax.legend(loc="upper right", fontsize="small")
        paths.append(_save(fig, out / "signals.png"))
    return paths


def compare_figures(runs: dict[str, RunRecord], out: Path) -> list[Path]:
    """Errors and control inputs of several runs overlaid, joint by joint; plant outputs when
    every run has the same ones; rate-estimation error norms of the runs with an observer."""
    out.mkdir(parents=True, exist_ok=True)
    first = next(iter(runs.values()))
    panels = [("tracking error e", lambda r: r.error, first.joint_names, "compare_errors.png"),
              ("control input u", lambda r: r.u, first.command_names, "compare_control.png")]
    if first.output_labels and all(r.output_labels == first.output_labels
                                   for r in runs.values()):
        panels.append(("plant outputs", lambda r: r.outputs, first.output_labels,
                       "compare_outputs.png"))
    observed = {k: r for k, r in runs.items() if r.dq_est is not None}
    paths = []
    for what, get, names, name in panels:
        fig, axes = _grid(len(names), f"comparison: {what}")
        for z, (label, rec) in enumerate(runs.items()):  # the first run is drawn on top
            for j, ax in enumerate(axes):
                ax.plot(rec.t, get(rec)[:, j], lw=0.8, label=label, zorder=len(runs) - z)
        for j, ax in enumerate(axes):
            ax.set_ylabel(names[j])
        axes[0].legend(loc="upper right", fontsize="small")
        paths.append(_save(fig, out / name))
    if all({"tip_x", "tip_y"} <= set(r.output_labels) for r in runs.values()):
        fig, ax = plt.subplots(figsize=(6.5, 6))
        for label, rec in runs.items():
            ax.plot(rec.output("tip_x"), rec.output("tip_y"), lw=0.8, label=label)
        if first.joint_names[:2] == ("x", "y"):  # a task-space reference: draw it
            ax.plot(first.qd[:, 0], first.qd[:, 1], "k--", lw=0.6, label="desired")
        ax.set_xlabel("tip x [m]")
        ax.set_ylabel("tip y [m]")
        ax.set_aspect("equal")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize="small")
        ax.set_title("comparison: end-effector path")
        fig.tight_layout()
        fig.savefig(out / "compare_path.png", dpi=100)
        plt.close(fig)
        paths.append(out / "compare_path.png")
    if observed:
        fig, axes = _grid(1, "comparison: rate estimation error |q̇ - q̇̂|")
        for label, rec in observed.items():
            axes[0].semilogy(rec.t, np.linalg.norm(rec.dq - rec.dq_est, axis=1), lw=0.8,
                             label=label)
        axes[0].legend(loc="upper right", fontsize="small")
        paths.append(_save(fig, out / "compare_observer.png"))
    return paths
