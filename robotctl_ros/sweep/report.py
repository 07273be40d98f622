"""``sweep.md``: what was varied, the distribution of the main metrics (percentiles, histograms
and scatter plots against each varied value, PNG), the pass rate of the scenario's paper claims,
the failed runs, and the worst runs re-run with their full bag (``worst/run-NNNNNN/``, which
``robotctl report`` and ``compare`` take like any run directory)."""
from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pyarrow as pa  # noqa: E402

from robotctl_ros.analysis.claims import CLAIMS, Claim  # noqa: E402
from robotctl_ros.rundir import record_run  # noqa: E402
from robotctl_ros.sweep.plan import Plan  # noqa: E402

#: the metric families summarised (each per joint or per command)
SUMMARY = ("per_joint.rms_error", "per_joint.max_abs_error", "per_joint.reach_time_s",
           "window.max_abs_error", "control.max_abs", "window.total_variation_per_s")
#: the default ranking of the worst runs: the largest RMS tracking error over the joints
WORST = "per_joint.rms_error"
REPORT = "sweep.md"


def family(table: pa.Table, name: str) -> list[str]:
    """The columns ``name[0]``, ``name[1]``, ... of a metric family (or ``[name]``)."""
    if name in table.column_names:
        return [name]
    pattern = re.compile(re.escape(name) + r"\[\d+\]$")
    return sorted((c for c in table.column_names if pattern.match(c)),
                  key=lambda c: int(c.rsplit("[", 1)[1][:-1]))


def column(table: pa.Table, name: str) -> np.ndarray:
    """A column as floats, None as NaN."""
    return np.array([math.nan if v is None else float(v) for v in table.column(name).to_pylist()])


def row_max(table: pa.Table, cols: list[str]) -> np.ndarray:
    """The largest of these columns per row (NaN where all are None)."""
    values = np.column_stack([column(table, c) for c in cols])
    finite = np.isfinite(values).any(axis=1)
    out = np.full(len(values), np.nan)
    out[finite] = np.nanmax(values[finite], axis=1)
    return out


def worst_runs(table: pa.Table, metric: str, count: int) -> list[int]:
    """The runs (complete ones) with the largest ``metric`` (the max over its family)."""
    cols = family(table, metric)
    if not cols or count <= 0:
        return []
    values = row_max(table, cols)
    ok = np.array([e is None for e in table.column("error").to_pylist()]) & np.isfinite(values)
    runs = np.array(table.column("run").to_pylist())
    order = np.argsort(-np.where(ok, values, -np.inf), kind="stable")
    return [int(runs[i]) for i in order[:count] if ok[i]]


def claim_rates(table: pa.Table, claims: tuple[Claim, ...]) -> list[tuple[Claim, int]]:
    """(claim, runs in which it holds); failed runs hold no claim."""
    rows = table.to_pylist()
    return [(c, sum(r["error"] is None and c.holds(r) for r in rows)) for c in claims]


def _percentiles(values: np.ndarray) -> str:
    v = values[np.isfinite(values)]
    if not v.size:
        return "| - | - | - | - | - | 0 |"
    p = np.percentile(v, [5, 50, 95])
    return (f"| {v.min():.4g} | {p[0]:.4g} | {p[1]:.4g} | {p[2]:.4g} | {v.max():.4g} | "
            f"{v.size} |")


def _figures(table: pa.Table, plan: Plan, out: Path) -> list[str]:
    names = []
    cols = family(table, WORST)
    if cols:
        fig, axes = plt.subplots(1, len(cols), figsize=(3.2 * len(cols), 2.8), squeeze=False)
        for ax, c in zip(axes[0], cols, strict=True):
            v = column(table, c)
            ax.hist(v[np.isfinite(v)], bins=30, color="tab:blue")
            ax.set_title(c, fontsize=8)
            ax.set_xlabel("RMS error [rad or m]", fontsize=8)
        axes[0][0].set_ylabel("runs")
        fig.tight_layout()
        fig.savefig(out / "hist_rms_error.png", dpi=110)
        plt.close(fig)
        names.append("hist_rms_error.png")
        worst = row_max(table, cols)
        failed = np.array([e is not None for e in table.column("error").to_pylist()])
        for v in plan.varies:
            x = column(table, v.column)
            fig, ax = plt.subplots(figsize=(4.2, 3.0))
            ax.scatter(x[~failed], worst[~failed], s=6, label="runs")
            if failed.any():
                ax.scatter(x[failed], np.full(failed.sum(), np.nanmax(worst) if
                                              np.isfinite(worst).any() else 0.0),
                           marker="x", color="tab:red", label="failed")
                ax.legend(fontsize=7)
            ax.set_xlabel(v.column, fontsize=8)
            ax.set_ylabel("max RMS error over joints", fontsize=8)
            fig.tight_layout()
            name = "scatter_" + re.sub(r"[^\w.-]+", "_", v.column) + ".png"
            fig.savefig(out / name, dpi=110)
            plt.close(fig)
            names.append(name)
    return names


def write_sweep_report(out: Path, table: pa.Table, plan: Plan, duration_s: float | None,
                       wall_s: float, where: str, worst: int = 3,
                       worst_metric: str = WORST) -> Path:
    """sweep.md, its figures and the worst runs' directories in ``out``."""
    failed = [r for r in table.to_pylist() if r["error"] is not None]
    total = table.num_rows
    lines = [f"# Sweep of {plan.scenario.path.name}", "",
             f"{total} runs ({len(failed)} failed) of {duration_s or plan.scenario.run.duration_s}"
             f" s each, seed {plan.seed}, {where}, {wall_s:.1f} s wall. Table: `results.parquet` "
             f"(one row per run: sampled values, every metric of `metrics.json` flattened, "
             f"`error`).", "", "## Varied", "", "| column | distribution |", "| --- | --- |"]
    for v in plan.varies:
        lines.append(f"| `{v.column}` | {v.kind}({', '.join(f'{a:g}' for a in v.args)}) |")
    lines += ["", "## Metrics over the complete runs", "",
              "| metric | min | p5 | p50 | p95 | max | runs |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    for name in SUMMARY:
        for c in family(table, name):
            lines.append(f"| `{c}` " + _percentiles(column(table, c)))
    figures = _figures(table, plan, out)
    if figures:
        lines += ["", "## Figures", ""] + [f"![{f}]({f})" for f in figures]
    claims = CLAIMS.get(plan.scenario.path.stem, ())
    lines += ["", "## Paper claims", ""]
    if claims:
        lines += ["| claim | check | holds in |", "| --- | --- | --- |"]
        for c, held in claim_rates(table, claims):
            lines.append(f"| {c.name} | `{c.describe()}` | {held}/{total} "
                         f"({100 * held / total:.1f} %) |")
    else:
        lines.append(f"The package has no claims for `{plan.scenario.path.stem}`.")
    if failed:
        lines += ["", "## Failed runs", "", "| run | error |", "| --- | --- |"]
        lines += [f"| {r['run']} | {r['error']} |" for r in failed[:20]]
        if len(failed) > 20:
            lines.append(f"| ... | {len(failed) - 20} more in the table |")
    picked = worst_runs(table, worst_metric, worst)
    if picked:
        lines += ["", f"## Worst runs (largest `{worst_metric}`), re-run with their bag", "",
                  "| run | values | run directory |", "| --- | --- | --- |"]
        folder = out / "worst"
        folder.mkdir(exist_ok=True)
        for run in picked:
            name = f"run-{run:06d}"
            params = plan.scenario_of(run).write_params_file(folder / f"{name}.yaml")
            if not (folder / name / "metrics.json").exists():
                record_run(params, folder / name, duration_s)
            values = ", ".join(f"{k} = {v:.6g}" for k, v in plan.sampled(run).items())
            lines.append(f"| {run} | {values} | `worst/{name}/` |")
    path = out / REPORT
    path.write_text("\n".join(lines) + "\n")
    return path


def summary(table: pa.Table) -> dict[str, Any]:
    """Counts for the CLI's closing line."""
    errors = table.column("error").to_pylist()
    return {"runs": len(errors), "failed": sum(e is not None for e in errors)}
