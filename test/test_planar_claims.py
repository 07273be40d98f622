"""Seed 001's stated properties (docs/models/scara_and_planar.md B.4, B-C1..B-C5) for ISMC and
AFISMC, measured on the nominal and the perturbed arm (+20 % mass, +10 % inertia, friction,
0.5 sin 2t), each with and without a (0.05, -0.05, 0.05) rad initial offset. 10 s runs at 1 kHz
(as the reconstruction); metrics on t ≥ 1 s.
The thresholds are the reconstruction's; none was tuned to make a comparison pass."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import CONFIG
from parallel import simulate_all
from robotctl_ros.analysis.metrics import total_variation
from robotctl_ros.scenario import load_scenario, with_overrides

pytestmark = pytest.mark.claims

OFFSET = np.array([0.05, -0.05, 0.05])
CASES = [(law, plant, off) for law in ("ismc", "afismc", "ctc")
         for plant in ("nominal", "perturbed") for off in (False, True)]


def scenario(law, plant, offset):
    name = "ismc" if law == "ctc" else law
    scen = load_scenario(CONFIG / f"planar_{name}{'_perturbed' if plant == 'perturbed' else ''}"
                                  ".yaml")
    if law == "ctc":  # the computed-torque part alone: K_s = 0
        scen = with_overrides(scen, "controller", {"law.ks": [0.0, 0.0, 0.0]})
    if offset:
        q0 = np.array(scen.nodes["plant_sim"]["plant.q0"]) + OFFSET
        scen = with_overrides(scen, "plant_sim", {"plant.q0": q0.tolist()})
    return scen


@pytest.fixture(scope="module")
def runs():
    out = {}
    records = simulate_all({case: (scenario(*case), 10.0) for case in CASES})
    for case in CASES:
        rec = records[case]
        win = rec.t >= 1.0
        sig = {g: np.array([rec.signal(f"{g}.{j}") for j in rec.joint_names]).T
               for g in ("s", "Kp", "Ki", "tau_1")}
        out[case] = dict(
            rms=np.sqrt(np.mean(rec.error[win] ** 2, axis=0)),
            tv=total_variation(rec.u[win]) / (rec.t[-1] - 1.0),
            s0=sig["s"][0], s_max=np.abs(sig["s"]).max(axis=0), kp=sig["Kp"], ki=sig["Ki"],
            tau1=sig["tau_1"][win])
    print("\nlaw     plant      offset  RMS e (t >= 1 s)                 max|s|     TV(u)/s"
          "                  K_p range")
    for (law, plant, off), r in out.items():
        print(f"{law:7s} {plant:10s} {off!s:6s}  {np.array2string(r['rms'], precision=2)}  "
              f"{r['s_max'].max():.2g}  {np.array2string(r['tv'], precision=3)}  "
              f"{r['kp'].min():.2f}-{r['kp'].max():.2f}")
    return out


def test_b_c1_sliding_from_t0(runs):
    for case, r in runs.items():
        assert np.abs(r["s0"]).max() <= 1e-12, case


@pytest.mark.parametrize("law", ["ismc", "afismc"])
@pytest.mark.parametrize("offset", [False, True])
def test_b_c2_matched_perturbation_rejected(runs, law, offset):
    r, ctc = runs[(law, "perturbed", offset)], runs[("ctc", "perturbed", offset)]
    assert r["rms"].max() <= 1e-3
    assert np.all(r["rms"] <= ctc["rms"] / 50)


@pytest.mark.parametrize("plant", ["nominal", "perturbed"])
def test_b_c3_saturation_keeps_ismc_chattering_free(runs, plant):
    assert np.all(runs[("ismc", plant, False)]["tv"] <=
                  2 * runs[("ctc", plant, False)]["tv"] + 1e-3)


def test_afismc_switching_tuner_adds_a_small_limit_cycle(runs):
    """Measured, not claimed by the paper: the Mamdani K_s map is not smooth at s = 0, and on
    the nominal arm its τ_1 oscillates around zero (~200 sign changes/s) where ISMC's linear
    boundary layer does not, so B-C3 fails for AFISMC on some joint; the cycle is tiny."""
    r, ctc = runs[("afismc", "nominal", False)], runs[("ctc", "nominal", False)]
    assert np.any(r["tv"] > 2 * ctc["tv"] + 1e-3)
    assert np.abs(r["tau1"]).max() <= 0.05  # N·m
    crossings = np.count_nonzero(np.diff(np.sign(r["tau1"]), axis=0), axis=0) / 9.0
    ismc = runs[("ismc", "nominal", False)]["tau1"]
    assert crossings.max() > 50 > np.count_nonzero(np.diff(np.sign(ismc), axis=0), axis=0).max()


@pytest.mark.parametrize("law", ["ismc", "afismc"])
@pytest.mark.parametrize("plant", ["nominal", "perturbed"])
def test_b_c4_surface_kept_in_the_tuner_universe(runs, law, plant):
    for offset in (False, True):
        assert runs[(law, plant, offset)]["s_max"].max() <= 0.01


@pytest.mark.parametrize("offset", [False, True])
def test_b_c5_afismc_tracks_as_accurately_as_ismc(runs, offset):
    a, i = runs[("afismc", "perturbed", offset)], runs[("ismc", "perturbed", offset)]
    assert np.all(a["rms"] <= 1.5 * i["rms"])
    assert a["kp"].min() >= 10 and a["kp"].max() <= 30
    assert a["ki"].min() >= 50 and a["ki"].max() <= 150
    assert a["kp"].max() - a["kp"].min() > 1.0  # the gains do adapt
