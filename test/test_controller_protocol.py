"""The controller node's protocol parts (robotctl_ros.control.protocol), without DDS: answering
each sample once and a re-send only for a new subscriber, the wrench pairing, the period check,
the time origin and the telemetry decimation."""
from __future__ import annotations

import numpy as np
import pytest

from robotctl_ros.control.protocol import (
    Answering,
    Decimation,
    PeriodCheck,
    TimeOrigin,
    Verdict,
    WrenchPairing,
)

T = 1_000_000     # a 1 ms period [ns]


def test_each_sample_is_answered_once_and_a_resend_only_for_a_new_subscriber():
    answering = Answering()
    assert answering.verdict(0, matched=1) is Verdict.ANSWER        # the first sample, at t = 0
    answering.answered(0, matched=1)
    assert answering.verdict(0, matched=1) is Verdict.IGNORE        # the plant has it
    assert answering.verdict(0, matched=2) is Verdict.REPUBLISH     # a new subscriber may not
    assert answering.verdict(0, matched=2) is Verdict.IGNORE        # ... once
    assert answering.verdict(-T, matched=3) is Verdict.IGNORE       # out of order
    assert answering.verdict(T, matched=2) is Verdict.ANSWER
    answering.answered(T, matched=2)
    assert answering.last_ns == T
    assert answering.verdict(0, matched=5) is Verdict.IGNORE        # an older re-send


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


@pytest.mark.parametrize("gap, counted", [(T, False), (1.49 * T, False), (0.51 * T, False),
                                          (1.51 * T, True), (0.49 * T, True), (2 * T, True)])
def test_a_gap_off_the_period_by_more_than_half_is_counted(gap, counted):
    check = PeriodCheck(T)
    assert check.gap(-1, 5 * T) is None                   # the first sample has no gap
    got = check.gap(5 * T, 5 * T + int(gap))
    assert (got == int(gap)) if counted else (got is None)
    assert check.mismatches == int(counted)


def test_the_time_origin_is_the_first_answered_stamp():
    origin = TimeOrigin()
    epoch = 1_766_400_000 * 10**9                         # a wall-clock stamp
    assert origin.t(epoch + 7 * T) == 0.0                  # before any answer: t = 0
    assert origin.set(epoch + 7 * T) and not origin.set(epoch + 8 * T)
    assert origin.origin_ns == epoch + 7 * T
    assert origin.t(epoch + 9 * T) == pytest.approx(0.002, abs=1e-12)


@pytest.mark.parametrize("every", [1, 3, 10])
def test_telemetry_every_nth_answered_sample_from_the_first(every):
    decimation = Decimation(every)
    due = [decimation.due() for _ in range(3 * every)]
    assert due == [k % every == 0 for k in range(3 * every)]
    assert decimation.answered == 3 * every
