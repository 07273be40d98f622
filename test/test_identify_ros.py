"""The same identification from a realtime run over topics: the recorder's bag of the
excitation (the plant, the controller and the recorder each a process, the plant's
joint_states through its ring) identifies the plant, as the offline run's bag does, to well
inside what any use of the model would notice."""
from __future__ import annotations

import json

import pytest
from test_identify import Arm, _record

from robotctl_ros.cli import main

DURATION_S = 12.0


@pytest.mark.wallclock
def test_a_realtime_runs_bag_identifies_the_arm_as_the_offline_one_does(tmp_path, capsys):
    arm = Arm("panda", tmp_path)
    offline = arm.identify(_record(arm.excitation, tmp_path / "offline", DURATION_S),
                           tmp_path / "offline_id", cutoff_hz=200.0)
    code = main(["run", str(tmp_path / "excite.yaml"), "--mode", "realtime", "--duration",
                 str(DURATION_S), "--out", str(tmp_path / "rt")])
    assert code == 0, capsys.readouterr().err[-2000:]
    realtime = arm.identify(tmp_path / "rt" / "bag", tmp_path / "rt_id", cutoff_hz=200.0)
    numbers = json.loads((tmp_path / "rt_id" / "identification.json").read_text())
    assert max(numbers["fit"]["relative"]) < 1e-3, numbers["fit"]
    # measured: offline 6.5e-7, realtime 4.0e-5 (the realtime plant's skipped deadlines cut
    # the record into stretches, each losing its filter's edges)
    assert arm.error(offline) < 1e-6 and arm.error(realtime) < 1e-4, \
        (arm.error(realtime), arm.error(offline))
