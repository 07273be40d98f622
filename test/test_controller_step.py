"""The controller's step for a law without a kernel (a user's plugin in Python, or a law whose
configuration the compiled loop cannot run): the same step runs interpreted, through the
PythonLaw adapter, with the same safety layer, the same commands as the compiled step, the law
state committed only once a sample is answered, and a law's refusal in its own words."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import CONFIG
from robotctl_ros.bag import cdr
from robotctl_ros.control.base import ControlLawError
from robotctl_ros.kernels.loop import LoopStatus
from robotctl_ros.kernels.steps import Answer
from robotctl_ros.scenario import load_scenario, with_values

MS = 1_000_000


def _interpreted(monkeypatch, scenario: str):
    """The controller of ``scenario`` with its law forced onto the interpreted family (as a
    plugin without a kernel)."""
    law = type(load_scenario(CONFIG / scenario).controller().law)
    monkeypatch.setattr(law, "compiled_unsupported", lambda self: "a plugin")
    loop = load_scenario(CONFIG / scenario).controller()
    assert loop.stepper.python_law is not None
    return loop


def _states(n: int, count: int):
    rng = np.random.default_rng(7)
    for k in range(count):
        yield k * MS, 0.1 * rng.standard_normal(n), 0.2 * rng.standard_normal(n)


@pytest.mark.parametrize("scenario", ["scara_smc.yaml", "planar_afismc.yaml",
                                      "ur5e_fs_impedance_table.yaml"])
def test_the_interpreted_step_commands_what_the_compiled_step_does(monkeypatch, scenario):
    compiled = load_scenario(CONFIG / scenario).controller()
    interpreted = _interpreted(monkeypatch, scenario)
    n = len(compiled.joint_names)
    for t_ns, q, dq in _states(n, 200):
        a, b = compiled.stepper, interpreted.stepper
        assert a.control(t_ns, q, dq) == b.control(t_ns, q, dq) == LoopStatus.OK
        for key in ("u", "qd", "dqd", "signals"):
            np.testing.assert_array_equal(a.s[key], b.s[key], err_msg=f"{key} at {t_ns} ns")
    np.testing.assert_array_equal(np.ravel(compiled.state), np.ravel(interpreted.state))


def test_the_interpreted_step_answers_a_state_message(monkeypatch):
    loop = _interpreted(monkeypatch, "scara_smc.yaml")
    step, names = loop.stepper, list(loop.joint_names)
    for t_ns, q, dq in _states(len(names), 3):
        raw = np.frombuffer(cdr.joint_state(t_ns, names, q, dq, ()), np.uint8)
        if step.answer(raw, t_ns, 1) == Answer.NEW_NAMES:
            step.map_names(raw, names)
            assert step.answer(raw, t_ns, 1) == Answer.ANSWERED
    assert step.outbox.box is not None and np.isfinite(step.s["u"]).all()


def test_a_refusal_keeps_the_law_state_and_says_why_in_the_laws_words(monkeypatch):
    loop = _interpreted(monkeypatch, "scara_smc.yaml")
    n = len(loop.joint_names)
    loop.step(0.0, np.full(n, 0.1), np.zeros(n))
    before = np.array(loop.state, copy=True)

    def refuse(self, *args, **kwargs):
        raise ControlLawError("the barrier is crossed at q[1]")

    monkeypatch.setattr(type(loop.law), "step", refuse)
    with pytest.raises(ControlLawError, match="the barrier is crossed at q\\[1\\]"):
        loop.step(0.001, np.full(n, 0.1), np.zeros(n))
    np.testing.assert_array_equal(np.asarray(loop.state), before)


def test_a_law_the_compiled_loop_cannot_run_is_stepped_interpreted():
    lazy = with_values(load_scenario(CONFIG / "two_link_flexible_impedance.yaml"),
                       {"controller.law.design_posture": []})
    loop = lazy.controller()
    assert loop.law.compiled_unsupported() and loop.stepper.python_law is not None
    n = len(loop.joint_names)
    q0 = np.zeros(n)
    q0[1] = np.pi / 2                           # (the arm's start: M(q) regular there)
    out = loop.step(0.0, q0, np.zeros(n))
    assert np.isfinite(out.u).all() and not loop.law._design_pending   # designed at sample 0
