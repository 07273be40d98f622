"""``robotctl excite`` and ``robotctl identify``: record -> identify -> control with the
identified model (docs/identification.md)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robotctl_ros.errors import UsageError
from robotctl_ros.identify.base import BaseParameters
from robotctl_ros.identify.data import DataError, Samples, prepare, read_record
from robotctl_ros.identify.excitation import Limits, design
from robotctl_ros.identify.fit import Fit, physical_full, weighted_fit
from robotctl_ros.identify.output import identified_urdf, nominal_section, write_nominal
from robotctl_ros.identify.regressor import ChainRegressor
from robotctl_ros.models.urdf import UrdfModel, UrdfModelParams
from robotctl_ros.scenario import CONTROLLER_NODE, PLANT_NODE, RUN_NODE, Scenario, validate

#: a fit whose weighted base regressor is worse conditioned than this identifies nothing
MAX_COND = 1e7


def _finite_range(lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The positions random states are drawn from: the limits, ±π where a joint has none."""
    return np.where(np.isfinite(lower), lower, -np.pi), np.where(np.isfinite(upper), upper, np.pi)


def _nominal_model(scenario: Scenario) -> UrdfModel:
    model = scenario.controller().model
    if not isinstance(model, UrdfModel):
        raise UsageError(f"{scenario.path}: the controller's nominal model is "
                         f"'{getattr(model, 'kind', None)}': excitation design needs a "
                         f"nominal.kind: urdf")
    return model


def excite(scenario: Scenario, out: Path, period_s: float, periods: int, harmonics: int,
           max_acceleration: float, iterations: int = 150) -> float:
    """``scenario`` with its reference replaced by an excitation designed for its nominal
    model (centred on the plant's q0, inside the controller's limits), run for ``periods``
    periods, written to ``out``; the condition number reached."""
    model = _nominal_model(scenario)
    regressor = ChainRegressor.of(model)
    loop = scenario.controller()
    lim = loop.params.limits
    c = model.chain
    lower = np.array(lim.position_lower or c.lower, float) + lim.position_margin
    upper = np.array(lim.position_upper or c.upper, float) - lim.position_margin
    q0 = np.array(scenario.nodes[PLANT_NODE].get("plant.q0", (lower + upper) / 2), float)
    reach = 0.9 * np.minimum(q0 - lower, upper - q0)
    if np.any(reach <= 0):
        raise UsageError(f"plant_sim.plant.q0 {q0.tolist()} is at or beyond the position "
                         f"limits [{lower.tolist()}, {upper.tolist()}]")
    velocity = 0.8 * np.array(lim.velocity or np.where(np.isfinite(c.velocity), c.velocity,
                                                       2.0), float)
    limits = Limits(q0, np.minimum(reach, np.pi), velocity,
                    np.full(model.n, max_acceleration))
    base = BaseParameters.of(regressor, _finite_range(lower, upper))
    ex = design(regressor, base, limits, period_s, harmonics, iterations=iterations)
    nodes = {name: dict(flat) for name, flat in scenario.nodes.items()}
    ctrl = nodes[CONTROLLER_NODE]
    for key in [k for k in ctrl if k.startswith("reference.")]:
        del ctrl[key]
    ctrl.update({"reference.kind": "fourier", "reference.omega_f": ex.omega_f,
                 "reference.offset": q0.tolist(), "reference.a": ex.a.ravel().tolist(),
                 "reference.b": ex.b.ravel().tolist()})
    nodes.setdefault(RUN_NODE, {})["duration_s"] = periods * period_s
    nodes[PLANT_NODE]["plant.q0"] = q0.tolist()
    validate(out, nodes).write_params_file(out)
    return ex.cond


@dataclass(frozen=True)
class Identified:
    """What :func:`identify` found (its files are in the output directory)."""

    fit: Fit
    base: BaseParameters
    theta: np.ndarray           # the full parameters written
    beta_nominal: np.ndarray    # the URDF's base parameters
    samples: Samples
    predicted: tuple[np.ndarray, np.ndarray]   # τ̂ on the fitting samples: β̂'s, the URDF's
    held_out: tuple[Samples, np.ndarray, np.ndarray] | None    # (samples, the same two)
    min_speed: float            # rows of a joint slower than this [rad/s] are not fitted


def identify(bag: Path, urdf: str, root: str, tip: str, out: Path, cutoff_hz: float = 10.0,
             min_speed: float = 0.05, held_out: Path | None = None,
             gravity=(0.0, 0.0, -9.81), slope: float = 0.01,
             scenario: Scenario | None = None) -> Identified:
    """Identify the base parameters and friction of the URDF's chain from ``bag``
    (unconstrained weighted least squares, with standard errors), and the physically
    consistent parameters that fit the data best (what a URDF can hold); the identified
    URDF, the nominal section (and with ``scenario``, that scenario with it) and the report
    into ``out``."""
    model = UrdfModel(UrdfModelParams(urdf=urdf, root_link=root, tip_link=tip,
                                      gravity=tuple(gravity)))
    regressor = ChainRegressor.of(model)
    c = model.chain
    base = BaseParameters.of(regressor, _finite_range(c.lower, c.upper))
    def base_rows(q, dq, ddq):
        return base.columns(regressor.rows(q, dq, ddq))
    samples, Yb = prepare(read_record(bag, model.joint_names), cutoff_hz, base_rows)
    rows = np.abs(samples.dq) >= min_speed      # (Coulomb's model fails near rest)
    _check_excited(Yb, rows, base)
    fit = weighted_fit(Yb, samples.tau, rows)
    theta_nom = regressor.parameters(model)
    theta = physical_full(base, fit, theta_nom, model.n)
    beta_urdf = base.beta(theta)
    test = None
    if held_out is not None:
        other, Yo = prepare(read_record(held_out, model.joint_names), cutoff_hz, base_rows)
        test = (other, Yo @ fit.beta, Yo @ beta_urdf)
    result = Identified(fit, base, theta, base.beta(theta_nom), samples,
                        (Yb @ fit.beta, Yb @ beta_urdf), test, min_speed)
    _write(result, out, model, regressor, bag, slope, scenario)
    return result


def _check_excited(Yb: np.ndarray, rows: np.ndarray, base: BaseParameters) -> None:
    N, n, r = Yb.shape
    if rows.sum() < 10 * r:
        raise DataError(f"{int(rows.sum())} rows (of {N} samples, {n} joints, moving) for {r} "
                        f"base parameters: record at least {-(-10 * r // n)} samples of "
                        f"motion (an excitation run: robotctl excite)")
    A = Yb[rows]
    norm = np.linalg.norm(A, axis=0)
    s = np.linalg.svd(A / np.maximum(norm, 1e-300), compute_uv=False)
    if norm.min() == 0 or s[-1] < s[0] / MAX_COND:
        weakest = base.names[base.independent[int(np.argmin(norm))]]
        raise DataError(f"the record moves too little to identify {r} base parameters "
                        f"(condition {s[0] / max(s[-1], 1e-300):.3g}; least excited: "
                        f"{weakest}): record an excitation trajectory (robotctl excite)")


def _write(result: Identified, out: Path, model: UrdfModel, regressor: ChainRegressor,
           bag: Path, slope: float, scenario: Scenario | None) -> None:
    from robotctl_ros.identify.report import write_report
    out.mkdir(parents=True, exist_ok=True)
    urdf = out / "identified.urdf"
    urdf.write_text(identified_urdf(model.chain.urdf_text, regressor.body_names,
                                    model.joint_names, result.theta))
    section = nominal_section(urdf, model.p.root_link, model.p.tip_link, result.theta,
                              model.n, model.p.gravity, slope)
    write_nominal(out / "nominal.yaml", section, str(bag))
    if scenario is not None:
        nodes = {name: dict(flat) for name, flat in scenario.nodes.items()}
        ctrl = nodes[CONTROLLER_NODE]
        for key in [k for k in ctrl if k.startswith("nominal.")]:
            del ctrl[key]
        ctrl.update(section)
        validate(out / "scenario.yaml", nodes).write_params_file(out / "scenario.yaml")
    write_report(result, out, regressor, bag)
