"""tune.md and its figures: the convergence (the best value so far by trial), the best
candidates, the trade-off of two objectives (the Pareto front), the shipped values against the
tuned ones on held-out variants, and why candidates failed."""
from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _convergence(study, out: Path, label: str) -> Path:
    done = [t for t in study.trials if t.state.name == "COMPLETE"]
    x = [t.number for t in done]
    y = np.minimum.accumulate([t.values[0] for t in done]) if done else []
    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.plot(x, [t.values[0] for t in done], ".", alpha=0.4, label="candidate")
    ax.plot(x, y, "-", label="best so far")
    ax.set_xlabel("trial")
    ax.set_ylabel(label)
    ax.set_yscale("log" if done and min(t.values[0] for t in done) > 0 else "linear")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "convergence.png", dpi=90)
    plt.close(fig)
    return out / "convergence.png"


def _pareto(study, out: Path, labels: list[str]) -> Path:
    done = [t for t in study.trials if t.state.name == "COMPLETE"]
    front = {t.number for t in study.best_trials}
    fig, ax = plt.subplots(figsize=(5.5, 4))
    v = np.array([t.values for t in done])
    on = np.array([t.number in front for t in done])
    ax.plot(v[~on, 0], v[~on, 1], ".", alpha=0.4, label="candidate")
    order = np.argsort(v[on, 0])
    ax.plot(v[on, 0][order], v[on, 1][order], "o-", label="Pareto front")
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "pareto.png", dpi=90)
    plt.close(fig)
    return out / "pareto.png"


def write_report(out: Path, setup, study, result, held_out: int) -> Path:
    """tune.md, tune_result.json and the figures into ``out``."""
    labels = [o.text for o in setup.objectives]
    figures = [_convergence(study, out, labels[0])]
    if len(labels) == 2 and study.best_trials:
        figures.append(_pareto(study, out, labels))
    done = sorted((t for t in study.trials if t.state.name == "COMPLETE"),
                  key=lambda t: t.values[0])
    failures = [t.user_attrs.get("failure", "") for t in study.trials if t.state.name == "FAIL"]
    numbers = {"trials": result.trials, "failed": result.failed, "values": result.values,
               "held_out_variants": held_out, "objectives": labels,
               "shipped_held_out": result.shipped, "tuned_held_out": result.tuned}
    (out / "tune_result.json").write_text(json.dumps(numbers, indent=2, default=float) + "\n")
    md = [f"# tuning {setup.scenario.path}", "",
          f"- {result.trials} candidates ({result.failed} failed), each over "
          f"{setup.variants if setup.varies else 1} variant(s), {setup.statistic} of them",
          f"- objectives: {', '.join(f'`{x}`' for x in labels)}; the study: study.db "
          f"(`optuna-dashboard sqlite:///{out / 'study.db'}`)", "",
          "## shipped against tuned, on held-out variants", "",
          "| | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels)]
    for name, vals in (("shipped", result.shipped), ("tuned", result.tuned)):
        md.append(f"| {name} | " + " | ".join("failed" if vals is None else f"{v:.6g}"
                                              for v in (vals or [None] * len(labels))) + " |")
    md += ["", "## the best candidates", "", "| trial | " + " | ".join(labels) + " | values |",
           "|---|" + "---|" * (len(labels) + 1)]
    md += [f"| {t.number} | " + " | ".join(f"{v:.6g}" for v in t.values) + " | "
           + ", ".join(f"{k} = {v:.5g}" for k, v in t.params.items()) + " |" for t in done[:10]]
    if failures:
        md += ["", f"## failed candidates ({len(failures)}), the first reasons", ""]
        md += [f"- {why}" for why in failures[:5]]
    md += ["", f"tuned.yaml: {result.values}", ""]
    md += [f"![{f.stem}]({f.name})" for f in figures]
    (out / "tune.md").write_text("\n".join(md) + "\n")
    return out / "tune.md"
