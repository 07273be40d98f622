"""The safety layer over ROS (issue: safe on a real arm): commands in the receiver's joint
order whatever order joint_states uses, and a reactivation at 1 kHz on the wall clock that
answers the newest state, with a live plant."""
from __future__ import annotations

import os
import subprocess

import numpy as np
import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from conftest import CONFIG
from robotctl_ros.launch import command
from robotctl_ros.nodes.controller_node import ControllerNode
from robotctl_ros.nodes.plant_node import PlantNode
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario, with_values
from ros_helpers import NO_OVERLOAD_GUARD, RosHarness

#: a ros2_control-like driver's joint_states: another order, and a joint no command drives
DRIVER_ORDER = ("joint3", "gripper_finger", "joint1", "joint2")


def test_a_driver_listing_joints_in_another_order_with_an_extra_one_tracks_as_offline():
    """joint_states reordered (as joint_state_broadcaster or an alphabetical driver lists
    them) with a gripper joint added, through a relay: the controller's commands, in its own
    joint_names order with their label, are the offline run's bit for bit (the former
    "publisher's order" commands gave every joint another's torque)."""
    scenario = CONFIG / "scara_smc.yaml"
    h = RosHarness(["--ros-args", "--params-file", str(scenario),
                    "-p", "plant_sim:duration_s:=0.3"])
    try:
        plant = h.add(PlantNode(context=h.context))
        h.add(ControllerNode("smc", context=h.context, cli_args=[
            "--ros-args", "-r", "joint_states:=driver/joint_states"]))
        relay = h.add(Node("ros2_control_like_driver", context=h.context))
        out = relay.create_publisher(JointState, "driver/joint_states", 100)

        def reorder(msg: JointState) -> None:
            by_name = dict(zip(msg.name, zip(msg.position, msg.velocity, msg.effort,
                                                 strict=True), strict=True))
            by_name["gripper_finger"] = (0.02, 0.0, 0.0)
            msg.name = list(DRIVER_ORDER)
            msg.position, msg.velocity, msg.effort = (
                [by_name[j][i] for j in DRIVER_ORDER] for i in range(3))
            out.publish(msg)
        relay.create_subscription(JointState, "joint_states", reorder, 100)
        commands, labels = [], set()

        def on_command(m):
            commands.append(list(m.data))
            labels.add(m.layout.dim[0].label)
        relay.create_subscription(Float64MultiArray, "commands/effort", on_command, 1000)
        assert h.spin_until(lambda: plant.done, timeout_s=60.0), \
            (plant.sim.k, plant.commands.rejected, plant.commands.last_rejection)
        assert h.spin_until(lambda: len(commands) >= 300, timeout_s=10.0)
    finally:
        h.close()
    offline = simulate(load_scenario(scenario), 0.3)
    assert plant.commands.rejected == 0 and labels == {"joint1,joint2,joint3"}
    np.testing.assert_array_equal(np.array(commands[:300]), offline.u)


def _params(tmp_path, rate_hz: float) -> str:
    doc = yaml.safe_load((CONFIG / "scara_smc.yaml").read_text())
    for node in ("plant_sim", "controller"):
        doc[node]["ros__parameters"]["period_s"] = 1.0 / rate_hz
    doc["plant_sim"]["ros__parameters"].update(mode="realtime", wait_for_subscribers=1)
    doc["/**"]["ros__parameters"]["use_sim_time"] = False
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(doc))
    return str(path)


@pytest.mark.wallclock
@pytest.mark.slow
def test_a_reactivation_at_1_khz_answers_the_newest_state_at_once(tmp_path):
    """Realtime plant and controller as processes at 1 kHz; three times deactivate, wait, and
    activate again while the plant keeps publishing: the first state answered after each
    activation is two periods old or less on the controller's clock (the median of three; the
    controller reports each on /diagnostics), and commands flow again. Before: from the
    second activation on the states were refused as stale (the plant's wall stamps had
    fallen behind by every skipped deadline) or answered 40-130 ms late. (10 kHz does not
    fit a topic loop here: plant_sim's own tick took 116 µs at p50 against the 100 µs period,
    and its overload guard stops it.)"""
    rate_hz = 1000.0
    params = _params(tmp_path, rate_hz)
    env = dict(os.environ)
    # (the plant's overload guard off: a clean-clone CI run once had the host stall the plant
    # for 6 % of its deadlines, and the guard stopped it before the third reactivation; the
    # guard has its own tests, this one is about the controller's answers)
    procs = [subprocess.Popen(command(exe) + ["--ros-args", "--params-file", params,
                                              *NO_OVERLOAD_GUARD],
                              stdout=open(tmp_path / f"{exe}.log", "w"),
                              stderr=subprocess.STDOUT, env=env)
             for exe in ("plant_sim", "smc")]
    h = RosHarness()
    try:
        probe = h.add(Node("probe", context=h.context))
        status: dict[str, str] = {}

        def on_diagnostics(msg: DiagnosticArray) -> None:
            for s in msg.status:
                if s.name.startswith("controller"):
                    status.update({kv.key: kv.value for kv in s.values})
        probe.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 10)
        change = probe.create_client(ChangeState, "/controller/change_state")

        def transition(tid: int) -> bool:
            assert h.spin_until(change.service_is_ready, timeout_s=30.0)
            future = change.call_async(ChangeState.Request(transition=Transition(id=tid)))
            assert h.spin_until(future.done, timeout_s=10.0)
            return future.result().success

        assert h.spin_until(lambda: status.get("activations") == "1" and
                            status.get("first_answer_age_us") not in (None, "none"),
                            timeout_s=60.0), status
        ages = []
        for i in range(3):
            assert transition(Transition.TRANSITION_DEACTIVATE)
            h.spin_for(1.0)                          # the plant goes on publishing
            assert transition(Transition.TRANSITION_ACTIVATE)
            assert h.spin_until(lambda i=i: status.get("activations") == str(i + 2) and
                                status.get("first_answer_age_us") not in (None, "none"),
                                timeout_s=10.0), status
            ages.append(float(status["first_answer_age_us"]))
            before = int(float(status["samples"]))
            h.spin_for(1.5)
            assert int(float(status["samples"])) > before + 500, status   # commands flow
        # two periods, as the median of the three (a shared 2-core host adds a scheduling
        # delay now and then: CI once measured [926.8, 2283.7, 1339.3] µs); the backlog this
        # removed made them 40-130 ms, growing, then stale
        assert sorted(ages)[1] <= 2e6 / rate_hz and max(ages) <= 5e6 / rate_hz, ages
    finally:
        h.close()
        for proc in procs:
            proc.send_signal(2)
        for proc in procs:
            try:
                proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                proc.kill()
    print(f"first answers after reactivation: {ages} µs old")


def test_the_soft_start_and_the_limits_in_lockstep_equal_offline(tmp_path):
    """The approach from 1 rad away with effort and slew limits: the lockstep ROS run is the
    offline run bit for bit (the same safety kernels in the node and the compiled loop)."""
    from test_lockstep_ros import assert_lockstep_equals_offline
    scenario = with_values(load_scenario(CONFIG / "scara_smc.yaml"), {
        "controller.approach_s": 0.5, "controller.limits.effort": [55.0, 35.0, 90.0],
        "controller.limits.effort_rate": [1e4, 1e4, 2e4]})
    assert_lockstep_equals_offline(scenario, tmp_path, 1.0, 1000)
