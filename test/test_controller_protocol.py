"""The controller's side of the topic protocol without DDS: the compiled step
(robotctl_ros.control.step.ControllerStep.answer, what the node calls on each state's bytes)
answers each sample once and a re-send only for a new subscriber, reads the joints by name,
refuses stale, future and unreadable states, keeps the period check, the time origin and the
telemetry decimation; and the wrench pairing (robotctl_ros.control.protocol)."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import CONFIG
from robotctl_ros.bag import cdr
from robotctl_ros.control.protocol import WrenchPairing
from robotctl_ros.kernels.steps import (
    COMMAND,
    GAP_NS,
    LAST_NS,
    MISMATCHES,
    ORIGIN_NS,
    TELEMETRY,
    Answer,
)
from robotctl_ros.scenario import load_scenario, with_values

T = 1_000_000     # a 1 ms period [ns]
NAMES = ("joint1", "joint2", "joint3")
EPOCH = 1_766_400_000 * 10**9             # a wall-clock stamp


@pytest.fixture
def step():
    """The SCARA controller's step, its joints mapped for messages of NAMES."""
    s = load_scenario(CONFIG / "scara_smc.yaml").controller().stepper
    s.map_names(state(0), list(NAMES))
    return s


def state(t_ns, q=(0.1, 0.2, 0.3), dq=(0.0, 0.0, 0.0), names=NAMES, effort=()):
    return np.frombuffer(cdr.joint_state(t_ns, names, q, dq, effort), np.uint8)


def test_each_stamp_is_answered_once_and_a_resend_only_for_a_new_subscriber(step):
    assert step.answer(state(0), 0, 1) == Answer.ANSWERED          # the first sample, t = 0
    command = step.outbox.message(COMMAND)
    assert step.answer(state(0), 0, 1) == Answer.IGNORED           # the plant has it
    assert step.answer(state(0), 0, 2) == Answer.REPUBLISH         # a new subscriber may not
    assert step.answer(state(0), 0, 2) == Answer.IGNORED           # ... once
    assert step.outbox.message(COMMAND) == command                 # (the law not stepped)
    assert step.answer(state(T), T, 2) == Answer.ANSWERED
    assert step.answer(state(0), T, 5) == Answer.IGNORED           # an older re-send


def test_nobody_matched_leaves_the_sample_unanswered_and_the_law_unstepped(step):
    assert step.answer(state(0), 0, 0) == Answer.UNMATCHED
    assert step.proto[LAST_NS] == -1 and step.proto[ORIGIN_NS] == -1
    assert step.answer(state(0), 0, 1) == Answer.ANSWERED


def test_the_joints_are_read_by_name_in_any_order_beside_others(step):
    raw = state(0, (0.3, 9.0, 0.1, 0.2), (0.0,) * 4, ("joint3", "extra", "joint1", "joint2"))
    assert step.answer(raw, 0, 1) == Answer.NEW_NAMES             # another name block
    step.map_names(raw, ["joint3", "extra", "joint1", "joint2"])
    assert step.answer(raw, 0, 1) == Answer.ANSWERED
    np.testing.assert_array_equal(step.s["q_meas"], [0.1, 0.2, 0.3])


@pytest.mark.parametrize("raw, outcome", [
    (state(0, (0.1, np.nan, 0.3)), Answer.NON_FINITE),
    (state(0, (0.1, 0.2, 0.3), (0.0, np.inf, 0.0)), Answer.NON_FINITE),
    (state(0, (0.1, 0.2)), Answer.SIZES),
    (state(0, dq=()), Answer.SIZES),                               # the law needs rates
    (state(0)[:40], Answer.MALFORMED),                             # cut short
])
def test_a_state_that_cannot_be_read_is_refused(step, raw, outcome):
    assert step.answer(raw, 0, 1) == outcome
    assert step.proto[LAST_NS] == -1


def test_stale_and_future_states_are_refused_on_the_node_clock(step):
    timeout = int(0.5e9)                                            # state_timeout_s
    assert step.answer(state(EPOCH), EPOCH + timeout + 1, 1) == Answer.STALE
    assert step.answer(state(EPOCH), EPOCH - timeout - 1, 1) == Answer.FUTURE
    assert step.answer(state(EPOCH), EPOCH + timeout, 1) == Answer.ANSWERED


@pytest.mark.parametrize("gap, counted", [(T, False), (1.49 * T, False), (0.51 * T, False),
                                          (1.51 * T, True), (0.49 * T, True), (2 * T, True)])
def test_a_gap_off_the_period_by_more_than_half_is_counted(step, gap, counted):
    assert step.answer(state(5 * T), 5 * T, 1) == Answer.ANSWERED  # the first: no gap
    assert step.proto[GAP_NS] == 0
    later = 5 * T + int(gap)
    assert step.answer(state(later), later, 1) == Answer.ANSWERED
    assert step.proto[GAP_NS] == (int(gap) if counted else 0)
    assert step.proto[MISMATCHES] == int(counted)


def test_the_time_origin_is_the_first_answered_stamp(step):
    scenario = load_scenario(CONFIG / "scara_smc.yaml")
    offline = scenario.controller()
    u0 = offline.step(0.0, np.array([0.1, 0.2, 0.3]), np.zeros(3)).u
    u2 = offline.step(0.002, np.array([0.1, 0.2, 0.3]), np.zeros(3)).u
    assert step.answer(state(EPOCH + 7 * T), EPOCH + 7 * T, 1) == Answer.ANSWERED
    assert step.proto[ORIGIN_NS] == EPOCH + 7 * T
    np.testing.assert_array_equal(step.s["u"], u0)                 # the laws' t = 0
    assert step.answer(state(EPOCH + 9 * T), EPOCH + 9 * T, 1) == Answer.ANSWERED
    assert step.proto[ORIGIN_NS] == EPOCH + 7 * T
    np.testing.assert_array_equal(step.s["u"], u2)                 # t = 2 ms


@pytest.mark.parametrize("every", [1, 3, 10])
def test_telemetry_every_nth_answered_sample_from_the_first(every):
    scenario = with_values(load_scenario(CONFIG / "scara_smc.yaml"),
                           {"controller.telemetry_every": every})
    step = scenario.controller().stepper
    step.map_names(state(0), list(NAMES))
    due = []
    for k in range(3 * every):
        assert step.answer(state(k * T), k * T, 1) == Answer.ANSWERED
        due.append(bool(step.proto[TELEMETRY]))
    assert due == [k % every == 0 for k in range(3 * every)]


def test_a_state_takes_the_wrench_of_its_own_stamp():
    pairing = WrenchPairing()
    w = np.arange(6.0)
    pairing.wrench(0, w)
    got, refusals = pairing.for_state(0, "s0")
    assert got is w and refusals == []


def test_a_state_waits_for_its_wrench_and_is_answered_when_it_arrives():
    pairing = WrenchPairing()
    pairing.wrench(0, np.zeros(6))
    got, refusals = pairing.for_state(T, "s1")          # its wrench not here yet: it waits
    assert got is None and refusals == []
    assert pairing.wrench(2 * T, np.ones(6)) is None    # another stamp's wrench: still waiting
    pairing = WrenchPairing()
    pairing.for_state(T, "s1")
    assert pairing.wrench(T, np.ones(6)) == "s1"        # its own: answer it now
    assert pairing.waiting is None


def test_a_waiting_state_is_refused_when_the_next_state_comes_first():
    pairing = WrenchPairing()
    pairing.for_state(T, "s1")
    got, refusals = pairing.for_state(2 * T, "s2")
    assert got is None and len(refusals) == 1
    assert "no sample stamped 0.001000 s arrived before the next state" in refusals[0]
    assert pairing.waiting == "s2"


def test_a_later_wrench_means_the_states_own_never_comes():
    pairing = WrenchPairing()
    pairing.wrench(3 * T, np.zeros(6))
    got, refusals = pairing.for_state(2 * T, "s2")
    assert got is None and pairing.waiting is None
    assert refusals == ["wrench: no sample stamped 0.002000 s (the latest is later: "
                        "0.003000 s); no command sent"]


def test_a_non_finite_wrench_is_refused_naming_it():
    pairing = WrenchPairing()
    pairing.wrench(0, np.array([0.0, np.nan, 0, 0, 0, 0]))
    got, refusals = pairing.for_state(0, "s0")
    assert got is None and "non-finite" in refusals[0] and "nan" in refusals[0]


def test_reset_forgets_the_wrench_and_the_waiting_state():
    pairing = WrenchPairing()
    pairing.wrench(0, np.zeros(6))
    pairing.for_state(T, "s1")
    pairing.reset()
    assert pairing.latest is None and pairing.waiting is None
    got, refusals = pairing.for_state(0, "s0")       # the old wrench is gone: it waits
    assert got is None and refusals == [] and pairing.waiting == "s0"
