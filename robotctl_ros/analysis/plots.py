"""The papers' figures of a run, and overlays of several runs, as PNG (headless matplotlib)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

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
    fig, axes = _grid(n, f"{title}: control input u")
    for j, ax in enumerate(axes):
        ax.plot(rec.t, rec.u[:, j], lw=0.8)
        ax.set_ylabel(rec.joint_names[j])
    paths.append(_save(fig, out / "control.png"))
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
    """Errors and control inputs of several runs overlaid, joint by joint."""
    out.mkdir(parents=True, exist_ok=True)
    first = next(iter(runs.values()))
    n = len(first.joint_names)
    paths = []
    for what, get, name in (("tracking error e", lambda r: r.error, "compare_errors.png"),
                            ("control input u", lambda r: r.u, "compare_control.png")):
        fig, axes = _grid(n, f"comparison: {what}")
        for z, (label, rec) in enumerate(runs.items()):  # the first run is drawn on top
            for j, ax in enumerate(axes):
                ax.plot(rec.t, get(rec)[:, j], lw=0.8, label=label, zorder=len(runs) - z)
        for j, ax in enumerate(axes):
            ax.set_ylabel(first.joint_names[j])
        axes[0].legend(loc="upper right", fontsize="small")
        paths.append(_save(fig, out / name))
    return paths
