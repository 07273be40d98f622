"""The inner loop: an edit recompiles only what depends on the edited file
(:func:`robotctl_ros.kernels.source_stamp`), a run whose compiled loop is not in the cache
steps per sample with its families interpreted (the same numbers) while the loop compiles in
the background, and what compiles is said as it compiles."""
from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from numba import njit
from numba.core.registry import CPUDispatcher

from conftest import CONFIG, REPO, assert_records_equal
from robotctl_ros.compiled import CompiledLoop, loop_kernels
from robotctl_ros.kernels import bind, compiling, dependencies, loop, sliding, source_stamp
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario


def _names(files) -> set[str]:
    return {Path(f).name for f in files}


def test_a_kernel_depends_on_its_file_its_imports_and_what_it_calls():
    assert _names(dependencies(sliding.smc_step.py_func)) == {"sliding.py", "blocks.py",
                                                              "layout.py"}
    assert "sliding.py" not in _names(dependencies(loop.samples))     # (a template: slots)
    scenario = load_scenario(CONFIG / "scara_smc.yaml")
    parts = scenario.build()
    bound = loop_kernels(parts.plant, parts.loop.law, parts.loop.reference, None)
    deps = _names(dependencies(bound.run.py_func))
    assert {"loop.py", "integrate.py", "sliding.py", "rigid.py", "references.py"} <= deps
    assert not deps & {"chain.py", "puma.py", "flexible.py", "cdr.py", "steps.py"}


def _module(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def test_an_edit_stales_what_depends_on_the_file_and_nothing_else(tmp_path, monkeypatch):
    """Outside the package (a plugin's kernels): b calls a in another file; editing a's file
    changes b's stamp and a's, not c's; the stamps follow the content, not the time."""
    monkeypatch.syspath_prepend(str(tmp_path))
    (tmp_path / "ka.py").write_text("from numba import njit\n\n@njit\ndef a(x):\n"
                                    "    return x + 1.0\n")
    (tmp_path / "kb.py").write_text("from numba import njit\nfrom ka import a\n\n@njit\n"
                                    "def b(x):\n    return 2.0 * a(x)\n\n@njit\n"
                                    "def c(x):\n    return x\n")
    ka, kb = _module(tmp_path / "ka.py", "ka"), _module(tmp_path / "kb.py", "kb")
    before = {f: source_stamp(getattr(m, f).py_func) for m, f in ((ka, "a"), (kb, "b"),
                                                                  (kb, "c"))}
    assert kb.b(1.0) == 4.0
    (tmp_path / "ka.py").write_text((tmp_path / "ka.py").read_text() + "# edited\n")
    after = {f: source_stamp(getattr(m, f).py_func) for m, f in ((ka, "a"), (kb, "b"),
                                                                 (kb, "c"))}
    assert after["a"] != before["a"] and after["b"] != before["b"]
    assert after["c"] == before["c"]
    os.utime(tmp_path / "kb.py", (1, 1))          # (touched, not changed)
    assert source_stamp(kb.c.py_func) == before["c"]


def test_what_compiles_is_said_with_its_time():
    said: list[str] = []

    @njit(cache=False)
    def inner(x):
        return x * 2.0

    @njit(cache=False)
    def outer(x):
        return inner(x) + 1.0

    with compiling.saying(said.append):
        assert outer(1.0) == 3.0
        outer(2.0)                               # (compiled already: nothing said)
    assert said[0].startswith("compiling test_inner_loop.") and "outer" in said[0]
    assert said[1].startswith("  compiled in ") and "1 kernels it calls" in said[1]
    assert len(said) == 2


#: one scenario per plant kind (and the observer), their families interpreted
PER_KIND = ["scara_smc", "two_link_flexible_impedance", "planar_afismc", "puma_fs_impedance",
            "panda_computed_torque", "flexible_absmc_blf_observer"]


@pytest.mark.parametrize("name", PER_KIND)
def test_an_interpreted_run_is_the_compiled_run(name):
    """The families run by Python, calling the same compiled kernels: the per-sample run
    with them interpreted equals the compiled loop bit for bit."""
    scenario = load_scenario(CONFIG / f"{name}.yaml")
    duration = 50 * scenario.plant()[0].period_s
    compiled = simulate(scenario, duration)
    with bind.interpreting():
        step = scenario.build().loop.stepper
        assert not isinstance(step.kernels.samples, CPUDispatcher)   # (by Python)
        interpreted = simulate(scenario, duration, per_sample=True)
    assert_records_equal(interpreted, compiled)


def test_a_loop_not_in_the_cache_runs_per_sample_meanwhile(monkeypatch):
    """simulate's ``meanwhile``: called (once) when the compiled loop is not in the cache and
    the run is short, the run then per sample, interpreted, with the compiled run's record;
    not called when the loop is there or the run is long."""
    scenario = load_scenario(CONFIG / "scara_smc.yaml")
    compiled = simulate(scenario, 0.2)
    calls, said = [], []
    monkeypatch.setattr(CompiledLoop, "cached", lambda self: False)
    rec = simulate(scenario, 0.2, meanwhile=lambda: calls.append(1) or "started",
                   say=said.append)
    assert calls == [1] and "interpreted" in said[0] and "started" in said[0]
    assert_records_equal(rec, compiled)
    monkeypatch.setattr("robotctl_ros.runner.INTERPRETED_SAMPLES", 100)
    simulate(scenario, 0.2, meanwhile=lambda: calls.append(2) or "", say=said.append)
    assert calls == [1] and said[-1] == "the closed loop compiled"
    monkeypatch.undo()
    assert CompiledLoop(scenario).cached()


def test_a_short_run_without_a_compiled_loop_steps_interpreted():
    """Scheduled changes (no compiled loop): not waiting for compiled code, the run steps per
    sample with its families interpreted, the retunes rebinding interpreted too, and records
    what the compiled per-sample run records; nothing is started in the background."""
    from test_retune import EVENTS

    from robotctl_ros.scenario import with_values
    scenario = with_values(load_scenario(CONFIG / "scara_smc.yaml"), EVENTS)
    said, calls = [], []
    rec = simulate(scenario, 1.0, meanwhile=lambda: calls.append(1) or "", say=said.append)
    assert calls == [] and said == ["the closed loop per sample, interpreted: scheduled "
                                    "changes (robotctl.events) swap values between samples"]
    assert_records_equal(rec, simulate(scenario, 1.0))


@pytest.mark.compile_heavy   # (an empty cache: the scenario's kernels compiled twice over)
def test_simulate_on_an_empty_cache_compiles_the_loop_in_the_background(tmp_path):
    """``robotctl simulate`` on an empty kernel cache: says it steps per sample while the
    compiled loop compiles in the background, and what it compiled; the background process
    ends; the next run is compiled, compiles nothing and records the same numbers."""
    env = {**os.environ, "ROBOTCTL_KERNEL_CACHE": str(tmp_path / "kernels"),
           "ROBOTCTL_BACKGROUND_COMPILE": "1"}

    def run(out):
        return subprocess.run([sys.executable, "-m", "robotctl_ros.cli", "simulate",
                               str(CONFIG / "scara_smc.yaml"), "--duration", "0.2", "--out",
                               str(tmp_path / out)], cwd=REPO, env=env, capture_output=True,
                              text=True, timeout=300)
    first = run("a")
    assert first.returncode == 0, first.stderr
    assert "per sample, interpreted" in first.stdout and "background" in first.stdout
    assert "compiling sliding.smc_step" in first.stderr
    assert "compiling loop.run" not in first.stderr
    deadline = time.monotonic() + 240
    while list((tmp_path / "kernels").glob("*/compiling-*.pid")):
        assert time.monotonic() < deadline, "the background compile did not end"
        time.sleep(0.5)
    log = next((tmp_path / "kernels").glob("*/compiling-*.log")).read_text()
    assert "compiling loop.run (" in log and "the compiled loop" in log
    second = run("b")
    assert second.returncode == 0, second.stderr
    assert "the closed loop compiled" in second.stdout and "compiling" not in second.stderr
    a, b = ({k: v for k, v in json.loads((tmp_path / d / "metrics.json").read_text()).items()
             if k not in ("loop", "wall_time_s")} for d in "ab")
    assert a == b
    info = json.loads((tmp_path / "a" / "run.json").read_text())
    assert info["loop"].startswith("the closed loop per sample, interpreted")
    assert np.isfinite(b["duration_s"])
