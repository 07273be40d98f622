"""The controller node refuses unusable joint states, naming the topic, and sends nothing."""
from __future__ import annotations

import numpy as np
import pytest
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from robotctl_ros.kernels.steps import LAST_NS
from robotctl_ros.nodes.controller_node import ControllerNode
from robotctl_ros.scenario import load_scenario
from ros_helpers import RosHarness, clock_msg, joint_state_msg

NAMES = ("joint1", "joint2", "joint3")
MS = 1_000_000


@pytest.fixture
def rig(scenario_file):
    h = RosHarness(["--ros-args", "--params-file", str(scenario_file("scara_rbfnn_fsmc"))])
    ctrl = h.add(ControllerNode("rbfnn_fuzzy_smc", context=h.context))
    fake = h.add(Node("fake_plant", context=h.context))
    commands: list[list[float]] = []
    fake.create_subscription(Float64MultiArray, "commands/effort",
                             lambda m: commands.append(list(m.data)), 100)
    pub = fake.create_publisher(JointState, "joint_states", 100)
    clock = fake.create_publisher(Clock, "/clock", 10)
    assert h.spin_until(lambda: pub.get_subscription_count() > 0 and
                        clock.get_subscription_count() > 0 and
                        ctrl.pub_command.get_subscription_count() > 0)
    yield h, ctrl, pub, clock, commands
    h.close()


def test_answers_each_stamp_once_and_matches_by_name(rig, scenario_file):
    h, ctrl, pub, _, commands = rig
    scenario = scenario_file("scara_rbfnn_fsmc")
    pub.publish(joint_state_msg(0, NAMES, [0.1, 0.2, 0.3], [0.0, 0.0, 0.0]))
    assert h.spin_until(lambda: len(commands) == 1)
    pub.publish(joint_state_msg(0, NAMES, [0.1, 0.2, 0.3], [0.0, 0.0, 0.0]))  # re-sent
    h.spin_for(0.2)
    assert len(commands) == 1
    # the same joints in another order, plus an extra joint, give the law the same q
    offline = load_scenario(scenario).controller()
    q = np.array([0.1, 0.2, 0.3])
    offline.step(0.0, q, np.zeros(3))
    expected = offline.step(0.001, q, np.zeros(3)).u
    pub.publish(joint_state_msg(MS, ("gripper", "joint3", "joint1", "joint2"),
                                [9.0, 0.3, 0.1, 0.2], [0.0, 0.0, 0.0, 0.0]))
    assert h.spin_until(lambda: len(commands) == 2)
    # ... and the command goes out in the controller's joint_names order (the receiver's,
    # ros2_control's forward-command convention), whatever order joint_states had
    np.testing.assert_array_equal(commands[1], expected)


@pytest.mark.parametrize("msg, problem", [
    (joint_state_msg(MS, ("joint1", "joint2"), [0.0, 0.0], [0.0, 0.0]),
     r"joint_states: joints \['joint3'\] missing"),
    (joint_state_msg(MS, NAMES, [0.0, float("nan"), 0.0], [0.0] * 3),
     r"joint_states: non-finite position"),
    (joint_state_msg(MS, NAMES, [0.0] * 3, [0.0, float("inf"), 0.0]),
     r"joint_states: non-finite"),
    (joint_state_msg(MS, NAMES, [0.0] * 2, [0.0] * 3),
     r"joint_states: 3 names but 2 positions"),
    (joint_state_msg(MS, NAMES, [0.0] * 3),
     r"joint_states: 3 names but 3 positions and 0 velocities"),
])
def test_bad_state_refused(rig, msg, problem):
    h, ctrl, pub, _, commands = rig
    pub.publish(msg)
    assert h.spin_until(lambda: ctrl.rejected == 1)
    assert __import__("re").search(problem, ctrl.last_rejection), ctrl.last_rejection
    h.spin_for(0.1)
    assert commands == []


def test_stale_state_refused(rig):
    h, ctrl, pub, clock, commands = rig
    clock.publish(clock_msg(10_000 * MS))
    assert h.spin_until(lambda: ctrl.get_clock().now().nanoseconds == 10_000 * MS)
    pub.publish(joint_state_msg(2_000 * MS, NAMES, [0.0] * 3, [0.0] * 3))
    assert h.spin_until(lambda: ctrl.rejected == 1)
    assert "joint_states: stale sample (stamp 2.000000 s is 8.000 s old" in ctrl.last_rejection
    pub.publish(joint_state_msg(9_900 * MS, NAMES, [0.0] * 3, [0.0] * 3))  # fresh enough
    assert h.spin_until(lambda: len(commands) == 1)


def test_parameters_declared_with_units_read_only_but_the_live_ones(rig):
    """Every schema parameter is a declared ROS parameter carrying its unit; those that fix
    the node's structure are read-only (docs/tuning.md: the live ones)."""
    from rclpy.parameter import Parameter
    _, ctrl, _, _, _ = rig
    assert list(ctrl.get_parameter("law.lam").value) == [2.5, 3.0, 14.0]
    assert ctrl.get_parameter("law.kind").value == "rbfnn_fuzzy_smc"
    lam, kind, period = ctrl.describe_parameters(["law.lam", "law.kind", "period_s"])
    assert not lam.read_only and "[1/s]" in lam.description
    assert kind.read_only and period.read_only and "[s]" in period.description
    result = ctrl.set_parameters([Parameter("period_s", value=0.002)])[0]
    assert not result.successful and ctrl.get_parameter("period_s").value == 0.001


def test_discovery_races_lose_no_command_and_duplicate_none(scenario_file):
    """No subscriber matched: the sample is not answered and the law not stepped. A re-send of
    the last answered sample is answered again (same command, law not stepped) only when a
    subscriber was matched after the answer; otherwise it stays unanswered."""
    h = RosHarness(["--ros-args", "--params-file", str(scenario_file("scara_rbfnn_fsmc"))])
    try:
        ctrl = h.add(ControllerNode("rbfnn_fuzzy_smc", context=h.context))
        fake = h.add(Node("fake_plant", context=h.context))
        pub = fake.create_publisher(JointState, "joint_states", 100)
        clock = fake.create_publisher(Clock, "/clock", 10)   # a simulator's clock, at 0
        assert h.spin_until(lambda: pub.get_subscription_count() > 0 and
                            clock.get_subscription_count() > 0)
        state0 = joint_state_msg(0, NAMES, [0.1, 0.2, 0.3], [0.0, 0.0, 0.0])
        pub.publish(state0)
        h.spin_for(0.2)
        assert ctrl.loop.stepper.proto[LAST_NS] == -1  # nobody listens: not answered, nor stepped
        first: list[list[float]] = []
        fake.create_subscription(Float64MultiArray, "commands/effort",
                                 lambda m: first.append(list(m.data)), 100)
        assert h.spin_until(lambda: ctrl.pub_command.get_subscription_count() == 1)
        pub.publish(state0)  # the plant's re-send
        assert h.spin_until(lambda: len(first) == 1)
        law_state = [np.copy(x) for x in np.atleast_1d(ctrl.loop.state)]
        pub.publish(state0)  # re-sent again, nobody new: no duplicate
        h.spin_for(0.2)
        assert len(first) == 1
        late = h.add(Node("late_plant", context=h.context))
        second: list[list[float]] = []
        late.create_subscription(Float64MultiArray, "commands/effort",
                                 lambda m: second.append(list(m.data)), 100)
        assert h.spin_until(lambda: ctrl.pub_command.get_subscription_count() == 2)
        pub.publish(state0)  # a subscriber joined after the answer: it gets the same command
        assert h.spin_until(lambda: len(second) == 1)
        assert second[0] == first[0] and len(first) == 2 and first[1] == first[0]
        for before, after in zip(law_state, np.atleast_1d(ctrl.loop.state), strict=True):
            np.testing.assert_array_equal(before, after)
    finally:
        h.close()
