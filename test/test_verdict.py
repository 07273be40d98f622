"""Whether a recorded run held (robotctl_ros.analysis.verdict): each way a run that ran to its
end can still have failed is one line naming what, where and when; a run that held has none."""
from __future__ import annotations

import pytest

from robotctl_ros.analysis.verdict import ANSWERED_SHARE, problems

HELD = {"duration_s": 2.0, "span_s": 1.999, "dt_s": 0.001, "samples": 2000,
        "loops": {"plant_sim:/plant_sim": {"samples": 2000, "failure": "none",
                                           "watchdog_trips": 0},
                  "controller:/controller": {"samples": 1999, "limit_stop": "none",
                                             "law_refused": 0}}}


def _with(node: str, **values) -> dict:
    metrics = {**HELD, "loops": {k: dict(v) for k, v in HELD["loops"].items()}}
    metrics["loops"][node].update(values)
    return metrics


def test_a_run_that_held_has_no_problems():
    assert problems(HELD, 2.0) == []


@pytest.mark.parametrize("node, values, expected", [
    ("plant_sim:/plant_sim", {"failure": "loop stopped: 120 deadline misses in a row"},
     "plant_sim: loop stopped: 120 deadline misses in a row"),
    ("controller:/controller", {"limit_stop": "q[2] = 2.1 rad beyond 2.0 rad at t = 0.8 s"},
     "controller stopped itself at a soft limit: q[2] = 2.1 rad beyond 2.0 rad at t = 0.8 s"),
    ("controller:/controller", {"law_refused": 3, "last_law_refusal": "M(q) singular"},
     "controller: its law refused 3 samples (the last: M(q) singular)"),
    ("plant_sim:/plant_sim", {"watchdog_trips": 2, "watchdog_first_s": 0.25},
     "plant_sim: the watchdog applied the safe command 2 times (no valid command for "
     "command_timeout_s; first at t = 0.25 s)"),
])
def test_each_cause_is_one_line_naming_the_node(node, values, expected):
    assert problems(_with(node, **values), 2.0) == [expected]


def test_a_controller_that_answered_too_few_states_did_not_keep_up():
    short = int(2000 * ANSWERED_SHARE) - 1
    (line,) = problems(_with("controller:/controller", samples=short), 2.0)
    assert line.startswith(f"the controller answered {short} of the plant's 2000 states")
    assert "did not keep up" in line
    assert problems(_with("controller:/controller", samples=int(2000 * ANSWERED_SHARE)),
                    2.0) == []


def test_a_record_shorter_than_asked_for_fails_but_the_last_period_is_allowed():
    assert problems({**HELD, "span_s": 2.0 - 0.001}, 2.0) == []
    (line,) = problems({**HELD, "span_s": 1.5, "samples": 1501}, 2.0)
    assert line == "the record covers 1.500 s of the 2 s asked for (1501 samples)"


def test_the_controllers_own_stop_comes_before_the_watchdog_it_caused():
    metrics = _with("controller:/controller", limit_stop="q[0] beyond its limit")
    metrics["loops"]["plant_sim:/plant_sim"]["watchdog_trips"] = 1
    first, second = problems(metrics, 2.0)      # (the plant's statistics come first)
    assert first.startswith("controller stopped itself")
    assert second.startswith("plant_sim: the watchdog")


def test_an_offline_run_without_node_statistics_is_judged_by_its_record_alone():
    assert problems({"duration_s": 1.0, "dt_s": 0.001, "samples": 1000}, 1.0) == []
