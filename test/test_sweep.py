"""Robustness sweeps: the plan (parsing, reproducible values), refusals up front, the table
(failed runs as rows, resume, bit-identical locally and on a Dask cluster), the report."""
from __future__ import annotations

import json
import math

import numpy as np
import pyarrow.parquet as pq
import pytest

from conftest import CONFIG
from robotctl_ros.cli import main
from robotctl_ros.compiled import unsupported
from robotctl_ros.params import ParameterError
from robotctl_ros.scenario import load_scenario, with_values
from robotctl_ros.sweep.engine import Progress, run_sweep
from robotctl_ros.sweep.plan import Plan, parse_vary
from robotctl_ros.sweep.report import write_sweep_report

SCARA = load_scenario(CONFIG / "scara_rbfnn_fsmc.yaml")
MASS = "plant_sim.plant.model.m=scale(0.8,1.2)"


def plan(*varies: str, n: int = 4, seed: int = 3, scenario=SCARA) -> Plan:
    return Plan(scenario, tuple(parse_vary(v) for v in varies), n, seed)


@pytest.mark.parametrize("text, problem", [
    ("plant_sim.plant.model.m", "expected KEY=DIST"),
    ("plant_sim.plant.model.m=gauss(1,2)", "unknown distribution 'gauss'"),
    ("plant_sim.plant.model.m=uniform(1)", "uniform takes 2"),
    ("plant_sim.plant.model.m=uniform(2,1)", "a < b"),
    ("plant_sim.plant.model.m=normal(1,-1)", "sigma must be >= 0"),
    ("plant_sim.faults.seed=randint(0,1.5)", "integers"),
    ("controller.law.lam[1]=grid(1,5,0)", "k must be an integer >= 1"),
    ("controller.law.lam[1]=grid(1,x,3)", "must be numbers"),
])
def test_a_bad_vary_is_refused_naming_it(text, problem):
    with pytest.raises(ParameterError, match="--vary") as err:
        parse_vary(text)
    assert problem in str(err.value) and "Traceback" not in str(err.value)


def test_values_depend_only_on_the_seed_and_the_run():
    varies = (MASS, "controller.law.lam[1]=grid(1,5,3)", "plant_sim.faults.seed=randint(0,99)")
    p = plan(*varies)
    assert p.runs == 12
    again = plan(*varies)
    backwards = [again.sampled(r) for r in reversed(range(12))]
    assert [p.sampled(r) for r in range(12)] == backwards[::-1]
    assert [p.sampled(r)["controller.law.lam[1]"] for r in range(12)] == [1.0] * 4 + [3.0] * 4 \
        + [5.0] * 4
    v = p.values(5)
    factor = p.sampled(5)["plant_sim.plant.model.m:scale"]
    assert v["plant_sim.plant.model.m"] == pytest.approx((factor,) * 3)   # the nominal m is 1
    assert v["controller.law.lam"] == (2.5, 3.0, 14.0)
    assert isinstance(v["plant_sim.faults.seed"], int)
    assert p.sampled(0) != plan(MASS, "controller.law.lam[1]=grid(1,5,3)",
                                "plant_sim.faults.seed=randint(0,99)", seed=4).sampled(0)


@pytest.mark.parametrize("vary, key", [
    ("plant_sim.plant.model.mass=uniform(1,2)", "plant_sim.plant.model.mass"),
    ("plant_sim.plant.model.m[0]=uniform(-2,-1)", "plant_sim.plant.model.m"),
    ("plant_sim.plant.model.m[7]=uniform(1,2)", "plant_sim.plant.model.m[7]"),
    ("controller.law.gain=scale(1,2)", "controller.law.gain"),
    ("plant_sim.faults.sensor_noise_std[0]=uniform(0,1)", "plant_sim.faults.sensor_noise_std"),
])
def test_a_bad_key_or_value_is_refused_before_any_run(tmp_path, vary, key):
    with pytest.raises(ParameterError) as err:
        run_sweep(plan(vary), tmp_path / "sweep", 0.2)
    assert key in err.value.key
    assert not (tmp_path / "sweep" / "parts").exists()


def _table(path):
    return pq.read_table(path / "results.parquet")


def test_failed_runs_are_rows_and_the_sweep_completes(tmp_path, monkeypatch):
    """A non-finite command (the reference's rate overflows) fails its runs, not the sweep
    (values beyond the schemas' bound, as a plant node started by hand with other checks might
    meet them)."""
    monkeypatch.setattr("robotctl_ros.params.MAX_MAGNITUDE", math.inf)
    p = plan("controller.reference.amplitude[0]=grid(1e308,0.1,2)", MASS, n=3)
    table = run_sweep(p, tmp_path / "s", 0.5, chunk=4)   # (a chunk starting with failures)
    rows = table.to_pylist()
    assert [r["run"] for r in rows] == list(range(6))
    errors = [r["error"] for r in rows]
    assert errors[3:] == [None] * 3
    assert all(e.startswith("CommandError: commands/effort: non-finite value") for e in errors[:3])
    assert all(r["per_joint.rms_error[0]"] is None for r in rows[:3])
    assert all(r["per_joint.rms_error[0]"] > 0 for r in rows[3:])


def test_an_interrupted_sweep_resumes_to_the_same_table(tmp_path):
    p = plan(MASS, "controller.law.eta=uniform(500,1500)", n=10)
    whole = run_sweep(p, tmp_path / "whole", 0.5, chunk=3)

    class Interrupt(Progress):
        def __call__(self, rows):
            super().__call__(rows)
            if self.done >= 6:
                raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(p, tmp_path / "cut", 0.5, chunk=3, progress=Interrupt(p.runs))
    assert len(list((tmp_path / "cut" / "parts").glob("*.parquet"))) == 2
    resumed = Progress(p.runs)
    table = run_sweep(p, tmp_path / "cut", 0.5, chunk=3, progress=resumed)
    assert resumed.start_done == 6
    assert table.equals(whole)
    assert (tmp_path / "cut" / "results.parquet").read_bytes() == \
        (tmp_path / "whole" / "results.parquet").read_bytes()
    with pytest.raises(ParameterError, match="holds another sweep"):
        run_sweep(plan(MASS, n=3), tmp_path / "cut", 0.5, chunk=3)


def test_dask_cluster_gives_the_local_table_bit_for_bit(tmp_path):
    from distributed import Client, LocalCluster
    noisy = with_values(SCARA, {"plant_sim.faults.sensor_noise_std": [1e-4]})
    p = plan(MASS, "plant_sim.faults.sensor_noise_std[0]=uniform(0,0.001)",
             "plant_sim.faults.seed=randint(0,1000)", n=12, scenario=noisy)
    local = run_sweep(p, tmp_path / "local", 0.5, chunk=5)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        remote = run_sweep(p, tmp_path / "dask", 0.5, scheduler=client, chunk=5)
    assert remote.equals(local)
    assert local.num_rows == 12 and len(set(local.column("per_joint.rms_error[0]"))) == 12


@pytest.mark.slow
def test_scenarios_without_a_compiled_loop_run_per_sample_in_processes(tmp_path):
    scenario = with_values(load_scenario(CONFIG / "two_link_flexible_impedance.yaml"),
                           {"controller.law.design_posture": []})   # (designed at sample 0)
    assert unsupported(scenario) is not None
    p = plan("plant_sim.plant.model.m_p=scale(0.9,1.1)", n=2, scenario=scenario)
    table = run_sweep(p, tmp_path / "s", 0.05, workers=2)
    assert table.num_rows == 2 and table.column("error").to_pylist() == [None, None]
    slow = run_sweep(p, tmp_path / "t", 0.05, workers=2, run_timeout_s=1e-6)
    assert all("RunTimeout: run" in e for e in slow.column("error").to_pylist())


@pytest.mark.slow
def test_report_claims_and_worst_runs(tmp_path):
    p = plan(MASS, n=4)
    table = run_sweep(p, tmp_path / "s", 2.5)
    report = write_sweep_report(tmp_path / "s", table, p, 2.5, 1.0, "locally", worst=2)
    text = report.read_text()
    assert "A-C1 reach time joint1" in text and "/4 (" in text
    assert "![hist_rms_error.png]" in text and (tmp_path / "s" / "hist_rms_error.png").exists()
    worst = sorted((tmp_path / "s" / "worst").glob("run-*/metrics.json"))
    assert len(worst) == 2
    rms = {r["run"]: max(r[f"per_joint.rms_error[{j}]"] for j in range(3))
           for r in table.to_pylist()}
    picked = [int(path.parent.name.split("-")[1]) for path in worst]
    assert set(picked) == set(sorted(rms, key=rms.get)[-2:])
    for path in worst:     # the re-run reproduces its table row
        run = int(path.parent.name.split("-")[1])
        m = json.loads(path.read_text())
        np.testing.assert_allclose(m["per_joint"]["rms_error"], [
            table.to_pylist()[run][f"per_joint.rms_error[{j}]"] for j in range(3)], rtol=1e-12)
    assert main(["report", str(worst[0].parent)]) == 0


@pytest.mark.slow
def test_cli_sweep_and_its_refusals(tmp_path, capsys):
    out = tmp_path / "cli"
    assert main(["sweep", str(CONFIG / "scara_smc.yaml"), "--vary", MASS, "--n", "3",
                 "--duration", "0.3", "--out", str(out), "--worst", "1"]) == 0
    assert _table(out).num_rows == 3 and (out / "sweep.md").exists()
    capsys.readouterr()
    assert main(["sweep", str(CONFIG / "scara_smc.yaml"), "--vary", "x=uniform(1)",
                 "--out", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("robotctl: error: parameter '--vary'") and err.count("\n") == 1
    assert main(["sweep", str(CONFIG / "scara_smc.yaml"), "--out", str(tmp_path / "b")]) == 2
