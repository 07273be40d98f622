"""Metrics of a run, the numbers ``metrics.json`` holds (schema in the README).

All per-joint values are lists in joint order. e = q - q_d; u is the command.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from robotctl_ros.control.loop import LIMITED_SIGNAL
from robotctl_ros.record import RunRecord


def rms(x: np.ndarray) -> np.ndarray:
    """Root mean square along axis 0."""
    return np.sqrt(np.mean(x * x, axis=0))


def reach_time(t: np.ndarray, e: np.ndarray, band: float) -> float | None:
    """Earliest sample time after which |e| stays within ``band`` to the end (None: never)."""
    outside = np.flatnonzero(np.abs(e) > band)
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    return None if last == t.size - 1 else float(t[last + 1])


def total_variation(u: np.ndarray) -> np.ndarray:
    """Σ_k |u_{k+1} - u_k| along axis 0 (chattering measure) [unit of u]."""
    return np.abs(np.diff(u, axis=0)).sum(axis=0)


def settle_time(t: np.ndarray, norm: np.ndarray, fraction: float) -> float | None:
    """Earliest sample time after which ``norm`` stays at or below ``fraction`` of its initial
    value (None: never, or an initial value of 0)."""
    return reach_time(t, norm, fraction * norm[0]) if norm[0] > 0 else None


def output_metrics(rec: RunRecord, win: np.ndarray) -> dict[str, Any]:
    """Per plant output (tip deflection, ...): peak |y|, RMS over the run and in the window."""
    return {label: {"max_abs": np.max(np.abs(y)), "rms": float(rms(y)),
                    "rms_window": float(rms(y[win])) if win.any() else None}
            for label, y in ((lab, rec.output(lab)) for lab in rec.output_labels)}


def observer_metrics(rec: RunRecord, win: np.ndarray) -> dict[str, Any]:
    """Rate estimation error x̃2 = q̇ - q̇̂ (true minus estimate): per joint and as a norm."""
    err = rec.dq - rec.dq_est
    norm = np.linalg.norm(err, axis=1)
    at_1s = np.searchsorted(rec.t, 1.0 - 1e-9)
    return {"rms_error": rms(err), "max_abs_error": np.max(np.abs(err), axis=0),
            "max_abs_error_window": np.max(np.abs(err[win]), axis=0) if win.any() else None,
            "error_norm_initial": norm[0], "error_norm_peak": norm.max(),
            "error_norm_at_1s": norm[at_1s] if at_1s < norm.size else None,
            "settle_1pct_s": settle_time(rec.t, norm, 0.01)}


def _value(text: str) -> int | float | str:
    """A diagnostics value: an integer (counts, stamps in ns stay exact), a number, or text
    (lifecycle state, clock status)."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def loop_summary(diagnostics: list[Any]) -> dict[str, dict[str, Any]]:
    """``{status name: {key: value}}`` from the last DiagnosticArray status of each loop
    (``/diagnostics`` of a ROS run; the statistics are cumulative, so the last is the run's)."""
    out: dict[str, dict[str, Any]] = {}
    for msg in diagnostics:
        for status in msg.status:
            out[status.name] = {kv.key: _value(kv.value) for kv in status.values}
    return out


def clean(x: Any) -> Any:
    """JSON-safe: numpy to Python, non-finite floats to None."""
    if isinstance(x, np.ndarray):
        return [clean(v) for v in x.tolist()]
    if isinstance(x, (list, tuple)):
        return [clean(v) for v in x]
    if isinstance(x, dict):
        return {k: clean(v) for k, v in x.items()}
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


def segment_metrics(rec: RunRecord, cuts: list[float]) -> list[dict[str, Any]]:
    """The run split at the times ``cuts`` [s] (where values changed while it ran): per
    segment its span, RMS and peak tracking error per joint and peak |u| per command."""
    edges = [rec.t[0]] + sorted(cuts) + [rec.t[-1] + rec.period_s]
    out = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        part = (rec.t >= a) & (rec.t < b)
        if not part.any():
            continue
        e = rec.error[part]
        out.append({"from_s": a, "to_s": b, "rms_error": rms(e),
                    "max_abs_error": np.max(np.abs(e), axis=0),
                    "max_abs_u": np.max(np.abs(rec.u[part]), axis=0)})
    return clean(out)


def compute_metrics(rec: RunRecord, reach_band: tuple[float, ...] = (0.02,),
                    window_start_s: float = 3.0) -> dict[str, Any]:
    """The metrics dictionary of a run (see the README for every key)."""
    e = rec.error
    n = len(rec.joint_names)
    band = np.broadcast_to(np.asarray(reach_band, dtype=float), (n,))
    win = rec.t >= window_start_s
    win_duration = float(win.sum()) * rec.period_s
    tv_win = total_variation(rec.u[win]) if win.sum() > 1 else np.full(rec.u.shape[1], np.nan)
    signals = {}
    for i, label in enumerate(rec.signal_labels):
        col = rec.signals[:, i]
        signals[label] = {"max_abs": np.max(np.abs(col)),
                          "max_abs_window": np.max(np.abs(col[win])) if win.any() else None}
        if label == LIMITED_SIGNAL:    # (the samples whose command the limits changed)
            signals[label]["share"] = float(np.mean(col > 0)) if col.size else 0.0
    extra: dict[str, Any] = {}
    if rec.output_labels:
        extra["outputs"] = output_metrics(rec, win)
    if rec.dq_est is not None:
        extra["observer"] = observer_metrics(rec, win)
    return clean({
        "joints": list(rec.joint_names),
        "commands": list(rec.command_names),
        "samples": int(rec.t.size),
        "dt_s": rec.period_s,
        "duration_s": rec.t.size * rec.period_s,
        # (the time from the first sample to the end of the last: a realtime record may lack
        # a few states the controller did not answer, and still cover the whole run)
        "span_s": float(rec.t[-1] - rec.t[0] + rec.period_s) if rec.t.size else 0.0,
        "per_joint": {
            "rms_error": rms(e),
            "max_abs_error": np.max(np.abs(e), axis=0),
            "final_abs_error": np.abs(e[-1]),
            "reach_time_s": [reach_time(rec.t, e[:, j], band[j]) for j in range(n)],
            "reach_band": band,
        },
        "control": {
            "max_abs": np.max(np.abs(rec.u), axis=0),
            "total_variation": total_variation(rec.u),
        },
        "window": {
            "start_s": window_start_s,
            "max_abs_error": np.max(np.abs(e[win]), axis=0) if win.any() else [None] * n,
            "rms_error": rms(e[win]) if win.any() else [None] * n,
            "total_variation_per_s": tv_win / win_duration if win_duration > 0 else tv_win,
        },
        "signals": signals,
        **extra,
    })
