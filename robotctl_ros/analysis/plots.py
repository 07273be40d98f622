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
    # (fixed margins in inches for the title, the axis labels and the ticks: a third of the
    # figures' time went into tight_layout measuring every text)
    w, h = fig.get_size_inches()
    fig.subplots_adjust(left=0.95 / w, right=1 - 0.2 / w, top=1 - 0.55 / h, bottom=0.5 / h,
                        hspace=0.12)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def signal_groups(labels: tuple[str, ...]) -> dict[str, list[int]]:
    """Signal columns grouped by name: ``s.joint1``, ``s.joint2`` -> ``s``; ``W_norm`` alone."""
    groups: dict[str, list[int]] = {}
    for i, label in enumerate(labels):
        groups.setdefault(label.split(".", 1)[0], []).append(i)
    return groups


def _mark(fig, changes: list[float], trajectories: list[float] = ()) -> None:
    """On every axis a dotted line at each time [s] values changed while the run ran, a dashed
    one where each trajectory taken starts."""
    for ax in fig.axes:
        for t in changes:
            ax.axvline(t, color="0.4", ls=":", lw=1.0)
        for t in trajectories:
            ax.axvline(t, color="tab:green", ls="--", lw=1.0)


def run_figures(rec: RunRecord, out: Path, title: str, changes: list[float] = (),
                trajectories: list[float] = ()) -> list[Path]:
    """positions, errors, control, and one figure of the law's internal signals; ``changes``:
    times [s] values changed while running, ``trajectories``: times trajectories taken start,
    marked on each."""
    out.mkdir(parents=True, exist_ok=True)
    n = len(rec.joint_names)
    paths = []
    fig, axes = _grid(n, f"{title}: joint positions")
    for j, ax in enumerate(axes):
        ax.plot(rec.t, rec.q[:, j], label="q")
        ax.plot(rec.t, rec.qd[:, j], "--", label="q_d")
        ax.set_ylabel(rec.joint_names[j])
        ax.legend(loc="lower right")
    _mark(fig, changes, trajectories)
    paths.append(_save(fig, out / "positions.png"))
    fig, axes = _grid(n, f"{title}: tracking error e = q - q_d")
    for j, ax in enumerate(axes):
        ax.plot(rec.t, rec.error[:, j])
        ax.set_ylabel(rec.joint_names[j])
    _mark(fig, changes, trajectories)
    paths.append(_save(fig, out / "errors.png"))
    fig, axes = _grid(len(rec.command_names), f"{title}: control input u")
    for j, ax in enumerate(axes):
        ax.plot(rec.t, rec.u[:, j], lw=0.8)
        ax.set_ylabel(rec.command_names[j])
    _mark(fig, changes, trajectories)
    paths.append(_save(fig, out / "control.png"))
    if rec.output_labels:
        fig, axes = _grid(len(rec.output_labels), f"{title}: plant outputs", 1.8)
        for ax, label in zip(axes, rec.output_labels, strict=True):
            ax.plot(rec.t, rec.output(label), lw=0.8)
            ax.set_ylabel(label)
        _mark(fig, changes, trajectories)
        paths.append(_save(fig, out / "outputs.png"))
    if rec.dq_est is not None:
        fig, axes = _grid(n, f"{title}: rates, true and observed")
        for j, ax in enumerate(axes):
            ax.plot(rec.t, rec.dq[:, j], label="true")
            ax.plot(rec.t, rec.dq_est[:, j], "--", label="observer")
            ax.set_ylabel(rec.joint_names[j])
            ax.legend(loc="upper right", fontsize="small")
        _mark(fig, changes, trajectories)
        paths.append(_save(fig, out / "observer.png"))
    groups = signal_groups(rec.signal_labels)
    if groups:
        fig, axes = _grid(len(groups), f"{title}: controller signals", 1.8)
        for ax, (name, cols) in zip(axes, groups.items(), strict=True):
            for c in cols:
                ax.plot(rec.t, rec.signals[:, c], lw=0.8, label=rec.signal_labels[c])
            ax.set_ylabel(name)
            ax.legend(loc="upper right", fontsize="small")
        _mark(fig, changes, trajectories)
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


def _points(marker) -> np.ndarray:
    return np.array([[p.x, p.y, p.z] for p in marker.points]).reshape(-1, 3)


def arm_figure(frames: list, path: Path, title: str, poses: int = 4) -> Path:
    """The arm from a run's robot_markers: ``poses`` frames spread over the run (darker is
    later), the force arrows, the obstacles, and the last frame's reference and travelled
    paths; seen from above when the arm moves in a plane (z = 0 throughout)."""
    picks = [frames[round(i)] for i in np.linspace(0, len(frames) - 1, poses)]
    by_ns = [{m.ns: m for m in f.markers} for f in picks]
    allpts = np.vstack([_points(m) for f in by_ns for m in f.values()])
    planar = np.ptp(allpts[:, 2]) < 1e-9
    fig = plt.figure(figsize=(6.5, 6))
    ax = fig.add_subplot(111) if planar else fig.add_subplot(111, projection="3d")
    dims = 2 if planar else 3

    def draw(pts, *args, **kw):
        return ax.plot(*pts[:, :dims].T, *args, **kw)
    last = by_ns[-1]
    draw(_points(last["reference_path"]), "--", color="tab:green", lw=1.5, label="reference")
    draw(_points(last["path"]), color="0.45", lw=1.0, label="travelled")
    for i, f in enumerate(by_ns):
        shade = 0.25 + 0.75 * (i + 1) / len(by_ns)
        t = picks[i].markers[0].header.stamp
        draw(_points(f["links"]), "-", color=(0.2, 0.45, 0.85, shade), lw=3,
             label=f"t = {t.sec + t.nanosec * 1e-9:.2f} s")
        draw(_points(f["joints"]), "o", color=(0.95, 0.6, 0.1, shade), ms=6)
        tail, head = _points(f["force"])
        if np.linalg.norm(head - tail) > 1e-6:
            draw(np.array([tail, head]), "-", color="tab:red", lw=2.5)
    for m in last.values():
        if m.ns == "scenery":
            c, sz = np.array([m.pose.position.x, m.pose.position.y, m.pose.position.z]), \
                np.array([m.scale.x, m.scale.y, m.scale.z])
            lo, hi = c - sz / 2, c + sz / 2
            if planar:
                ax.fill([lo[0], hi[0], hi[0], lo[0]], [lo[1], lo[1], hi[1], hi[1]],
                        color="0.6", alpha=0.35)
            else:   # a wall: the rectangle in its plane
                y, z = np.meshgrid([lo[1], hi[1]], [lo[2], hi[2]])
                ax.plot_surface(np.full_like(y, c[0]), y, z, color="0.6", alpha=0.3)
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    mid, half = (lo + hi) / 2, max(np.max(hi - lo) / 2, 0.05) * 1.1
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if planar:
        ax.set_aspect("equal")
        ax.grid(True, alpha=0.3)
    else:
        ax.set_zlim(mid[2] - half, mid[2] + half)
        ax.set_zlabel("z [m]")
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"{title}: the arm (robot_markers)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
