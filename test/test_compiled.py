"""The compiled closed loop against the per-sample loop: the same numbers bit for bit (records,
bags), batched runs equal to single runs, failures reported as the per-sample loop reports
them, and the kernel cache keyed by the kernels' sources."""
from __future__ import annotations

import math
import shutil
import subprocess
import sys

import numpy as np
import pytest
from rosbags.rosbag2 import Reader

from conftest import CONFIG, REPO, assert_records_equal, unchecked
from plant_sim.simulator import CommandError, PlantDiverged
from robotctl_ros.bag.writer import BagWriter
from robotctl_ros.compiled import CompiledLoop, unsupported
from robotctl_ros.control.base import ControlLawError
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario, with_values

SCARA = load_scenario(CONFIG / "scara_rbfnn_fsmc.yaml")

FAULTS = {"plant_sim.faults.seed": 7, "plant_sim.faults.sensor_noise_std": [1e-3],
          "plant_sim.faults.velocity_noise_std": [0.0, 0.01, 0.02],
          "plant_sim.faults.encoder_resolution": [1e-3, 0.0, 2e-3],
          "plant_sim.faults.saturation": [30.0, 25.0, 0.0]}


FLEX_NOISE = {"plant_sim.faults.seed": 3, "plant_sim.faults.sensor_noise_std": [1e-4],
              "plant_sim.faults.encoder_resolution": [1e-5, 0.0, 0.0],
              "plant_sim.faults.saturation": [2.0, 0.0, 0.0]}


@pytest.mark.parametrize("name, seconds, overrides", [
    ("scara_rbfnn_fsmc", 2.0, {}),
    ("scara_smc", 2.0, {}),
    ("scara_rbfnn_fsmc", 2.0, FAULTS),
    ("scara_smc", 2.0, {"robotctl.controller_input": "ground_truth/joint_states",
                        "plant_sim.substeps": 3}),
    pytest.param("flexible_absmc_blf_observer", 0.5, {}, marks=pytest.mark.compile_heavy),
    pytest.param("puma_fs_impedance", 0.4, {},  # (the wall is touched at 0.27 s)
                 marks=pytest.mark.compile_heavy),
    # (slow: each compiles one more closed loop, which the oldest-versions subset skips; the
    # two-link arm's, the longest compile, there too: its kernels are compiled in the subset by
    # test_two_link_model.py and the lockstep test)
    pytest.param("two_link_flexible_impedance", 1.5, {}, marks=pytest.mark.slow),  # (force
    # from 1 s)
    pytest.param("flexible_pd_observer", 0.5, FLEX_NOISE, marks=pytest.mark.slow),
    pytest.param("flexible_absmc_qf_observer", 0.5, FLEX_NOISE, marks=pytest.mark.slow),
    pytest.param("flexible_absmc_qf", 0.5, {"plant_sim.substeps": 2}, marks=pytest.mark.slow),
    pytest.param("flexible_absmc_blf", 0.5, {"controller.law.cancel_coupling": True,
                                             "controller.law.sigma": 0.1},
                 marks=pytest.mark.slow),
    pytest.param("puma_voltage_impedance", 0.4, {"plant_sim.faults.seed": 2,
                                                 "plant_sim.faults.sensor_noise_std": [1e-4]},
                 marks=pytest.mark.slow),
    pytest.param("two_link_flexible_impedance", 1.5, {
        "controller.law.tau2": "scalar", "controller.law.K_v": [0.5] * 4,
        "plant_sim.faults.seed": 4, "plant_sim.faults.sensor_noise_std": [1e-5]},
        marks=pytest.mark.slow),
    pytest.param("two_link_rigid_impedance", 2.5, {}, marks=pytest.mark.slow),
])
def test_compiled_run_equals_per_sample_run(name, seconds, overrides):
    scenario = with_values(load_scenario(CONFIG / f"{name}.yaml"), overrides)
    assert unsupported(scenario) is None
    assert_records_equal(simulate(scenario, seconds),
                         simulate(scenario, seconds, per_sample=True))


def same_failure(scenario, seconds, error, bag=None) -> str:
    """Both loops stop with ``error`` and the same message, which is returned."""
    with pytest.raises(error) as per_sample:
        simulate(scenario, seconds, per_sample=True)
    with pytest.raises(error) as compiled:
        simulate(scenario, seconds, bag=bag)
    assert str(compiled.value) == str(per_sample.value)
    return str(compiled.value)


@pytest.mark.compile_heavy
def test_a_barrier_violation_is_the_laws_error_in_both_loops():
    """BLF with a reference that runs away from the hub: |z1| reaches kb mid-run."""
    scenario = with_values(load_scenario(CONFIG / "flexible_absmc_blf.yaml"),
                           {"controller.reference.amplitude": [3.0, 0.0, 0.0],
                            "controller.reference.omega": [20.0, 1.0, 1.0]})
    assert "barrier violated" in same_failure(scenario, 1.0, ControlLawError)


def _messages(path):
    out = {}
    with Reader(path) as reader:
        for conn, stamp, raw in reader.messages():
            out.setdefault(conn.topic, []).append((stamp, bytes(raw)))
    return out


def same_bags(tmp_path, scenario, seconds) -> dict:
    """Both loops write the same messages, byte for byte; the compiled run's messages."""
    for mode in (False, True):
        bag = BagWriter(tmp_path / str(mode))
        simulate(scenario, seconds, bag=bag, per_sample=mode)
        bag.close()
    compiled, per_sample = _messages(tmp_path / "False"), _messages(tmp_path / "True")
    assert sorted(compiled) == sorted(per_sample)
    for topic, messages in per_sample.items():
        assert compiled[topic] == messages, topic
    return compiled


def test_compiled_bag_is_the_per_sample_bag_byte_for_byte(tmp_path):
    compiled = same_bags(tmp_path, with_values(SCARA, FAULTS), 1.5)
    assert "/robot_markers" in compiled and len(compiled["/joint_states"]) == 1500


def test_batch_equals_single_runs():
    """Per-run parameters and fault seeds: run r of one batched call is single run r."""
    loop = CompiledLoop(SCARA)
    n = 1500
    variants = [with_values(SCARA, {**FAULTS, "plant_sim.faults.seed": seed,
                                       "plant_sim.plant.model.m": [1.0 + 0.1 * seed, 1.0, 1.0],
                                       "controller.law.eta": 800.0 + 50 * seed})
                for seed in range(5)]
    packed = [loop.pack(n, v) for v in variants]
    rec, done, status = loop.run_batch(n, packed)
    assert done.tolist() == [n] * 5 and status.tolist() == [0] * 5
    for r, variant in enumerate(variants):
        single, d, s = CompiledLoop(variant).run_rows(n)
        assert (d, s) == (n, 0)
        assert np.array_equal(rec[r], single)
        assert_records_equal(loop.record(rec[r]), simulate(variant, n * 1e-3, per_sample=True))
    assert not np.array_equal(rec[0], rec[1])


def test_non_finite_command_is_the_plant_nodes_error(monkeypatch):
    monkeypatch.setattr("robotctl_ros.params.MAX_MAGNITUDE", math.inf)  # (beyond the schemas)
    scenario = unchecked(SCARA, {"controller.reference.amplitude": [1e308, 0.1, 0.1],
                                 "controller.reference.omega": [1e10, 3.0, 3.0]})
    assert "non-finite value" in same_failure(scenario, 0.5, CommandError)


def test_divergence_is_reported_and_the_bag_keeps_the_samples(tmp_path):
    scenario = unchecked(SCARA, {"controller.law.k_max": [1e12, 1e12, 1e12],
                                 "plant_sim.plant.model.m": [1e-6, 1e-6, 1e-6]})
    bag = BagWriter(tmp_path / "bag")
    assert "left the finite range" in same_failure(scenario, 1.0, PlantDiverged, bag)
    bag.close()
    assert _messages(tmp_path / "bag")["/joint_states"]


@pytest.mark.compile_heavy
def test_flexible_bag_is_the_per_sample_bag_byte_for_byte(tmp_path):
    """With the observer, the plant's outputs and no velocity sensors."""
    scenario = with_values(load_scenario(CONFIG / "flexible_absmc_qf_observer.yaml"),
                           FLEX_NOISE)
    compiled = same_bags(tmp_path, scenario, 0.3)
    assert {"/observer/joint_states", "/plant/outputs"} <= set(compiled)


@pytest.mark.slow
def test_puma_bag_is_the_per_sample_bag_byte_for_byte(tmp_path):
    """Voltages, currents as effort, the wall's wrench, the task pose in the ground truth."""
    scenario = load_scenario(CONFIG / "puma_fs_impedance.yaml")
    compiled = same_bags(tmp_path, scenario, 0.3)
    assert {"/ground_truth/joint_states", "/wrench", "/plant/outputs"} <= set(compiled)


@pytest.mark.compile_heavy
def test_unsupported_scenarios_say_why_and_run_per_sample():
    """τ2 = lqr designed at the first sample's posture is a Python step of the law: such a run
    goes through the per-sample loop, with the same result as the design posture given."""
    given = load_scenario(CONFIG / "two_link_flexible_impedance.yaml")
    lazy = with_values(given, {"controller.law.design_posture": []})
    assert "law.design_posture" in unsupported(lazy)
    assert_records_equal(simulate(lazy, 0.3), simulate(given, 0.3))
    realtime_only = with_values(SCARA, {"plant_sim.faults.drop_probability": 0.1,
                                        "plant_sim.mode": "realtime"})
    assert "realtime only" in unsupported(realtime_only)


@pytest.mark.slow   # (processes on empty caches: cold compiles every time)
def test_kernel_cache_is_reused_and_keyed_by_the_sources(tmp_path):
    """A second process loads the compiled loop from the cache (no compiling); the cache
    folder is named by a hash of the kernel sources, the loop's entries (its templates bound
    to this combination) beside the templates' file under the digest of what was bound; a
    copy of the package installed elsewhere (as colcon or a wheel installs it) loads the same
    entries."""
    code = ("import time; from robotctl_ros.scenario import load_scenario; "
            "from robotctl_ros.compiled import CompiledLoop; from robotctl_ros import kernels; "
            f"s = load_scenario({str(CONFIG / 'scara_smc.yaml')!r}); loop = CompiledLoop(s); "
            "loop.run_rows(10); m = loop.module.run; "
            "p = loop.plant; p.derivative(0.0, p.initial_state(), [0.0] * p.n); "
            "d = p.derivative_kernel; "
            "print(kernels.CACHE_DIR.name, sum(m.stats.cache_hits.values()), "
            "sum(m.stats.cache_misses.values()), sum(d.stats.cache_misses.values()), "
            "kernels.__file__)")
    copy = tmp_path / "elsewhere"
    for package in ("robotctl_ros", "plant_sim"):
        shutil.copytree(REPO / package, copy / package,
                        ignore=shutil.ignore_patterns("__pycache__"))
    cache = tmp_path / "cache"
    env = {"ROBOTCTL_KERNEL_CACHE": str(cache), "PATH": "/usr/bin:/bin"}
    runs = [subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True,
                           text=True, timeout=300) for cwd in (REPO, REPO, copy)]
    for run in runs:
        assert run.returncode == 0, run.stderr
    (name1, hits1, misses1, _, _), (name2, hits2, misses2, _, _), (name3, hits3, misses3,
                                                                   kernel_misses3, where3) = (
        r.stdout.split() for r in runs)
    tag = digest_of_the_loop(load_scenario(CONFIG / "scara_smc.yaml"))
    assert name1 == name2 == name3
    assert list((cache / name1 / "kernels").glob(f"loop.run__{tag}-*.nbi"))
    assert (int(hits1), int(misses1)) == (0, 1)
    assert (int(hits2), int(misses2)) == (1, 0)
    assert where3.startswith(str(copy))
    assert (int(hits3), int(misses3), int(kernel_misses3)) == (1, 0, 0)


def digest_of_the_loop(scenario) -> str:
    """The binding digest of a scenario's closed loop (its cache entries' key)."""
    from robotctl_ros.kernels import bind
    return getattr(CompiledLoop(scenario).module.run.py_func, bind.BINDING)


@pytest.mark.parametrize("per_sample", [False, True])
def test_a_run_builds_its_plant_law_and_observer_once(tmp_path, monkeypatch, per_sample):
    """Scenario.build: the offline loops, the compiled loop and its bag share one run's parts
    (the plant, the control loop, the observer), never rebuilding them."""
    import robotctl_ros.scenario as scenario_module
    scen = load_scenario(CONFIG / "flexible_absmc_blf_observer.yaml")
    built = {"plant": 0, "controller": 0, "observer": 0}
    for name, attr in (("plant", "parse_plant_node"), ("controller", "parse_controller_node"),
                       ("observer", "parse_observer_node")):
        original = getattr(scenario_module, attr)

        def counted(*args, _original=original, _name=name, **kwargs):
            built[_name] += 1
            return _original(*args, **kwargs)
        monkeypatch.setattr(scenario_module, attr, counted)
    bag = BagWriter(tmp_path / "bag")
    simulate(scen, 0.01, bag=bag, per_sample=per_sample)
    bag.close()
    assert built == {"plant": 1, "controller": 1, "observer": 1}


@pytest.mark.parametrize("name", ["scara_rbfnn_fsmc", "planar_afismc", "flexible_absmc_blf",
                                  "puma_fs_impedance"])
def test_a_run_leaves_its_law_and_plant_as_built(name):
    """Model and data: a run's scratch lives in the loop (ControlLoop.work, the compiled
    loop's work arrays), so the law and the plant built for it are not written by it."""
    parts = load_scenario(CONFIG / f"{name}.yaml").build()

    def arrays(obj):
        return {k: v.copy() for k, v in vars(obj).items() if isinstance(v, np.ndarray)}
    law_before, plant_before = arrays(parts.loop.law), arrays(parts.plant)
    from plant_sim.simulator import Simulator
    sim = Simulator(parts.plant, parts.sim)
    for k in range(50):
        _, q, dq = parts.plant.ground_truth(sim.x)     # (the flexible link measures no rates)
        n = parts.plant.n
        out = parts.loop.step(k * 1e-3, q[:n], dq[:n],
                              parts.plant.measured_effort(sim.x, sim.u_applied),
                              parts.plant.wrench(k * 1e-3, sim.x))
        sim.advance(out.u)
    for before, obj in ((law_before, parts.loop.law), (plant_before, parts.plant)):
        after = arrays(obj)
        who = type(obj).__name__
        assert after.keys() == before.keys(), f"{who} grew {after.keys() - before.keys()}"
        for key, value in before.items():
            np.testing.assert_array_equal(after[key], value, err_msg=f"{who}.{key}")
