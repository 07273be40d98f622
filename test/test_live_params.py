"""``ros2 param set`` on running nodes (issue: tune while it runs), through the standard
rcl_interfaces services: validated with the start's schema, refused with the reason and nothing
changed, applied at the next sample, published on parameter_changes with that sample's stamp;
descriptors that show units and bounds; scheduled changes in lockstep equal to offline."""
from __future__ import annotations

import numpy as np
import pytest
from rcl_interfaces.msg import Parameter, ParameterEvent, ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, SetParameters
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from conftest import CONFIG
from robotctl_ros.bag.changes import decode
from robotctl_ros.bag.reader import read_topics, record_from_bag
from robotctl_ros.nodes.controller_node import ControllerNode
from robotctl_ros.nodes.inprocess import run_lockstep
from robotctl_ros.params import ParameterError
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario, with_values
from ros_helpers import RosHarness, clock_msg, joint_state_msg, plant_rig

NAMES = ("joint1", "joint2", "joint3")
MS = 1_000_000
SMC = CONFIG / "scara_smc.yaml"


def doubles(name: str, values) -> Parameter:
    return Parameter(name=name, value=ParameterValue(
        type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=list(values)))


def double(name: str, value: float) -> Parameter:
    return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                                     double_value=value))


class Tuner:
    """The client side of ``ros2 param set`` / ``describe`` on one node."""

    def __init__(self, h: RosHarness, node: Node, target: str):
        self.h = h
        self.set = node.create_client(SetParameters, f"/{target}/set_parameters")
        self.describe = node.create_client(DescribeParameters,
                                           f"/{target}/describe_parameters")
        assert h.spin_until(lambda: self.set.service_is_ready() and
                            self.describe.service_is_ready())

    def call(self, client, request):
        future = client.call_async(request)
        assert self.h.spin_until(future.done), "the parameter service did not answer"
        return future.result()

    def __call__(self, *params: Parameter):
        return self.call(self.set, SetParameters.Request(parameters=list(params))).results[0]


@pytest.mark.parametrize(("node", "extra", "key", "words"), [
    ("controller", ["-p", "controller:events.bad.t_s:=0.2",
                    "-p", "controller:events.bad.set.law.k:=[60.0, -1.0, 100.0]"],
     "controller.events.bad.set.law.k[1]", "(at t = 0.2 s) must be >= 0"),
    ("controller", ["-p", "controller:law.k:=[60.0, 1.0e308, 100.0]"],
     "controller.law.k[1]", "1e+308 is beyond ±1e+12"),
    ("plant_sim", ["-p", "plant_sim:duration_s:=1.0", "-p", "plant_sim:events.late.t_s:=1.5",
                   "-p", "plant_sim:events.late.set.plant.model.m:=[1.0, 1.0, 3.0]"],
     "plant_sim.events.late.t_s", "1.5 s is at or past the run's end"),
])
def test_a_node_started_by_hand_refuses_bad_values_and_events_at_start(node, extra, key, words):
    """Started by hand: a gain no arm has (1e308) is refused as in a file; a node's own
    scheduled change is validated as a live set would be, at start, and one past the run's end
    is refused, not left to run with no word."""
    from robotctl_ros.nodes.plant_node import PlantNode
    h = RosHarness(["--ros-args", "--params-file", str(SMC), *extra])
    try:
        with pytest.raises(ParameterError) as err:
            if node == "controller":
                ControllerNode("smc", context=h.context)
            else:
                PlantNode(context=h.context)
        assert err.value.key.removeprefix(f"{node}.") == key.removeprefix(f"{node}."), \
            str(err.value)
        assert words in str(err.value)
    finally:
        h.close()


@pytest.fixture
def controller_rig():
    h = RosHarness(["--ros-args", "--params-file", str(SMC)])
    ctrl = h.add(ControllerNode("smc", context=h.context))
    fake = h.add(Node("fake_plant", context=h.context))
    commands: list[list[float]] = []
    fake.create_subscription(Float64MultiArray, "commands/effort",
                             lambda m: commands.append(list(m.data)), 100)
    changes: list[ParameterEvent] = []
    fake.create_subscription(ParameterEvent, "parameter_changes", changes.append, 10)
    announced: list[ParameterEvent] = []      # rclpy's own, what a recorder records as well
    fake.create_subscription(ParameterEvent, "/parameter_events", announced.append, 100)
    pub = fake.create_publisher(JointState, "joint_states", 100)
    clock = fake.create_publisher(type(clock_msg(0)), "/clock", 10)
    assert h.spin_until(lambda: pub.get_subscription_count() > 0 and
                        ctrl.pub_command.get_subscription_count() > 0)
    yield h, ctrl, Tuner(h, fake, "controller"), pub, clock, commands, changes, announced
    h.close()


def test_a_gain_set_while_running_changes_the_command_from_the_next_sample(controller_rig):
    """The sign-SMC's |u| = K: 60/40/100 before, 30/20/50 from the first sample after the set;
    a bad value is refused with the reason and changes nothing; a structural one is read-only."""
    h, ctrl, tune, pub, clock, commands, changes, announced = controller_rig

    def sample(k: int) -> list[float]:
        clock.publish(clock_msg(k * MS))
        h.spin_for(0.05)
        pub.publish(joint_state_msg(k * MS, NAMES, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]))
        assert h.spin_until(lambda: len(commands) == k + 1)
        return commands[-1]

    assert np.abs(sample(0)).tolist() == [60.0, 40.0, 100.0]
    assert tune(doubles("law.k", [30.0, 20.0, 50.0])).successful
    assert np.abs(sample(1)).tolist() == [30.0, 20.0, 50.0]
    assert h.spin_until(lambda: len(changes) == 1)
    t_ns, node, values = decode(changes[0])
    assert (t_ns, node, values) == (MS, "/controller", {"law.k": [30.0, 20.0, 50.0]})
    refused = tune(doubles("law.k", [30.0, -1.0, 50.0]))
    assert not refused.successful and "controller.law.k[1]': must be >= 0.0" in refused.reason
    wrong_size = tune(doubles("law.lam", [1.0, 2.0]))
    assert not wrong_size.successful and "expected 3 values" in wrong_size.reason
    absurd = tune(doubles("law.k", [30.0, 1e308, 50.0]))      # (the schema's bound, as at start)
    assert not absurd.successful and "controller.law.k[1]': 1e+308 is beyond ±1e+12" in \
        absurd.reason
    assert np.abs(sample(2)).tolist() == [30.0, 20.0, 50.0]          # nothing changed
    fixed = tune(double("period_s", 0.002))
    assert not fixed.successful and "read-only" in fixed.reason
    assert ctrl.live.accepted == 1 and ctrl.live.refused == 3
    sets = [p.name for e in announced if e.node == "/controller" for p in e.changed_parameters]
    assert sets == ["law.k"]                  # the accepted set only, on /parameter_events


def test_descriptors_show_the_schema_and_only_live_values_are_writable(controller_rig):
    h, ctrl, tune, *_ = controller_rig
    d = {x.name: x for x in tune.call(tune.describe, DescribeParameters.Request(
        names=["law.k", "period_s", "law.kind", "limits.position_margin"])).descriptors}
    assert not d["law.k"].read_only and "N·m" in d["law.k"].description
    assert d["period_s"].read_only and d["law.kind"].read_only
    (r,) = d["period_s"].floating_point_range
    assert (r.from_value, r.to_value) == (1e-6, 10.0) and ">= 1e-06" in \
        d["period_s"].additional_constraints
    assert not d["limits.position_margin"].read_only


def test_a_plant_value_set_while_running_is_a_step_in_the_true_plant():
    h, plant, fake, states, pub = plant_rig(SMC, "-p", "plant_sim:duration_s:=0.01")
    try:
        changes: list[ParameterEvent] = []
        fake.create_subscription(ParameterEvent, "parameter_changes", changes.append, 10)
        tune = Tuner(h, fake, "plant_sim")
        plant.start()
        assert h.spin_until(lambda: len(states) >= 1)
        refused = tune(doubles("plant.model.m", [1.0, 0.0, 1.0]))
        assert not refused.successful and "plant_sim.plant.model.m" in refused.reason
        assert tune(doubles("plant.model.m", [1.0, 1.0, 3.0])).successful
        assert plant.plant.params.model.m == (1.0, 1.0, 1.0)      # not before the next sample
        pub.publish(Float64MultiArray(data=[1.0, 1.0, 1.0]))
        assert h.spin_until(lambda: len(changes) == 1)
        assert decode(changes[0]) == (MS, "/plant_sim", {"plant.model.m": [1.0, 1.0, 3.0]})
        assert plant.plant.params.model.m == (1.0, 1.0, 3.0) and plant.sim.k == 1
    finally:
        h.close()


def test_scheduled_changes_in_lockstep_equal_offline_and_are_in_the_bag(tmp_path):
    """A payload at 0.5 s in the true plant and a gain step at 0.8 s: the lockstep run over
    ROS is the offline run bit for bit, and its bag says when each took effect."""
    from test_retune import EVENTS
    scenario = with_values(load_scenario(SMC), EVENTS)
    offline = simulate(scenario, 1.0)
    ros = record_from_bag(run_lockstep(scenario, tmp_path / "bag", 1.0, timeout_s=60.0))
    for field in ("q", "dq", "u", "qd", "signals"):
        assert np.array_equal(getattr(ros, field), getattr(offline, field)), field
    recorded = [decode(m) for m in read_topics(tmp_path / "bag")["/parameter_changes"]]
    assert recorded == [(500 * MS, "/plant_sim", {"plant.model.m": [1.0, 1.0, 3.0]}),
                        (800 * MS, "/controller", {"law.k": [30.0, 20.0, 50.0]})]


@pytest.mark.slow
def test_the_in_process_loop_takes_a_gain_set_at_its_next_sample(tmp_path):
    """``ros2 param set /control_loop law.k``: validated with the scenario's checks, prepared
    off the deadlines, swapped into the compiled loop at the next sample, published with its
    stamp; the sign-SMC's |u| = K shows it."""
    from robotctl_ros.nodes.loop_node import ControlLoopNode
    params = load_scenario(SMC).write_params_file(tmp_path / "params.yaml")
    h = RosHarness(["--ros-args", "--params-file", str(params), "-p", "use_sim_time:=false",
                    "-p", f"control_loop:scenario:={params}"])
    try:
        node = h.add(ControlLoopNode(context=h.context))
        probe = h.add(Node("probe", context=h.context))
        changes: list[ParameterEvent] = []
        probe.create_subscription(ParameterEvent, "parameter_changes", changes.append, 10)
        tune = Tuner(h, probe, "control_loop")
        node.realtime_tick(0)                          # sample 0
        assert np.abs(node.cycle.sample().u).tolist() == [60.0, 40.0, 100.0]
        refused = tune(doubles("law.k", [1.0, 1.0]))
        assert not refused.successful and "controller.law.k" in refused.reason
        assert tune(doubles("law.k", [30.0, 20.0, 50.0])).successful
        node.realtime_tick(0)                          # sample 1
        assert np.abs(node.cycle.sample().u).tolist() == [30.0, 20.0, 50.0]
        assert h.spin_until(lambda: len(changes) == 1)
        t_ns, who, values = decode(changes[0])
        assert who == "/control_loop" and values == {"law.k": [30.0, 20.0, 50.0]}
        assert t_ns == node._epoch_ns + 1_000_000
    finally:
        h.close()
