"""The nonlinear observer of seed 002 (eq. 38): pure, in closed loop, and as a ROS node that
refuses unusable input."""
from __future__ import annotations

import re

import numpy as np
import pytest
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from robotctl_ros.nodes.observer_node import ObserverNode
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario
from ros_helpers import RosHarness, clock_msg, joint_state_msg

NAMES = ("hub", "mode1", "mode2")
MS = 1_000_000


@pytest.fixture(scope="module")
def pd_run():
    from conftest import CONFIG
    scenario = load_scenario(CONFIG / "flexible_pd_observer.yaml")
    return scenario, simulate(scenario, 2.0)


def test_estimate_converges_within_one_second_from_a_wrong_start(pd_run):
    """x̂(0) = 0 while θ̇(0) = 0.1 rad/s: the rate error ‖q̇ - q̇̂‖ stays below 1 % of its
    initial value from t < 1 s on (seed 002: 'less than one second'), in closed loop with the
    PD that uses the estimate."""
    _, rec = pd_run
    err = np.linalg.norm(rec.dq - rec.dq_est, axis=1)
    settled = rec.t[np.flatnonzero(err > 0.01 * err[0])[-1] + 1]
    print(f"\n1 % settling {settled:.4f} s, peak {err.max():.3f}, at 1 s "
          f"{err[rec.t.searchsorted(1.0)]:.2e} (initial {err[0]})")
    assert err[0] == pytest.approx(0.1) and settled < 1.0


def test_linearised_error_dynamics_stay_in_the_left_half_plane(pd_run):
    """Fig. 3: max Re eig A(x̂(t)) < 0 along the run (every 10 ms)."""
    scenario, rec = pd_run
    obs = scenario.observer()
    worst = max(np.linalg.eigvals(obs.error_matrix(rec.q[k], rec.dq_est[k])).real.max()
                for k in range(0, rec.t.size, 100))
    print(f"\nmax Re eig A(x̂) = {worst:.3f} 1/s")
    assert worst < -5.0


def test_repeated_stamp_gives_the_same_estimate_and_time_cannot_go_back(pd_run):
    scenario, _ = pd_run
    obs = scenario.observer()
    obs.step(0, np.array([0.2, 0.0, 0.0]), 0.0)
    a = obs.step(100_000, np.array([0.2001, 0.0, 0.0]), 18.0).copy()
    np.testing.assert_array_equal(obs.step(100_000, np.array([0.2001, 0.0, 0.0]), 18.0), a)
    with pytest.raises(ValueError, match="precedes"):
        obs.step(50_000, np.array([0.2, 0.0, 0.0]), 0.0)


@pytest.fixture
def rig(scenario_file):
    h = RosHarness(["--ros-args", "--params-file",
                    str(scenario_file("flexible_pd_observer"))])
    node = h.add(ObserverNode(context=h.context))
    fake = h.add(Node("fake_plant", context=h.context))
    got: list[JointState] = []
    fake.create_subscription(JointState, "observer/joint_states", got.append, 100)
    pub = fake.create_publisher(JointState, "joint_states", 100)
    clock = fake.create_publisher(Clock, "/clock", 10)
    assert h.spin_until(lambda: pub.get_subscription_count() > 0 and
                        node.pub.get_subscription_count() > 0)
    yield h, node, pub, clock, got
    h.close()


def test_node_publishes_the_pure_observers_estimate(rig, scenario_file):
    h, node, pub, _, got = rig
    pure = load_scenario(scenario_file("flexible_pd_observer")).observer()
    for k, (q, u) in enumerate([([0.2, 0.0, 0.0], 0.0), ([0.2001, 1e-4, 0.0], 18.0)]):
        pub.publish(joint_state_msg(k * MS // 10, NAMES, q, effort=[u, 0.0, 0.0]))
        assert h.spin_until(lambda k=k: len(got) == k + 1)
        expected = pure.step(k * MS // 10, np.array(q), u)
        np.testing.assert_array_equal(got[-1].velocity, expected[3:])
        assert list(got[-1].position) == q and len(got[-1].velocity) == 3
    pub.publish(joint_state_msg(MS // 10, NAMES, [0.2001, 1e-4, 0.0], effort=[18.0, 0, 0]))
    assert h.spin_until(lambda: len(got) == 3)  # a re-sent stamp: the same estimate again
    np.testing.assert_array_equal(got[2].velocity, got[1].velocity)


@pytest.mark.parametrize("msg, problem", [
    (joint_state_msg(MS, NAMES, [0.2, float("nan"), 0.0], effort=[1.0, 0.0, 0.0]),
     r"joint_states: non-finite position"),
    (joint_state_msg(MS, NAMES, [0.2, 0.0, 0.0]),
     r"joint_states: 3 names but 0 efforts \(the applied input is needed\)"),
    (joint_state_msg(MS, NAMES, [0.2, 0.0, 0.0], effort=[float("inf"), 0.0, 0.0]),
     r"joint_states: non-finite effort"),
    (joint_state_msg(MS, ("hub", "mode1"), [0.2, 0.0], effort=[1.0, 0.0]),
     r"joint_states: joints \['mode2'\] missing"),
])
def test_bad_input_is_reported_and_nothing_published(rig, msg, problem):
    h, node, pub, _, got = rig
    before = node.observer.x_hat.copy()
    pub.publish(msg)
    assert h.spin_until(lambda: node.rejected == 1)
    assert re.search(problem, node.last_rejection), node.last_rejection
    h.spin_for(0.1)
    assert got == [] and np.array_equal(node.observer.x_hat, before)


def test_stale_input_is_refused(rig):
    h, node, pub, clock, got = rig
    clock.publish(clock_msg(10_000 * MS))
    assert h.spin_until(lambda: node.get_clock().now().nanoseconds == 10_000 * MS)
    pub.publish(joint_state_msg(2_000 * MS, NAMES, [0.2, 0.0, 0.0], effort=[0.0, 0.0, 0.0]))
    assert h.spin_until(lambda: node.rejected == 1)
    assert "joint_states: stale sample (stamp 2.000000 s is 8.000 s old" in node.last_rejection
    h.spin_for(0.1)
    assert got == []
    pub.publish(joint_state_msg(9_900 * MS, NAMES, [0.2, 0.0, 0.0], effort=[0.0, 0.0, 0.0]))
    assert h.spin_until(lambda: len(got) == 1)
