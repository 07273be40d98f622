"""The robotctl CLI: simulate and run write the same run directory; bad input exits 2."""
from __future__ import annotations

import json

import pytest

from robotctl_ros.cli import main

CORE = {"per_joint": ("rms_error", "max_abs_error", "final_abs_error", "reach_time_s"),
        "control": ("max_abs", "total_variation")}
RUN_FILES = ("bag/metadata.yaml", "scenario.yaml", "run.json", "metrics.json", "report.md",
             "positions.png", "errors.png", "control.png", "signals.png")


@pytest.mark.slow
def test_simulate_and_run_write_identical_runs(tmp_path, scenario_file, capfd):
    """(capfd, not capsys: the EventsExecutor enables faulthandler on the real stderr fd.)"""
    scen = str(scenario_file("scara_rbfnn_fsmc"))
    assert main(["simulate", scen, "--duration", "0.5", "--out", str(tmp_path / "off")]) == 0
    assert main(["run", scen, "--duration", "0.5", "--out", str(tmp_path / "ros")]) == 0
    for run in ("off", "ros"):
        for f in RUN_FILES:
            assert (tmp_path / run / f).is_file(), f"{run}/{f}"
    off = json.loads((tmp_path / "off" / "metrics.json").read_text())
    ros = json.loads((tmp_path / "ros" / "metrics.json").read_text())
    for group, keys in CORE.items():
        for key in keys:
            assert len(off[group][key]) == 3
            assert off[group][key] == ros[group][key], f"{group}.{key}"
    assert off["joints"] == ["joint1", "joint2", "joint3"]
    assert off["dt_s"] == 0.001 and off["duration_s"] == pytest.approx(0.5)
    assert (off["mode"], ros["mode"]) == ("offline", "ros_lockstep")
    assert "reach_time_s" in capfd.readouterr().out
    # a second run into the same directory is refused, nothing overwritten
    before = (tmp_path / "off" / "bag" / "metadata.yaml").read_bytes()
    assert main(["simulate", scen, "--duration", "0.5", "--out", str(tmp_path / "off")]) == 2
    assert "already exists; refusing to overwrite" in capfd.readouterr().err
    assert (tmp_path / "off" / "bag" / "metadata.yaml").read_bytes() == before
    # report regenerates from the bag; compare overlays both
    (tmp_path / "off" / "metrics.json").unlink()
    assert main(["report", str(tmp_path / "off")]) == 0
    assert json.loads((tmp_path / "off" / "metrics.json").read_text())["per_joint"] == \
        off["per_joint"]
    assert main(["compare", str(tmp_path / "off"), str(tmp_path / "ros"), "--out",
                 str(tmp_path / "cmp")]) == 0
    for f in ("compare.md", "compare.json", "compare_errors.png", "compare_control.png"):
        assert (tmp_path / "cmp" / f).is_file()
    assert "| off (rbfnn_fuzzy_smc) |" in (tmp_path / "cmp" / "compare.md").read_text()


def test_bad_scenario_exits_2_naming_key(tmp_path, scenario_file, write_yaml, capsys):
    text = scenario_file("scara_smc").read_text().replace("k: [60.0, 40.0, 100.0]",
                                                          "k: [60.0, -40.0, 100.0]")
    code = main(["simulate", str(write_yaml(text)), "--out", str(tmp_path / "run")])
    assert code == 2
    assert "parameter 'controller.law.k[1]': must be >= 0.0, got -40.0" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_bad_duration(tmp_path, scenario_file, capsys):
    assert main(["simulate", str(scenario_file("scara_smc")), "--duration", "-1",
                 "--out", str(tmp_path)]) == 2
    assert "'--duration': must be > 0" in capsys.readouterr().err


def test_params_table(capsys):
    assert main(["params", "rbfnn_fuzzy_smc"]) == 0
    out = capsys.readouterr().out
    row = "| `law.lam` | required | > 0, >= 1 values | sliding-surface slope λ per joint [1/s] |"
    assert row in out


@pytest.mark.slow
def test_figures_runs_a_papers_scenarios_and_compares_them(tmp_path, capfd):
    """`robotctl figures flexible`: one run directory per scenario, then the comparison with
    the plant-output and observer overlays and tables (the robustness sweep: next test)."""
    out = tmp_path / "fig"
    assert main(["figures", "flexible", "--duration", "0.2", "--no-robustness", "--out",
                 str(out)]) == 0
    assert not (out / "robustness").exists()
    stems = ("flexible_absmc_blf_observer", "flexible_absmc_qf_observer",
             "flexible_pd_observer")
    for stem in stems:
        assert (out / stem / "bag" / "metadata.yaml").is_file()
        assert (out / stem / "outputs.png").is_file() and (out / stem / "observer.png").is_file()
    for f in ("compare.md", "compare.json", "compare_errors.png", "compare_outputs.png",
              "compare_observer.png"):
        assert (out / f).is_file(), f
    md = (out / "compare.md").read_text()
    assert "## outputs.max_abs" in md and "| flexible_pd_observer (pd) |" in md
    metrics = json.loads((out / "compare.json").read_text())
    assert {m["observer"]["error_norm_initial"] for m in metrics.values()} == {0.1}
    assert main(["figures", "nosuch"]) == 2
    assert "parameter 'paper': unknown paper 'nosuch'" in capfd.readouterr().err



@pytest.mark.slow
def test_figures_sweeps_the_papers_laws_over_its_model_error(tmp_path):
    """`robotctl figures scara`: besides the runs and the comparison, both laws swept over the
    true masses' grid (9 factors), a table per law, the figure and its page."""
    import pyarrow.parquet as pq
    out = tmp_path / "fig"
    assert main(["figures", "scara", "--duration", "0.5", "--out", str(out)]) == 0
    rob = out / "robustness"
    assert (rob / "robustness.png").is_file()
    md = (rob / "robustness.md").read_text()
    assert "| scara_rbfnn_fsmc | scara_smc |" in md and "![robustness](robustness.png)" in md
    for stem in ("scara_rbfnn_fsmc", "scara_smc"):
        table = pq.read_table(rob / stem / "results.parquet")
        assert table.num_rows == 9 and table.column("error").null_count == 9

@pytest.mark.wallclock
@pytest.mark.parametrize("name, seconds, nodes, recorded", [
    ("scara_smc", 2.0, {"plant_sim", "smc", "recorder"}, 1.0),
    ("flexible_absmc_qf_observer", 0.5, {"plant_sim", "absmc_qf", "flexible_observer",
                                          "recorder"}, 0.98)])
def test_run_realtime_starts_one_process_per_node_records_and_reports(
        tmp_path, scenario_file, capfd, name, seconds, nodes, recorded):
    """`robotctl run --mode realtime`: each node its own process (the console scripts, as
    `ros2 run` starts them), wall clock, recorded and reported like any run, with every
    loop's statistics in metrics.json. At 1 kHz the bag holds every sample and the run holds;
    at the flexible link's 10 kHz the plant's samples are all recorded, but the observer and
    the controller (Python nodes between the plant's samples, sharing 2 cores) answer a
    part of them: the run exits 1 saying so, its run directory written all the same."""
    from robotctl_ros.bag.reader import read_topics
    from robotctl_ros.scenario import load_scenario, with_overrides
    out = tmp_path / "rt"
    path = scenario_file(name)
    if recorded < 1.0:
        # 10 kHz over topics cannot keep up here: its wall-clock stamps would fall behind the
        # wall clock and go stale at the controller, and the overload guard would stop it.
        # The run on the simulated clock, guard off (what this test checks is the processes)
        path = with_overrides(load_scenario(path), "plant_sim", {
            "telemetry.sim_clock": True, "realtime.max_consecutive_misses": 0,
            "realtime.max_miss_share": 1.0}).write_params_file(tmp_path / f"{name}.yaml")
    code = main(["run", str(path), "--mode", "realtime", "--duration", str(seconds),
                 "--out", str(out)])
    assert {p.stem for p in (out / "logs").iterdir()} == nodes
    info = json.loads((out / "run.json").read_text())
    assert info["mode"] == "ros_realtime_processes"
    if recorded == 1.0:
        assert code == 0 and info["status"] == "ok"
    else:
        assert code == 1 and info["status"] == "failed"
        # the controller not keeping up, or what it led to: the plant, integrating with the
        # commands it got, stopped when its state left the finite range (either is named)
        said = [p for p in info["problems"]
                if "did not keep up" in p or "left the finite range" in p]
        assert said, info["problems"]
        assert (out / "report.md").read_text().startswith(f"**Failed**: {info['error']}")
    metrics = json.loads((out / "metrics.json").read_text())
    loops = metrics["loops"]
    assert {"plant_sim: sample", "controller: control"} <= set(loops)
    plant = loops["plant_sim: sample"]
    period = load_scenario(out / "scenario.yaml").plant()[0].period_s
    n = round(seconds / period)            # (a skipped deadline's period integrated, unsent)
    stopped = any("left the finite range" in p for p in info.get("problems", []))
    assert stopped or n - plant["deadlines_skipped"] <= plant["samples"]
    assert plant["samples"] <= n
    assert plant["lateness_p50_us"] >= 0 and plant["period_p50_us"] > 0
    topics = read_topics(out / "bag")       # closed cleanly
    assert len(topics["/ground_truth/joint_states"]) >= recorded * plant["samples"]
