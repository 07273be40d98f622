"""The safety layer without DDS (issue: safe on a real arm): commands checkable by their joint
label, the one-commander lock, the actuator and soft limits, the soft start and ``hold``, the
plant's actuators; the compiled loop equal to the per-sample loop with all of it on."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import CONFIG, assert_records_equal
from plant_sim.protocol import CommanderLock
from plant_sim.simulator import CommandError, Simulator, check_command, command_label
from robotctl_ros.bag import cdr
from robotctl_ros.control.limits import LimitExceeded
from robotctl_ros.kernels.safety import approach, limit_command, state_beyond_limits
from robotctl_ros.params import ParameterError
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario, validate, with_values

NAMES = ("joint1", "joint2", "joint3")
SMC = load_scenario(CONFIG / "scara_smc.yaml")


# -- commands in the receiver's order ------------------------------------------------------------
def test_a_command_label_in_another_order_is_refused_naming_both_orders():
    with pytest.raises(CommandError, match=r"commands/effort: command labelled for the joints "
                       r"\[joint3, joint1, joint2\], this receiver takes \[joint1, joint2, "
                       r"joint3\] in that order"):
        check_command([1.0, 2.0, 3.0], NAMES, "commands/effort",
                      label=cdr.joint_label(("joint3", "joint1", "joint2")))
    with pytest.raises(CommandError, match=r"\[joint1, joint2\], this receiver"):
        check_command([1.0, 2.0, 3.0], NAMES, "commands/effort", label="joint1,joint2")
    for label in ("", cdr.joint_label(NAMES)):       # unlabelled (forward_command) or in order
        np.testing.assert_array_equal(check_command([1.0, 2.0, 3.0], NAMES, "c", label=label),
                                      [1.0, 2.0, 3.0])


def test_the_label_is_read_from_the_first_layout_dimension():
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension
    msg = Float64MultiArray(data=[0.0, 0.0])
    assert command_label(msg.layout) == ""
    msg.layout.dim = [MultiArrayDimension(label="a,b", size=2, stride=2)]
    assert command_label(msg.layout) == "a,b"


# -- one commander -------------------------------------------------------------------------------
def test_the_first_publisher_is_the_commander_and_a_second_stops_the_arm():
    lock = CommanderLock()
    assert lock.update([], 0.0) is None and lock.gid is None
    assert lock.update([("controller", b"A")], 0.0) is None and lock.node == "controller"
    lock.command()
    what, line = lock.update([("controller", b"A"), ("rogue", b"B")], 0.1)
    assert what == "stop" and "'rogue' besides the commander ('controller')" in line
    assert lock.update([("controller", b"A"), ("rogue", b"B")], 0.2) is None    # said once


def test_a_newcomer_takes_over_only_from_a_silent_commander_and_a_gone_one_frees_the_lock():
    lock = CommanderLock()
    lock.update([("controller", b"A")], 0.0)
    lock.command()
    # the commander was killed (its graph entry lingers), the watchdog tripped: a restart
    what, line = lock.update([("controller", b"A"), ("controller", b"C")], 1.0, silent=True)
    assert what == "handover" and lock.gid == b"C"
    assert lock.update([("controller", b"A"), ("controller", b"C")], 1.1) is None
    assert lock.update([("controller", b"C")], 1.2) is None                # the ghost gone
    assert lock.update([], 1.3) is None and lock.gid is None               # free again
    assert lock.update([("other", b"D")], 1.4) is None and lock.node == "other"
    # one that never commanded is silent: a newcomer takes over (a stale graph entry)
    assert lock.update([("other", b"D"), ("controller", b"E")], 1.5)[0] == "handover"
    # a restart whose first commands come before the graph names its node: still a handover
    lock.command()
    assert lock.update([("controller", b"E"), ("_NODE_NAME_UNKNOWN_", b"F")], 2.0,
                       silent=True) is None
    lock.command()                                    # (F's commands, the watchdog released)
    assert lock.update([("controller", b"E"), ("controller", b"F")], 2.1)[0] == "handover"


def test_several_before_any_lock_are_a_violation_only_if_they_stay():
    """The graph shows a destroyed node's publisher for a moment: two at once before any lock
    stop the arm only once they have both been there for grace_s."""
    lock = CommanderLock(grace_s=0.5)
    assert lock.update([("ghost", b"G"), ("controller", b"A")], 0.0) is None
    assert lock.update([("controller", b"A")], 0.2) is None and lock.node == "controller"
    crowded = CommanderLock(grace_s=0.5)
    assert crowded.update([("a", b"1"), ("b", b"2")], 0.0) is None
    assert crowded.update([("a", b"1"), ("b", b"2")], 0.6)[0] == "stop"


def test_an_endpoint_without_its_node_is_judged_once_its_node_is_known():
    """The graph shows a publisher being created or destroyed without its node for a moment:
    neither a commander nor a second one until it has a name."""
    lock = CommanderLock()
    assert lock.update([("_NODE_NAME_UNKNOWN_", b"G")], 0.0) is None and lock.gid is None
    assert lock.update([("controller", b"A")], 0.1) is None and lock.node == "controller"
    lock.command()
    assert lock.update([("_NODE_NAME_UNKNOWN_", b"H"), ("controller", b"A")], 0.2) is None
    assert lock.update([("intruder", b"H"), ("controller", b"A")], 0.3)[0] == "stop"


# -- the kernels ---------------------------------------------------------------------------------
def packed(n=3, effort=(), rate=(), lower=(), upper=(), velocity=(), margin=0.0,
           approach_s=0.0, relative=False):
    from robotctl_ros.control.limits import CommandLimits, pack
    return pack(CommandLimits(effort, rate, lower, upper, margin, velocity), n, approach_s,
                relative)


def test_no_limit_leaves_the_command_bit_for_bit():
    u = np.array([1e300, -3.3, np.pi])
    out = u.copy()
    assert limit_command(out, np.array([-1e300, 7.0, 0.1]), packed(), 1e-3) == 0
    assert np.array_equal(out, u)


def test_the_slew_then_the_effort_limit():
    pc = packed(effort=(10.0, 10.0, 10.0), rate=(1000.0, 1e6, 1000.0))
    u = np.array([1e308, -50.0, np.nan])
    assert limit_command(u, np.array([0.0, 0.0, 0.0]), pc, 1e-3) == 2
    np.testing.assert_array_equal(u[:2], [1.0, -10.0])     # 1000 N·m/s · 1 ms; then ±10
    assert np.isnan(u[2])                                   # left for the finite check


def test_state_limits_name_the_first_joint_beyond_them():
    pc = packed(lower=(-1.0, -1.0, -1.0), upper=(1.0, 1.0, 1.0), velocity=(2.0, 2.0, 2.0),
                margin=0.1)
    assert state_beyond_limits(np.array([0.89, -0.89, 0.0]), np.zeros(3), pc) == 0
    assert state_beyond_limits(np.array([0.0, 0.91, 0.0]), np.zeros(3), pc) == 2
    assert state_beyond_limits(np.zeros(3), np.array([0.0, 0.0, -2.5]), pc) == 3 + 3
    assert state_beyond_limits(np.zeros(3), np.full(3, np.nan), pc) == 0    # no rate sensors


def test_the_approach_starts_at_the_posture_at_rest_and_joins_the_trajectory_smoothly():
    big_t = 2.0
    pc = packed(approach_s=big_t)
    q0 = np.array([0.0, -0.5, 1.0])

    def reference(t):          # any smooth trajectory
        return (np.array([1.0 + np.sin(t), 0.3 * t, np.cos(2 * t)]),
                np.array([np.cos(t), 0.3, -2 * np.sin(2 * t)]),
                np.array([-np.sin(t), 0.0, -4 * np.cos(2 * t)]))

    def blended(t):
        q, dq, ddq = (a.copy() for a in reference(t))
        approach(t, pc, q0, q, dq, ddq)
        return q, dq, ddq
    q, dq, ddq = blended(0.0)
    np.testing.assert_array_equal(q, q0)
    np.testing.assert_array_equal(dq, 0.0)
    np.testing.assert_array_equal(ddq, 0.0)
    for t in (big_t, big_t + 0.5):                 # the trajectory itself from T on
        for a, b in zip(blended(t), reference(t), strict=True):
            np.testing.assert_array_equal(a, b)
    h = 1e-5                                       # q̇ and q̈ are the derivatives, continuous
    for t in (0.3, 1.0, 1.9, big_t - 2 * h):
        np.testing.assert_allclose((blended(t + h)[0] - blended(t - h)[0]) / (2 * h),
                                   blended(t)[1], atol=1e-6)
        np.testing.assert_allclose((blended(t + h)[1] - blended(t - h)[1]) / (2 * h),
                                   blended(t)[2], atol=1e-5)
    for a, b in zip(blended(big_t - 1e-9), reference(big_t), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-6)


def test_hold_keeps_the_first_posture():
    pc = packed(relative=True)
    q0 = np.array([0.2, -0.4, 1.1])
    q, dq, ddq = np.zeros(3), np.zeros(3), np.zeros(3)
    approach(5.0, pc, q0, q, dq, ddq)
    np.testing.assert_array_equal(q, q0)
    assert not dq.any() and not ddq.any()


# -- the loops -----------------------------------------------------------------------------------
SOFT_START = {"controller.approach_s": 1.5, "controller.limits.effort": [55.0, 35.0, 90.0],
              "controller.limits.effort_rate": [1e4, 1e4, 2e4]}


def holding(scenario, **values):
    """The scenario with the ``hold`` reference (its other reference keys dropped)."""
    nodes = dict(scenario.nodes)
    nodes["controller"] = {k: v for k, v in nodes["controller"].items()
                           if not k.startswith("reference.")} | {"reference.kind": "hold"}
    return with_values(validate(scenario.path, nodes), values)


@pytest.mark.parametrize("hold, overrides", [
    (False, SOFT_START),
    (True, {"controller.limits.effort": [5.0, 5.0, 5.0], "plant_sim.plant.q0": [0.3, -0.2, 0.1]}),
])
def test_compiled_equals_per_sample_with_limits_and_a_soft_start(hold, overrides):
    scenario = holding(SMC, **overrides) if hold else with_values(SMC, overrides)
    compiled = simulate(scenario, 2.0)
    per_sample = simulate(scenario, 2.0, per_sample=True)
    assert_records_equal(compiled, per_sample)
    assert compiled.signal_labels[-1] == "limited"
    if hold:                      # the posture at the first sample, held
        np.testing.assert_array_equal(compiled.qd, np.tile([0.3, -0.2, 0.1], (len(compiled.t), 1)))


def test_the_approach_from_1_rad_away_stays_within_the_limits_and_then_tracks():
    """The SCARA at rest with e(0) = -1 rad on every joint: the sign-SMC's full gain at once
    without a soft start, a bounded, smooth start with one."""
    hard = simulate(SMC, 4.0)
    soft = simulate(with_values(SMC, SOFT_START), 4.0)
    limit = np.array(SOFT_START["controller.limits.effort"])
    assert (np.abs(soft.u) <= limit).all()
    k = soft.signal_labels.index("limited")
    assert soft.signals[:, k].any()                 # the limits did act, and were counted
    # the first sample: the hard start jumps to its switching gain, the soft one slews from 0
    rate = np.array(SOFT_START["controller.limits.effort_rate"])
    assert np.abs(hard.u[0]).max() >= 40.0
    assert (np.abs(soft.u[0]) <= rate * 1e-3).all()
    assert (np.abs(np.diff(soft.u, axis=0)) <= rate * 1e-3 * (1 + 1e-12)).all()
    np.testing.assert_array_equal(soft.qd[0], [0.0, 0.0, 0.0])      # from the posture
    after = soft.t >= SOFT_START["controller.approach_s"]     # then it tracks, in the band
    assert np.abs(soft.q - soft.qd)[after].max() <= 0.02     # of claim A-C1


def test_a_soft_limit_stops_the_run_naming_the_joint_the_value_and_the_limit():
    scenario = with_values(SMC, {"controller.limits.position_lower": [-2.0, -2.0, -2.0],
                                 "controller.limits.position_upper": [2.0, 2.0, 0.8]})
    for per_sample in (False, True):
        with pytest.raises(LimitExceeded, match=r"limits.position: joint3 measured at 0.80\d* "
                           r"rad or m, outside its soft limits \[-2, 0.8\]"):
            simulate(scenario, 2.0, per_sample=per_sample)


@pytest.mark.parametrize("overrides, key", [
    ({"controller.limits.effort": [1.0, 2.0]}, "controller.limits.effort"),
    ({"controller.limits.position_lower": [0.0] * 3}, "controller.limits.position_upper"),
    ({"controller.limits.position_lower": [1.0] * 3, "controller.limits.position_upper":
      [1.5] * 3, "controller.limits.position_margin": 0.3},
     r"controller.limits.position_lower\[0\]"),
    ({"plant_sim.limits.effort": [1.0, 2.0]}, "plant_sim.limits.effort"),
])
def test_limits_of_the_wrong_size_or_order_name_their_key(overrides, key):
    with pytest.raises(ParameterError, match=key):
        with_values(SMC, overrides)


def test_the_plants_actuators_saturate_a_huge_command_count_it_and_keep_running():
    sim_params, plant = with_values(SMC, {"plant_sim.limits.effort": [50.0]}).plant()
    sim = Simulator(plant, sim_params)
    sim.advance(np.array([1e308, -1e308, 3.0]))
    np.testing.assert_array_equal(sim.u_applied, [50.0, -50.0, 3.0])
    sim.advance(np.array([1.0, 2.0, 3.0]))
    assert sim.saturated == 1 and np.isfinite(sim.x).all()
