"""Mamdani tuners of the AFISMC (seed 001, 3.2.2): partitions, every rule on a crisp input,
continuity of the defuzzified output."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import CONFIG
from robotctl_ros.blocks.mamdani import Mamdani, TriangularSets
from robotctl_ros.scenario import load_scenario

LAW = load_scenario(CONFIG / "planar_afismc.yaml").controller().law
P = LAW.params
E_CENTRES = np.array(P.gain_input_centres)
OUT = np.array(P.gain_output_centres)
HW = P.gain_output_half_width


def centroid_of_set(k: int, centres: np.ndarray, hw: float) -> float:
    """Centroid of output set k alone over the universe sampled at the tuner's 401 points
    (docs/models/scara_and_planar.md B.3; edge sets lose their outer half: 0.0825 for Z on [0,
    1])."""
    y = np.linspace(centres[0], centres[-1], 401)
    mu = np.maximum(0.0, 1.0 - np.abs(y - centres[k]) / hw)
    return float((mu * y).sum() / mu.sum())


@pytest.mark.parametrize("centres, hw", [(P.gain_input_centres, P.gain_input_half_width),
                                         (P.ks_centres, P.ks_half_width)])
def test_sets_partition_the_universe(centres, hw):
    sets = TriangularSets(centres, hw)
    x = np.linspace(-0.02, 0.02, 4001)  # beyond the universe too (clipped)
    mu = sets(x)
    np.testing.assert_allclose(mu.sum(axis=1), 1.0, atol=1e-12)
    assert (np.count_nonzero(mu > 0, axis=1) <= 2).all()
    np.testing.assert_allclose(sets(np.array(centres)), np.eye(len(centres)), atol=1e-12)


@pytest.mark.parametrize("table, tuner", [("kp_rules", "kp_tuner"), ("ki_rules", "ki_tuner")])
def test_every_gain_rule_on_crisp_inputs(table, tuner):
    """At e = centre_j, ė = centre_i only rule (i, j) fires: y is its output set's centroid."""
    rules = np.reshape(getattr(P, table), (5, 5))
    fuzzy = getattr(LAW, tuner)
    for i, de in enumerate(E_CENTRES):
        for j, e in enumerate(E_CENTRES):
            y = fuzzy(np.array([de]), np.array([e]))[0]
            assert y == pytest.approx(centroid_of_set(rules[i, j], OUT, HW), abs=1e-6), (i, j)
    # named entries of the printed tables: (ė Z, e Z) -> PM for both (the ISMC midpoint)
    kp, ki = LAW.gains(np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(kp, 20.0, atol=1e-9)
    np.testing.assert_allclose(ki, 100.0, atol=1e-9)


def test_every_ks_rule_on_crisp_inputs():
    centres = np.array(P.ks_centres)
    for k, s in enumerate(centres):
        y = LAW.ks_tuner(np.array([s]))[0]
        assert y == pytest.approx(centroid_of_set(P.ks_rules[k], centres, P.ks_half_width),
                                  abs=1e-7)
    # docs/models/scara_and_planar.md B.3: y(±0.002) = ±0.00194, y(±0.005) = ±0.005, y(±0.01) =
    # ±0.00891
    y = LAW.ks_tuner(np.array([0.002, -0.005, 0.01]))
    np.testing.assert_allclose(y, [0.00194, -0.005, 0.00891], atol=1e-5)


@pytest.mark.parametrize("which", ["kp_tuner", "ki_tuner", "ks_tuner"])
def test_outputs_continuous_across_set_boundaries(which):
    fuzzy = getattr(LAW, which)
    x = np.linspace(-0.0125, 0.0125, 5001)
    if which == "ks_tuner":
        y = fuzzy(x)
        assert np.abs(np.diff(y)).max() < 2e-5  # no jump: step 5e-6 in s
        np.testing.assert_allclose(y, -y[::-1], atol=1e-12)  # odd
    else:
        for other in (-0.01, -0.0025, 0.0, 0.004):
            y1 = fuzzy(x, np.full_like(x, other))
            y2 = fuzzy(np.full_like(x, other), x)
            assert np.abs(np.diff(y1)).max() < 0.01 and np.abs(np.diff(y2)).max() < 0.01


@pytest.mark.parametrize("kwargs, problem", [
    (dict(centres=[0.0], half_width=1.0), "at least two increasing"),
    (dict(centres=[0.0, 1.0], half_width=0.0), "half_width must be > 0"),
])
def test_bad_sets(kwargs, problem):
    with pytest.raises(ValueError, match=problem):
        TriangularSets(kwargs["centres"], kwargs["half_width"])


def test_bad_rule_tables():
    sets = TriangularSets([-1.0, 0.0, 1.0], 1.0)
    with pytest.raises(ValueError, match=r"rule table must have shape \(3,\)"):
        Mamdani([sets], [0, 1], sets)
    with pytest.raises(ValueError, match="must index the 3 output sets"):
        Mamdani([sets], [0, 1, 5], sets)
