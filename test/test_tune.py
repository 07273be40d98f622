"""``robotctl tune``: the tuned gains beat the shipped ones on held-out variants of the plant
(sign-SMC on the SCARA, PD + gravity on the UR5e), the tuned scenario runs over ROS in lockstep
as offline, a stopped study resumes, the same study on a Dask scheduler picks the same
candidate, and bad input is refused in one line."""
from __future__ import annotations

import json

import pytest

from conftest import CONFIG, assert_records_equal
from robotctl_ros.bag.reader import record_from_bag
from robotctl_ros.cli import main
from robotctl_ros.nodes.inprocess import run_lockstep
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario
from robotctl_ros.sweep.plan import parse_vary
from robotctl_ros.tune.commands import setup_of, tune

pytestmark = pytest.mark.compile_heavy

SCARA = (CONFIG / "scara_smc.yaml", ["law.lam[*]=0.5:30:log", "law.k[*]=5:200:log"],
         ["window.rms_error:max + 1e-4*window.total_variation_per_s:sum"],
         ["plant_sim.plant.model.m=scale(0.8,1.2)"])
UR5E = (CONFIG / "ur5e_pd_gravity.yaml", ["law.kp[*]=50:5000:log", "law.kd[*]=5:500:log"],
        ["window.rms_error:max"], ["plant_sim.plant.model.armature=scale(0.5,1.5)"])


def _setup(case, duration=4.0, variants=4, seed=0):
    path, vary, objectives, robust = case
    return setup_of(load_scenario(path), vary, objectives, [parse_vary(v) for v in robust],
                    variants, "worst", duration, 0.05, seed)


@pytest.mark.parametrize("case", [SCARA, UR5E], ids=["scara_smc", "ur5e_pd_gravity"])
def test_the_tuned_gains_beat_the_shipped_ones_on_held_out_variants(tmp_path, case):
    result = tune(_setup(case), tmp_path, trials=48, batch=8, held_out=8)
    assert result.tuned is not None, "the tuned gains fail on a held-out variant"
    assert result.shipped is None or result.tuned[0] < result.shipped[0], result
    tuned = load_scenario(tmp_path / "tuned.yaml")
    for key, value in result.values.items():
        assert tuned.nodes["controller"][key] == pytest.approx(value)
    assert (tmp_path / "tune.md").read_text().count("| shipped |") == 1
    assert (tmp_path / "convergence.png").is_file()


def test_the_tuned_scenario_over_ros_in_lockstep_equals_its_offline_run(tmp_path):
    tune(_setup(SCARA), tmp_path / "study", trials=8, batch=8, held_out=2)
    tuned = load_scenario(tmp_path / "study" / "tuned.yaml")
    bag = run_lockstep(tuned, tmp_path / "ros", 0.5)
    assert_records_equal(simulate(tuned, 0.5), record_from_bag(bag))


def test_a_stopped_study_resumes_and_two_objectives_give_a_front(tmp_path):
    setup = _setup(SCARA)
    tune(setup, tmp_path, trials=8, batch=8, held_out=2)
    first = json.loads((tmp_path / "tune_result.json").read_text())["trials"]
    tune(setup, tmp_path, trials=16, batch=8, held_out=2)
    assert first == 8 and json.loads((tmp_path / "tune_result.json").read_text())["trials"] == 16
    two = _setup((SCARA[0], SCARA[1], ["window.rms_error:max",
                                       "window.total_variation_per_s:sum"], SCARA[3]))
    tune(two, tmp_path / "two", trials=16, batch=8, held_out=2)
    assert (tmp_path / "two" / "pareto.png").is_file()


def test_on_a_dask_scheduler_the_study_picks_the_same_candidate(tmp_path):
    from distributed import Client, LocalCluster
    setup = _setup(SCARA, duration=3.5)
    local = tune(setup, tmp_path / "local", trials=16, batch=8, held_out=2)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        remote = tune(setup, tmp_path / "dask", trials=16, batch=8, held_out=2,
                      scheduler=client)
    assert remote.values == local.values and remote.tuned == local.tuned


@pytest.mark.parametrize("args, said", [
    (["--vary", "law.gain=1:2"], "the controller has no 'law.gain'"),
    (["--vary", "law.kind=1:2"], "'law.kind' cannot change while the controller runs"),
    (["--vary", "law.k[*]=5:5"], "empty range [5, 5]"),
    (["--vary", "law.k=0:5:log"], "a log scale needs LOW > 0"),
    (["--vary", "law.k[7]=1:5"], "'law.k' has 3 entries"),
    (["--vary", "law.k=1:5", "--objective", "window.no_such"], "no metric 'window.no_such'"),
    (["--vary", "law.k=1:5", "--objective", "a", "--objective", "b", "--objective", "c"],
     "--objective: one or two, got 3"),
])
def test_bad_input_is_refused_in_one_line(tmp_path, capsys, args, said):
    argv = ["tune", str(CONFIG / "scara_smc.yaml"), "--out", str(tmp_path / "t"),
            "--duration", "0.5", *args]
    if "--objective" not in args:
        argv += ["--objective", "window.rms_error:max"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and said in err[0], err
