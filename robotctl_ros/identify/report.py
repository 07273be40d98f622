"""identification.md and its figures: measured against predicted torque per joint (the fitting
run, and a held-out one), the base parameters with their standard errors beside the URDF's,
the condition number; ``identification.json`` the same figures as numbers."""
from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def torque_errors(samples, predicted: np.ndarray, min_speed: float) -> dict[str, list[float]]:
    """Per joint, over its rows in motion (|q̇| >= min_speed: where the friction model holds),
    the measured torque's RMS, the prediction error's RMS, their ratio."""
    moving = np.abs(samples.dq) >= min_speed
    count = np.maximum(moving.sum(axis=0), 1)
    rms = np.sqrt(np.sum(np.where(moving, samples.tau, 0.0) ** 2, axis=0) / count)
    err = np.sqrt(np.sum(np.where(moving, samples.tau - predicted, 0.0) ** 2, axis=0) / count)
    return {"torque_rms": rms.tolist(), "error_rms": err.tolist(),
            "relative": (err / np.maximum(rms, 1e-300)).tolist()}


def _figure(samples, predicted, joints, path: Path, title: str) -> Path:
    n = len(joints)
    fig, axes = plt.subplots(n, 1, figsize=(8, 1.6 * n), sharex=True, squeeze=False)
    for i, ax in enumerate(axes[:, 0]):
        ax.plot(samples.t, samples.tau[:, i], lw=0.8, label="measured")
        ax.plot(samples.t, predicted[:, i], "--", lw=0.8, label="predicted")
        ax.set_ylabel(joints[i], fontsize="small")
    axes[0, 0].legend(loc="upper right", fontsize="small")
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def write_report(result, out: Path, regressor, bag: Path) -> Path:
    """identification.md, identification.json and the torque figures into ``out``."""
    joints, fit, base = regressor.joint_names, result.fit, result.base
    numbers = {"bag": str(bag), "torque_from": result.samples.source,
               "samples": int(result.samples.t.size), "base_parameters": base.size,
               "condition_number": fit.cond,
               "beta": fit.beta.tolist(), "std": fit.std.tolist(),
               "beta_identified_urdf": result.base.beta(result.theta).tolist(),
               "beta_input_urdf": result.beta_nominal.tolist(),
               "expressions": base.expressions()}
    for key, pred in zip(("fit", "fit_identified_urdf"), result.predicted, strict=True):
        numbers[key] = torque_errors(result.samples, pred, result.min_speed)
    figures = [_figure(result.samples, result.predicted[0], joints, out / "torque_fit.png",
                       "torque: the fitting run")]
    if result.held_out is not None:
        samples, *preds = result.held_out
        for key, pred in zip(("held_out", "held_out_identified_urdf"), preds, strict=True):
            numbers[key] = torque_errors(samples, pred, result.min_speed)
        figures.append(_figure(samples, preds[0], joints, out / "torque_held_out.png",
                               "torque: the held-out run"))
    (out / "identification.json").write_text(json.dumps(numbers, indent=2) + "\n")
    md = [f"# identification of {bag}", "",
          f"- torque from: {numbers['torque_from']}; {numbers['samples']} samples",
          f"- {base.size} base parameters; condition number of the weighted base regressor: "
          f"{fit.cond:.4g}", ""]
    md += _torque_table(numbers, joints)
    md += ["", "The base parameters: the weighted least-squares estimate with its standard "
           "error; the identified URDF's (physically consistent, the closest to the data); the "
           "input URDF's.", "",
           "| base parameter | estimate | std. error | rel. | identified URDF | input URDF |",
           "|---|---|---|---|---|---|"]
    for expr, b, s, phys, nom in zip(base.expressions(), fit.beta, fit.std,
                                     numbers["beta_identified_urdf"], result.beta_nominal,
                                     strict=True):
        rel = f"{100 * s / abs(b):.2g} %" if b else "-"
        md.append(f"| {expr} | {b:.6g} | {s:.3g} | {rel} | {phys:.6g} | {nom:.6g} |")
    md += [""] + [f"![{f.stem}]({f.name})" for f in figures]
    (out / "identification.md").write_text("\n".join(md) + "\n")
    return out / "identification.md"


def _torque_table(numbers: dict, joints) -> list[str]:
    names = {"fit": "fitting run, estimate", "fit_identified_urdf": "fitting run, identified "
             "URDF", "held_out": "held-out run, estimate",
             "held_out_identified_urdf": "held-out run, identified URDF"}
    rows = [(text, numbers[key]) for key, text in names.items() if key in numbers]
    md = ["| torque error RMS / torque RMS (in motion) | " + " | ".join(joints) + " |",
          "|---|" + "---|" * len(joints)]
    md += [f"| {name} | " + " | ".join(f"{100 * r:.3g} %" for r in e["relative"]) + " |"
           for name, e in rows]
    return md
