"""The plant node's protocol parts (plant_sim.protocol), without DDS: lockstep pairing, the
realtime command count, the watchdog, the realtime command intake and the message faults."""
from __future__ import annotations

import numpy as np
import pytest

from plant_sim.faults import FaultInjector, FaultParams
from plant_sim.protocol import (
    CommandCount,
    FramePairing,
    LockstepPairing,
    MessageFaults,
    RealtimeCommands,
    Watchdog,
)


def test_lockstep_pairs_one_command_per_outstanding_sample_and_resends():
    pairing = LockstepPairing(resend_ns=250)
    assert not pairing.answer() and pairing.unsolicited == 1     # nothing outstanding
    pairing.sent(1_000)
    assert not pairing.resend_due(1_250) and pairing.resend_due(1_251)
    assert pairing.answer() and not pairing.outstanding         # answers sample k
    assert not pairing.answer() and pairing.unsolicited == 2     # a second one is refused
    assert not pairing.resend_due(10**9)                         # answered: nothing to resend
    pairing.sent(2_000)
    pairing.sent(2_300)                                          # a re-send keeps it outstanding
    assert pairing.outstanding and not pairing.resend_due(2_500) and pairing.answer()


def test_realtime_takes_one_command_per_published_state():
    count = CommandCount()
    assert count.answered and not count.accept() and count.flooded == 1
    count.state_published()
    count.state_published()
    assert not count.answered
    assert count.accept() and count.accept() and count.answered
    assert not count.accept() and count.flooded == 2 and count.commands_in == 2


def test_states_left_unanswered_are_written_off_beyond_two():
    """A controller deactivated for 1000 states, or one that answers only its newest state:
    at most two states wait for a command, so no burst is admitted afterwards."""
    count = CommandCount()
    for _ in range(1000):
        count.state_published()
    assert not count.answered and count.states_out - count.commands_in == 2
    assert count.accept() and count.accept() and count.answered
    assert not count.accept() and count.flooded == 1


@pytest.mark.parametrize("safe", ["zero", "hold"])
def test_the_watchdog_trips_once_after_the_timeout_and_the_next_command_releases_it(safe):
    dog = Watchdog(timeout_s=0.1, safe=safe)
    assert dog.check(1e6) is None                                # never before a first command
    assert not dog.command(10.0)
    assert dog.check(10.1) is None                               # not yet: exactly the timeout
    assert dog.check(10.25) == pytest.approx(0.25) and dog.tripped and dog.trips == 1
    assert dog.check(11.0) is None and dog.trips == 1            # said once
    u = np.array([1.0, -2.0])
    expected = np.zeros(2) if safe == "zero" else u
    np.testing.assert_array_equal(dog.safe_command(u), expected)
    assert dog.command(11.5) and not dog.tripped                 # released
    assert dog.check(11.55) is None and dog.check(11.7) == pytest.approx(0.2)
    assert dog.trips == 2


def test_message_faults_drop_delay_and_lose_as_the_seeded_generator_says():
    params = FaultParams(seed=3, drop_probability=0.3, command_loss_probability=0.2)
    twin = FaultInjector(params, 2, realtime=True)   # the same draws, in order
    faults = MessageFaults(FaultInjector(params, 2, realtime=True))
    for k in range(200):
        dropped = twin.drop_state()
        assert faults.state() == ("dropped" if dropped else None), k
        assert faults.lose_command() == twin.lose_command(), k
    assert 40 < faults.dropped < 80 and 20 < faults.lost < 60 and faults.delayed == 0
    delayed = MessageFaults(FaultInjector(FaultParams(delay_samples=2), 2,
                                          realtime=True))
    for k in range(5):
        assert delayed.state() == "delayed"
        delayed.hold(k, f"state {k}")
        assert delayed.due(k) == ([f"state {k - 2}"] if k >= 2 else [])
    assert delayed.delayed == 5 and delayed.pending == 2
    assert delayed.due(10) == ["state 3", "state 4"] and delayed.pending == 0


def test_a_frame_waits_for_its_own_samples_reference():
    frames = FramePairing()
    assert not frames.pending and frames.flush() is None
    assert frames.due(3, 3_000, "q3", "w3") is None and frames.pending and frames.sample == 3
    assert frames.reference(2_000) is None and frames.pending        # another sample's
    assert frames.reference(3_000) == (3_000, "q3", "w3") and not frames.pending
    frames.due(6, 6_000, "q6", "w6")
    # the next one is due before its reference came: the held one is drawn without it
    assert frames.due(9, 9_000, "q9", "w9") == (6_000, "q6", "w6") and frames.sample == 9
    assert frames.flush() == (9_000, "q9", "w9") and not frames.pending


def _intake(loss: float = 0.0, safe: str = "zero") -> RealtimeCommands:
    faults = MessageFaults(FaultInjector(FaultParams(command_loss_probability=loss, seed=3), 2,
                                         realtime=True))
    return RealtimeCommands(2, CommandCount(), Watchdog(0.1, safe), faults, "commands/effort")


def test_the_realtime_intake_holds_one_command_per_state_and_refuses_the_rest():
    intake = _intake()
    assert not intake.u_hold.any()                               # 0 before the first command
    intake.count.state_published()
    assert intake.receive(np.array([1.0, 2.0]), 1.0) is None
    np.testing.assert_array_equal(intake.u_hold, [1.0, 2.0])
    verdict, line = intake.receive(np.array([9.0, 9.0]), 1.0)   # no state awaits it
    assert verdict == "refused" and "commands/effort: more commands than states" in line
    np.testing.assert_array_equal(intake.u_hold, [1.0, 2.0])    # the refused one never applied
    for _ in range(CommandCount.TWO_SENDERS):      # (a burst at one state: a stalled loop)
        assert intake.receive(np.zeros(2), 1.0)[0] == "refused"
    verdicts = []
    for _ in range(CommandCount.TWO_SENDERS):      # two senders: two commands per state
        intake.count.state_published()
        verdicts += [intake.receive(np.zeros(2), 1.0), intake.receive(np.zeros(2), 1.0)]
    assert verdicts[-1][0] == "two_senders"
    assert all(v is None or v[0] == "refused" for v in verdicts[:-1])


def test_late_commands_spread_over_a_long_run_are_no_second_sender():
    intake = _intake()
    for k in range(100_000):                     # 10 s at 10 kHz, a late command every 500
        intake.count.state_published()
        intake.receive(np.zeros(2), 1.0)
        if k % 500 == 0:
            assert intake.receive(np.zeros(2), 1.0)[0] == "refused"
    assert intake.count.flooded == 200 and not intake.count.two_senders


@pytest.mark.parametrize("safe", ["zero", "hold"])
def test_the_realtime_intake_applies_the_safe_command_after_a_silence(safe):
    intake = _intake(safe=safe)
    intake.count.state_published()
    intake.receive(np.array([1.0, -1.0]), 10.0)
    assert intake.check(10.05) is None
    line = intake.check(10.3)
    assert line.startswith("commands/effort: no valid command for 0.300 s > command_timeout_s")
    expected = [0.0, 0.0] if safe == "zero" else [1.0, -1.0]
    assert intake.u_hold.tolist() == expected and f"'{safe}' {expected}" in line
    intake.count.state_published()
    verdict, line = intake.receive(np.array([3.0, 3.0]), 10.4)
    assert verdict == "resumed" and "watchdog released" in line
    assert intake.u_hold.tolist() == [3.0, 3.0]


def test_a_lost_command_is_counted_and_never_applied():
    intake = _intake(loss=1.0)
    intake.count.state_published()
    assert intake.receive(np.array([5.0, 5.0]), 1.0)[0] == "lost"
    assert intake.faults.lost == 1 and not intake.u_hold.any()
