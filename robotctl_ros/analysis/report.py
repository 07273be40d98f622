"""Run directories, reports and comparisons: bag -> RunRecord -> metrics.json, report.md, PNGs.

A run directory holds ``bag/`` (rosbag2 MCAP), ``scenario.yaml`` (the file used),
``metrics.json``, ``report.md`` and the figures. ``robotctl report`` accepts a run directory or a
bare bag directory.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any, NamedTuple

from robotctl_ros.analysis.metrics import clean, compute_metrics, loop_summary, segment_metrics
from robotctl_ros.analysis.plots import arm_figure, compare_figures, run_figures
from robotctl_ros.bag import changes
from robotctl_ros.bag.contract import TRAJECTORY_TOPIC
from robotctl_ros.bag.reader import NOT_ANALYSED, read_topics, record_from_topics, time_origin_ns
from robotctl_ros.bag.writer import BagError
from robotctl_ros.paramfile import load_params_file
from robotctl_ros.record import RunRecord
from robotctl_ros.scenario import PLANT_NODE, RunParams, load_scenario

BAG = "bag"
SCENARIO = "scenario.yaml"
RUN_INFO = "run.json"  # how the run was made: scenario, mode, law, wall time


def locate(path: str | Path) -> tuple[Path, Path]:
    """(bag directory, output directory) for a run directory or a bare bag directory."""
    path = Path(path)
    if (path / BAG).is_dir():
        return path / BAG, path
    if path.is_dir() and (any(path.glob("*.mcap")) or (path / "metadata.yaml").exists()):
        return path, path.with_name(path.name + "_report")
    raise BagError(f"{path}: neither a run directory (with {BAG}/) nor a bag directory")


def run_settings(run_dir: Path) -> RunParams:
    """The scenario's run settings (reach band, window) if the run saved its scenario."""
    scenario = run_dir / SCENARIO
    return load_scenario(scenario).run if scenario.is_file() else RunParams()


class Analysis(NamedTuple):
    record: RunRecord
    metrics: dict[str, Any]
    out: Path                  # the run directory
    markers: list[Any]         # the robot_markers frames (MarkerArray), if recorded


def analyse(path: str | Path, progress=None) -> Analysis:
    """Read a run (or bag) and compute its metrics."""
    bag, out = locate(path)
    topics = read_topics(bag, progress, skip=NOT_ANALYSED)
    rec = record_from_topics(topics, bag)
    settings = run_settings(out)
    metrics = compute_metrics(rec, settings.reach_band, settings.window_start_s)
    origin = time_origin_ns(topics)
    changed = [changes.decode(m) for m in topics.get(f"/{changes.TOPIC}", [])]
    if changed:
        metrics["changes"] = [{"t_s": (t - origin) * 1e-9, "node": node, "values": values}
                              for t, node, values in changed]
        metrics["segments"] = segment_metrics(rec, [c["t_s"] for c in metrics["changes"]])
    if taken := trajectories_taken(topics, origin):
        metrics["trajectories"] = taken
    loops = loop_summary(topics.get("/diagnostics", []))
    if loops:
        metrics["loops"] = clean(loops)
    return Analysis(rec, metrics, out, topics.get("/robot_markers", []))


def trajectories_taken(topics: dict[str, list[Any]], origin_ns: int) -> list[dict[str, Any]]:
    """The trajectories the controller took (``controller/trajectory``): when each starts and
    ends [s of the run], its joints and points."""
    out = []
    for m in topics.get(f"/{TRAJECTORY_TOPIC}", []):
        stamp = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
        times = [p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in m.points]
        start = (stamp - origin_ns) * 1e-9
        out.append({"t_s": start, "end_s": start + (times[-1] if times else 0.0),
                    "joints": list(m.joint_names), "points": len(times)})
    return out


def _table(rows: list[tuple[str, list]], header: list[str]) -> str:
    def fmt(v):
        return "never" if v is None else f"{v:.4g}" if isinstance(v, float) else str(v)
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    lines += ["| " + " | ".join([name] + [fmt(v) for v in values]) + " |"
              for name, values in rows]
    return "\n".join(lines)


#: (key, group, header): rows per tracked coordinate ("joints") or per command entry
CORE_ROWS = (("rms_error", "per_joint", "joints"), ("max_abs_error", "per_joint", "joints"),
             ("final_abs_error", "per_joint", "joints"), ("reach_time_s", "per_joint", "joints"),
             ("max_abs_error", "window", "joints"),
             ("total_variation_per_s", "window", "commands"),
             ("max_abs", "control", "commands"), ("total_variation", "control", "commands"))


def run_info(run_dir: Path) -> dict[str, Any]:
    path = run_dir / RUN_INFO
    return json.loads(path.read_text()) if path.is_file() else {}


def write_report(path: str | Path, title: str | None = None, progress=None) -> Path:
    """metrics.json, report.md and the figures of one run; returns the report path."""
    rec, metrics, out, markers = analyse(path, progress)
    metrics.update(run_info(out))
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    title = title or out.name
    figures = run_figures(rec, out, title, [c["t_s"] for c in metrics.get("changes", [])],
                          [t["t_s"] for t in metrics.get("trajectories", [])])
    if markers:
        figures.append(arm_figure(markers, out / "arm.png", title))
    failed = [f"**Failed**: {p}" for p in metrics.get("problems", [])] + [""] * (
        metrics.get("status") == "failed")
    md = failed + [f"# {title}", "", f"- samples: {metrics['samples']} at {metrics['dt_s']} s "
                   f"({metrics['duration_s']:.3f} s)"]
    md += [f"- {k}: {metrics[k]}" for k in ("scenario", "mode", "law", "wall_time_s")
           if k in metrics]
    for header in ("joints", "commands"):
        rows = [(f"{group}.{key}", metrics[group][key]) for key, group, h in CORE_ROWS
                if h == header]
        md += ["", _table(rows, ["metric"] + metrics[header])]
    md += [""]
    md += _change_tables(metrics) + _trajectory_list(metrics)
    md += _extra_tables({title: metrics})
    md += [f"![{f.stem}]({f.name})" for f in figures]
    report = out / "report.md"
    report.write_text("\n".join(md) + "\n")
    return report


def _trajectory_list(metrics: dict[str, Any]) -> list[str]:
    """The trajectories taken (dashed lines on the figures)."""
    if "trajectories" not in metrics:
        return []
    return ["## trajectories followed", ""] + [
        f"- {t['t_s']:.6f} s to {t['end_s']:.6f} s: {t['points']} points, {t['joints']}"
        for t in metrics["trajectories"]] + [""]


def _change_tables(metrics: dict[str, Any]) -> list[str]:
    """The values changed while the run ran (dotted lines on the figures) and the metrics of
    each segment between them."""
    if "changes" not in metrics:
        return []
    md = ["## values changed while running", ""]
    md += [f"- {c['t_s']:.6f} s, {c['node']}: {c['values']}" for c in metrics["changes"]]
    rows = [(f"{s['from_s']:.3f}-{s['to_s']:.3f} s: {key}", s[key])
            for s in metrics["segments"] for key in ("rms_error", "max_abs_error")]
    md += ["", _table(rows, ["segment"] + metrics["joints"]), ""]
    rows = [(f"{s['from_s']:.3f}-{s['to_s']:.3f} s: max_abs_u", s["max_abs_u"])
            for s in metrics["segments"]]
    md += [_table(rows, ["segment"] + metrics["commands"]), ""]
    return md


def _extra_tables(metrics: dict[str, dict[str, Any]]) -> list[str]:
    """Tables of plant outputs and observer figures, for the runs that have them."""
    md: list[str] = []
    outputs = {name: m["outputs"] for name, m in metrics.items() if "outputs" in m}
    if outputs:
        labels = list(next(iter(outputs.values())))
        for key in ("max_abs", "rms", "rms_window"):
            rows = [(name, [o.get(lab, {}).get(key) for lab in labels])
                    for name, o in outputs.items()]
            md += [f"## outputs.{key}", "", _table(rows, ["run"] + labels), ""]
    loops = {name: m["loops"] for name, m in metrics.items() if "loops" in m}
    if loops:
        keys = ["samples", "overruns", "period_p99_us", "jitter_p99_us", "compute_p99_us",
                "compute_max_us", "latency_p99_us"]
        rows = [(f"{name}: {loop}", [values.get(k) for k in keys])
                for name, per in loops.items() for loop, values in per.items()]
        md += ["## loop statistics (/diagnostics)", "", _table(rows, ["run: loop"] + keys), ""]
    observer = {name: m["observer"] for name, m in metrics.items() if "observer" in m}
    if observer:
        keys = ["settle_1pct_s", "error_norm_initial", "error_norm_peak", "error_norm_at_1s"]
        rows = [(name, [o[k] for k in keys]) for name, o in observer.items()]
        md += ["## observer", "", _table(rows, ["run"] + keys), ""]
    return md


def write_comparison(paths: list[str | Path], out: str | Path) -> Path:
    """Overlay several runs and tabulate their metrics in ``out/compare.md``."""
    out = Path(out)
    if (out / "compare.md").exists() or (out.exists() and not out.is_dir()):
        raise BagError(f"{out} already holds a comparison (or is a file); refusing to "
                       f"overwrite it (choose another --out or remove it)")
    runs, metrics, plants = {}, {}, {}
    for p in paths:
        rec, m, run_out, _ = analyse(p)
        scenario = run_out / SCENARIO
        if scenario.is_file():
            plants[str(p)] = load_params_file(scenario).get(PLANT_NODE, {}).get("plant.kind")
        law = run_info(run_out).get("law")
        name = f"{run_out.name} ({law})" if law else run_out.name
        if name in runs:
            name = f"{p} ({law})" if law else str(p)
        runs[name], metrics[name] = rec, m
    joints = {tuple(r.joint_names) for r in runs.values()}
    if len(joints) != 1:
        raise BagError(f"runs control different joints {sorted(joints)}; cannot overlay them")
    if len(set(plants.values())) > 1:
        raise BagError(f"runs are of different robots {plants}; cannot overlay them")
    figures = compare_figures(runs, out)
    md = [f"# Comparison of {', '.join(runs)}", ""]
    for key, group, header in CORE_ROWS:
        rows = [(name, m[group][key]) for name, m in metrics.items()]
        md += [f"## {group}.{key}", "", _table(rows, ["run"] + next(iter(metrics.values()))[
            header]), ""]
    for name, m in metrics.items():
        table = _change_tables(m)
        if table:
            md += [f"{table[0]} ({name})"] + table[1:]
    md += _extra_tables(metrics)
    md += [f"![{f.stem}]({f.name})" for f in figures]
    (out / "compare.md").write_text("\n".join(md) + "\n")
    (out / "compare.json").write_text(json.dumps(metrics, indent=2) + "\n")
    return out / "compare.md"
