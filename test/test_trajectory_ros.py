"""Trajectories sent over ROS to the controller's ``~/joint_trajectory`` (``robotctl
send-trajectory``'s publisher): in lockstep, sent mid-run, they give the offline run that lists
them bit for bit (a replacement of a subset of joints included), bad ones are refused while
the run goes on; in realtime over topics the UR5e follows what it is sent."""
from __future__ import annotations

import json
import threading

import numpy as np
import pytest
import yaml

from conftest import CONFIG, assert_records_equal
from robotctl_ros.bag.reader import read_topics, record_from_bag, time_origin_ns
from robotctl_ros.cli import main
from robotctl_ros.nodes.inprocess import run_lockstep
from robotctl_ros.nodes.send_trajectory import send, targets
from robotctl_ros.reference.joint_trajectory import load, make_message
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import Scenario, load_scenario, with_overrides

PANDA = [f"panda_joint{i}" for i in range(1, 8)]


def _stamped(tmp_path, name: str, doc: dict, stamp_s: float):
    path = tmp_path / name
    path.write_text(yaml.safe_dump({**doc, "stamp_s": stamp_s}))
    return path


def _diagnostic(bag, key: str) -> str:
    values = [kv.value for m in read_topics(bag)["/diagnostics"] for s in m.status
              for kv in s.values if kv.key == key]
    return values[-1]


@pytest.mark.compile_heavy
def test_trajectories_sent_mid_run_in_lockstep_equal_the_offline_run_that_lists_them(
        tmp_path, scenario_file):
    """Sent at 20 % and 40 % of a 3 s run: the Panda's reach stamped 1.0 s, then at 2.0 s a
    replacement that moves joints 1 and 2 only (the others hold); between them three bad
    trajectories, each refused while the run goes on."""
    reach = yaml.safe_load((CONFIG.parent / "robotctl_ros/trajectories/panda_reach.yaml")
                           .read_text())
    part = {"joint_names": PANDA[:2], "points": [
        {"time_from_start": 0.6, "positions": [0.4, -0.6], "velocities": [0.0, 0.0]}]}
    files = [_stamped(tmp_path, "reach.yaml", reach, 1.0),
             _stamped(tmp_path, "part.yaml", part, 2.0)]
    bad = [make_message(0, ["elbow"], [1.0], [[0.0]], [[]], [[]]),          # unknown joint
           make_message(0, PANDA[:1], [1.0], [[9.0]], [[]], [[]])]          # beyond a limit
    base = load_scenario(scenario_file("panda_trajectory_computed_torque"))
    ros = with_overrides(base, "controller", {"reference.send_at_s": [],
                                              "reference.send_files": []})
    plan = {600: [load(files[0]), *bad], 1200: [load(files[1])]}

    def progress(k, n):
        for at in [a for a in plan if k >= a]:
            for msg in plan.pop(at):
                send(msg, timeout_s=10.0)
    bag = run_lockstep(ros, tmp_path / "ros", 3.0, progress=progress)
    assert not plan
    listed = with_overrides(base, "controller", {
        "reference.send_at_s": [0.7, 1.3], "reference.send_files": [str(f) for f in files]})
    offline = simulate(listed, 3.0)
    rec = record_from_bag(bag)
    assert_records_equal(offline, rec)
    assert _diagnostic(bag, "trajectories_received") == "4"
    assert _diagnostic(bag, "trajectories_refused") == "2"
    last = _diagnostic(bag, "last_trajectory_refusal")
    assert "outside the soft limits" in last or "is not one of the controller's joints" in last
    k = round(2.6 / 1e-3)                    # the replacement's point, reached
    assert np.allclose(rec.qd[k, :2], [0.4, -0.6])
    held = rec.qd[round(2.0 / 1e-3), 2:]
    assert np.allclose(rec.qd[k:, 2:], held, atol=1e-9)     # the others hold
    taken = read_topics(bag)["/controller/trajectory"]
    assert [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in taken] == [1.0, 2.0]


def test_send_trajectory_says_what_is_wrong_with_its_arguments(tmp_path, capsys):
    assert main(["send-trajectory"]) == 2
    assert "give a FILE, or --joints and --point" in capsys.readouterr().err
    assert main(["send-trajectory", "--joints", "a", "--point", "1.0"]) == 2
    assert "--point '1.0' (#1): expected T:Q1,Q2" in capsys.readouterr().err
    (tmp_path / "t.yaml").write_text("joint_names: [a]\npoints: [{time_from_start: 1}]\n")
    assert main(["send-trajectory", str(tmp_path / "t.yaml")]) == 2
    assert "points[0]: expected time_from_start and positions" in capsys.readouterr().err
    assert main(["send-trajectory", "--joints", "a", "--point", "1:0", "--timeout", "0.3",
                 "--controller", "/nobody"]) == 1
    assert "/nobody/joint_trajectory: no subscriber within 0.3 s" in capsys.readouterr().err


def _ur5e_following(tmp_path) -> Scenario:
    scen = load_scenario(CONFIG / "ur5e_computed_torque.yaml")
    nodes = {node: dict(flat) for node, flat in scen.nodes.items()}
    ctrl = nodes["controller"]
    for key in [k for k in ctrl if k.startswith("reference.")]:
        del ctrl[key]
    ctrl["reference.kind"] = "trajectory"
    # (a host stall of a third of a second must not make the plant's watchdog drop the arm:
    # what this test checks is the following, the watchdog has its own tests)
    nodes["plant_sim"]["command_timeout_s"] = 1.0
    return Scenario(scen.path, nodes, scen.run)


@pytest.mark.wallclock
def test_realtime_over_topics_the_ur5e_follows_a_sent_trajectory(tmp_path, capsys):
    names = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
             "wrist_2_joint", "wrist_3_joint"]
    target = [0.5, -1.3, 1.4, -1.6, -1.4, 0.3]
    path = _ur5e_following(tmp_path).write_params_file(tmp_path / "ur5e.yaml")
    sent: list = []
    sender = threading.Thread(target=lambda: sent.append(send(
        targets(names, ["1.0:" + ",".join(map(str, target))]), timeout_s=30.0)))
    sender.start()
    code = main(["run", str(path), "--mode", "realtime", "--duration", "4", "--out",
                 str(tmp_path / "run")])
    sender.join(timeout=35.0)
    assert code == 0, capsys.readouterr().err[-2000:]
    assert sent == ["/controller/joint_trajectory"]
    bag = tmp_path / "run" / "bag"
    rec = record_from_bag(bag)
    topics = read_topics(bag)
    taken = topics["/controller/trajectory"]
    assert len(taken) == 1
    stamp = taken[0].header.stamp.sec * 1_000_000_000 + taken[0].header.stamp.nanosec
    start = (stamp - time_origin_ns(topics)) * 1e-9
    assert start < 2.4, "sent too late to check the tracking"
    after = rec.t >= start + 1.0
    assert np.allclose(rec.qd[after], target, atol=1e-9)           # reached, then held
    settled = rec.t >= start + 1.5     # (positions only: linear, the velocity steps at 1 s)
    assert np.abs(rec.q[settled] - target).max() < 2e-3
    moving = rec.t >= start
    assert np.abs(rec.q[moving] - rec.qd[moving]).max() < 0.1   # (positions only: the
    #   desired velocity steps at the points; measured 0.03-0.055 rad on this host)
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert info["status"] == "ok"
