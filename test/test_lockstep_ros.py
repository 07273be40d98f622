"""A lockstep ROS run (nodes in-process, EventsExecutor) equals the offline run."""
from __future__ import annotations

import numpy as np
import pytest

from robotctl_ros.nodes.inprocess import run_lockstep
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario


@pytest.mark.parametrize("name", ["scara_rbfnn_fsmc", "scara_smc", "planar_ismc_perturbed",
                                  "planar_afismc_perturbed"])
def test_lockstep_equals_offline(scenario_file, tmp_path, name):
    """max |Δq| ≤ 1e-9 over 2 s at 1 kHz (in practice the runs are bit-identical)."""
    scen = load_scenario(scenario_file(name))
    offline = simulate(scen, 2.0)
    ros = run_lockstep(scen, tmp_path / "bag", 2.0, timeout_s=60.0)
    assert ros.t.size == offline.t.size == 2000
    np.testing.assert_array_equal(ros.t, offline.t)
    assert np.abs(ros.q - offline.q).max() <= 1e-9
    assert np.abs(ros.dq - offline.dq).max() <= 1e-9
    assert np.abs(ros.u - offline.u).max() <= 1e-9
    assert np.abs(ros.signals - offline.signals).max() <= 1e-9
    np.testing.assert_array_equal(ros.qd, offline.qd)
