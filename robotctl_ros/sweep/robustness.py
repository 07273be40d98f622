"""One robustness figure per paper (``robotctl figures``): the compared laws swept over one
model error on a grid, their key metric against it (``robustness.png``, ``robustness.md``)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from robotctl_ros.scenario import load_scenario  # noqa: E402
from robotctl_ros.sweep.engine import run_sweep  # noqa: E402
from robotctl_ros.sweep.plan import Plan, parse_vary  # noqa: E402
from robotctl_ros.sweep.report import column, family, row_max  # noqa: E402


@dataclass(frozen=True)
class Robustness:
    """Scenario stems compared, the grid varied (a ``--vary``), the metrics plotted (families:
    each column its own panel, or their maximum with ``peak``) and their axis labels."""

    stems: tuple[str, ...]
    vary: str
    metrics: tuple[tuple[str, str, bool], ...]     # (family, label, peak)
    what: str


ROBUSTNESS: dict[str, Robustness] = {
    "scara": Robustness(("scara_rbfnn_fsmc", "scara_smc"),
                        "plant_sim.plant.model.m=scale(0.8,1.2,9)",
                        (("per_joint.reach_time_s", "reach time [s]", False),),
                        "reach time of each joint vs the true masses (all three scaled)"),
    "planar": Robustness(("planar_afismc_perturbed", "planar_ismc_perturbed"),
                         "plant_sim.plant.model.m=scale(0.5,1.5,5)",
                         (("per_joint.rms_error", "RMS error [rad]", False),),
                         "RMS joint error vs the true link masses (the perturbed 1.2 kg "
                         "scaled; the nominal model stays 1 kg)"),
    "flexible": Robustness(("flexible_absmc_blf_observer", "flexible_absmc_qf_observer",
                            "flexible_pd_observer"),
                           "plant_sim.plant.model.m_tip=scale(0.5,2.0,4)",
                           (("per_joint.rms_error[0]", "RMS hub error [rad]", False),
                            ("outputs.tip_deflection.max_abs", "peak tip deflection [m]",
                             True)),
                           "hub error and tip vibration vs the true tip mass"),
    "puma": Robustness(("puma_fs_impedance", "puma_voltage_impedance"),
                       "plant_sim.plant.wall.k_e=scale(0.5,2.0,4)",
                       (("outputs.contact_force.max_abs", "peak contact force [N]", True),
                        ("control.max_abs", "peak voltage [V]", True)),
                       "contact force and peak motor voltage vs the wall stiffness"),
    "two_link": Robustness(("two_link_flexible_impedance", "two_link_rigid_impedance"),
                           "plant_sim.plant.model.m_p=scale(0.5,2.0,4)",
                           (("per_joint.rms_error", "RMS task error [m]", True),),
                           "end-effector error vs the true payload mass"),
}


def robustness(paper: str, config: Path, out: Path, duration_s: float | None) -> Path:
    """Sweep the paper's laws over its grid into ``out/<stem>/``; write the figure and the
    table; returns ``robustness.md``."""
    spec = ROBUSTNESS[paper]
    vary = parse_vary(spec.vary)
    tables = {}
    for stem in spec.stems:
        plan = Plan(load_scenario(config / f"{stem}.yaml"), (vary,), 1, 0)
        tables[stem] = run_sweep(plan, out / stem, duration_s)
    panels = []
    for name, label, peak in spec.metrics:
        cols = sorted({c for t in tables.values() for c in family(t, name)})
        panels += [(name, (cols,), label)] if peak else [(c, ([c],), label) for c in cols]
    fig, axes = plt.subplots(1, len(panels), figsize=(3.6 * len(panels), 3.0), squeeze=False)
    md = [f"# Robustness: {spec.what}", "", f"Grid: `{spec.vary}`, {duration_s or 'full'} s "
          f"runs. Failed runs (the law refused or the plant diverged) are not drawn.", ""]
    for ax, (title, (cols,), label) in zip(axes[0], panels, strict=True):
        md += [f"## {title}", "", "| " + vary.column + " | " + " | ".join(spec.stems) + " |",
               "|" + " --- |" * (len(spec.stems) + 1)]
        rows = {}
        for stem, table in tables.items():
            x = column(table, vary.column)
            have = [c for c in cols if c in table.column_names]
            y = row_max(table, have) if have else np.full(table.num_rows, np.nan)
            errors = table.column("error").to_pylist()
            y = np.where([e is None for e in errors], y, np.nan)
            ax.plot(x, y, marker="o", ms=3, label=stem)
            for xi, yi, e in zip(x, y, errors, strict=True):
                rows.setdefault(xi, []).append("failed" if e else
                                               "never" if not np.isfinite(yi) else f"{yi:.4g}")
        md += [f"| {xi:.4g} | " + " | ".join(v) + " |" for xi, v in rows.items()] + [""]
        ax.set_xlabel(f"{vary.key} × factor", fontsize=8)
        ax.set_ylabel(label, fontsize=8)
        ax.set_title(title, fontsize=8)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "robustness.png", dpi=110)
    plt.close(fig)
    md.append("![robustness](robustness.png)")
    (out / "robustness.md").write_text("\n".join(md) + "\n")
    return out / "robustness.md"
