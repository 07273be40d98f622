"""The example driver's parts without a second process: the toy arm (brakes until the first
command, wall-clock integration with the command held) and the driver node's command checks
and watchdog."""
from __future__ import annotations

import numpy as np
import pytest
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from conftest import CONFIG
from plant_sim.integrators import rk4_zoh
from robotctl_ros.hardware.toy_arm import ToyArm
from robotctl_ros.nodes.driver_node import DriverNode
from robotctl_ros.params import ParameterError
from ros_helpers import RosHarness

MS = 1_000_000
SCARA = str(CONFIG / "scara_rbfnn_fsmc.yaml")


def test_toy_arm_stands_still_until_the_first_command_then_integrates_wall_time():
    arm = ToyArm.from_scenario(SCARA)
    x0 = arm.x.copy()
    q, dq, effort = arm.read(5_000 * MS)
    np.testing.assert_array_equal(arm.x, x0)          # brakes on: no time, no motion
    u = np.array([1.0, -2.0, 3.0])
    arm.write(u, 7_000 * MS)                          # released here: plant time 0
    arm.read(7_000 * MS + 2_500_000)                  # 2.5 ms later: 3 RK4 steps, u held
    expected = rk4_zoh(arm.plant.derivative, 0.0, x0, u, 2.5e-3, 3)
    np.testing.assert_array_equal(arm.x, expected)
    np.testing.assert_array_equal(arm.read(7_000 * MS + 2_500_000)[2], u)   # applied effort


def test_toy_scenario_without_a_plant_is_refused(write_yaml):
    path = write_yaml("controller:\n  ros__parameters:\n    period_s: 0.001\n")
    with pytest.raises(ParameterError, match="toy_scenario"):
        ToyArm.from_scenario(str(path))


def test_driver_refuses_bad_commands_and_its_watchdog_writes_the_safe_command():
    h = RosHarness(["--ros-args", "-p", f"toy_scenario:={SCARA}",
                    "-p", "command_timeout_s:=0.05"])
    try:
        driver = h.add(DriverNode(context=h.context))
        peer = h.add(Node("controller_stub", context=h.context))
        states: list[JointState] = []
        peer.create_subscription(JointState, "joint_states", states.append,
                                 qos_profile_sensor_data)   # the driver publishes best effort
        pub = peer.create_publisher(Float64MultiArray, "commands/effort", 100)
        assert h.spin_until(lambda: pub.get_subscription_count() > 0 and
                            driver.pub_state.get_subscription_count() > 0)
        driver.realtime_tick()          # best effort (sensor data): matched, so delivered
        assert h.spin_until(lambda: len(states) == 1)
        assert states[0].header.stamp.sec > 1_600_000_000    # wall clock, not sim time
        assert list(states[0].name) == ["joint1", "joint2", "joint3"]
        pub.publish(Float64MultiArray(data=[1.0, float("nan"), 0.0]))
        pub.publish(Float64MultiArray(data=[1.0, 2.0]))
        assert h.spin_until(lambda: driver.rejected == 2)
        assert driver.commands_in == 0
        pub.publish(Float64MultiArray(data=[1.0, 2.0, 3.0]))
        assert h.spin_until(lambda: driver.commands_in == 1)
        np.testing.assert_array_equal(driver.hw.u, [1.0, 2.0, 3.0])
        h.spin_for(0.1)                                       # > command_timeout_s silent
        driver.realtime_tick()
        assert driver.watchdog.trips == 1
        np.testing.assert_array_equal(driver.hw.u, [0.0, 0.0, 0.0])
        pub.publish(Float64MultiArray(data=[4.0, 5.0, 6.0]))  # released by the next command
        assert h.spin_until(lambda: driver.commands_in == 2)
        np.testing.assert_array_equal(driver.hw.u, [4.0, 5.0, 6.0])
    finally:
        h.close()


def labelled(values, names) -> Float64MultiArray:
    from std_msgs.msg import MultiArrayDimension
    msg = Float64MultiArray(data=list(values))
    msg.layout.dim = [MultiArrayDimension(label=",".join(names), size=len(names),
                                          stride=len(names))]
    return msg


def test_driver_takes_commands_in_its_order_and_one_commander():
    """A command labelled in another joint order is refused naming both orders (one labelled
    in the driver's order is applied); a second command publisher writes the safe command and
    stops the driver, naming its node."""
    h = RosHarness(["--ros-args", "-p", f"toy_scenario:={SCARA}"])
    try:
        driver = h.add(DriverNode(context=h.context))
        pub = h.add(Node("controller", context=h.context)).create_publisher(
            Float64MultiArray, "commands/effort", 100)
        assert h.spin_until(lambda: driver.commander.node == "controller")
        pub.publish(labelled([1.0, 2.0, 3.0], ("joint3", "joint2", "joint1")))
        assert h.spin_until(lambda: driver.rejected == 1) and driver.commands_in == 0
        pub.publish(labelled([1.0, 2.0, 3.0], ("joint1", "joint2", "joint3")))
        assert h.spin_until(lambda: driver.commands_in == 1)
        np.testing.assert_array_equal(driver.hw.u, [1.0, 2.0, 3.0])
        second = h.add(Node("teleop", context=h.context)).create_publisher(
            Float64MultiArray, "commands/effort", 100)
        assert h.spin_until(lambda: driver.done, timeout_s=5.0)
        assert "node 'teleop' besides the commander ('controller')" in driver.failure
        assert "the safe command [0.0, 0.0, 0.0] written" in driver.failure
        np.testing.assert_array_equal(driver.hw.u, [0.0, 0.0, 0.0])
        del second
    finally:
        h.close()
