"""The managed controller and observer over ROS: every lifecycle transition on the standard
lifecycle_msgs services, commands only while active, the time origin at activation, a
reactivation; QoS against reliable and best-effort publishers; a clock that does not run; and
wall-clock stamps from any epoch giving the simulator's trajectory."""
from __future__ import annotations

import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from plant_sim.simulator import Simulator
from robotctl_ros.nodes.controller_node import ControllerNode
from robotctl_ros.nodes.observer_node import ObserverNode
from robotctl_ros.scenario import load_scenario, with_overrides
from ros_helpers import RosHarness, joint_state_msg, wrench_msg

NAMES = ("joint1", "joint2", "joint3")
MS = 1_000_000
EPOCH_NS = 1_234_567_890_123_456_789   # any wall-clock epoch


def wall_ns() -> int:
    return time.time_ns()


class Rig:
    """A controller (or observer) node, a fake driver publishing joint_states, a listener of
    the commands, and a client of the node's lifecycle services."""

    def __init__(self, scenario: str, *extra: str, node=ControllerNode, state_qos=100,
                 law="rbfnn_fuzzy_smc", use_sim_time=False):
        args = ["--ros-args", "--params-file", scenario,
                "-p", f"use_sim_time:={str(use_sim_time).lower()}", *extra]
        self.h = RosHarness(args)
        self.node = self.h.add(node(law, context=self.h.context) if node is ControllerNode
                               else node(context=self.h.context))
        self.fake = self.h.add(Node("fake_driver", context=self.h.context))
        self.commands: list[list[float]] = []
        self.fake.create_subscription(Float64MultiArray, "commands/effort",
                                      lambda m: self.commands.append(list(m.data)), 100)
        self.pub = self.fake.create_publisher(JointState, "joint_states", state_qos)
        name = self.node.get_name()
        self.change = self.fake.create_client(ChangeState, f"/{name}/change_state")
        self.get = self.fake.create_client(GetState, f"/{name}/get_state")
        assert self.h.spin_until(lambda: self.change.service_is_ready()
                                 and self.get.service_is_ready())

    def call(self, client, request):
        future = client.call_async(request)
        assert self.h.spin_until(future.done), "lifecycle service did not answer"
        return future.result()

    def transition(self, label: str) -> bool:
        return self.call(self.change, ChangeState.Request(
            transition=Transition(label=label))).success

    def state(self) -> str:
        return self.call(self.get, GetState.Request()).current_state.label

    def connected(self) -> bool:
        return self.h.spin_until(lambda: self.pub.get_subscription_count() > 0 and
                                 self.node.pub_command.get_subscription_count() > 0)

    def send(self, t_ns: int, q=(0.1, 0.2, 0.3), dq=(0.0, 0.0, 0.0)) -> None:
        self.pub.publish(joint_state_msg(t_ns, NAMES, q, dq))

    def close(self):
        self.h.close()


@pytest.fixture
def rig(scenario_file):
    made = []

    def make(*extra, **kw):
        made.append(Rig(str(scenario_file(kw.pop("name", "scara_rbfnn_fsmc"))), *extra, **kw))
        return made[-1]
    yield make
    for r in made:
        r.close()


def test_every_transition_on_the_standard_services(rig, scenario_file):
    """configure, activate, deactivate (safe command once), activate again (fresh state, new
    time origin), deactivate, cleanup, shutdown: through lifecycle_msgs/srv/ChangeState as
    `ros2 lifecycle set` calls it; commands only while active."""
    r = rig("-p", "controller:autostart:=false")
    h, ctrl = r.h, r.node
    assert r.state() == "unconfigured" and ctrl.pub_command is None
    assert r.transition("configure") and r.state() == "inactive"
    assert r.connected()
    t0 = wall_ns()
    r.send(t0)
    h.spin_for(0.2)
    assert r.commands == [], "an inactive controller must not command"

    offline = load_scenario(scenario_file("scara_rbfnn_fsmc")).controller()
    q = np.array([0.1, 0.2, 0.3])
    expected = [offline.step(0.0, q, np.zeros(3)).u, offline.step(0.001, q, np.zeros(3)).u]
    assert r.transition("activate") and r.state() == "active"
    t1 = wall_ns()
    r.send(t1)
    assert h.spin_until(lambda: len(r.commands) == 1)   # (one at a time: a state queued
    r.send(t1 + MS)                                     # behind a newer one is dropped)
    assert h.spin_until(lambda: len(r.commands) == 2)
    np.testing.assert_array_equal(r.commands, expected)   # t = stamp - t1: 0 s, 1 ms
    assert ctrl.time_origin_ns == t1

    assert r.transition("deactivate") and r.state() == "inactive"
    assert h.spin_until(lambda: len(r.commands) == 3)
    assert r.commands[2] == [0.0, 0.0, 0.0]                # the safe command, once
    r.send(t1 + 2 * MS)
    h.spin_for(0.2)
    assert len(r.commands) == 3

    assert r.transition("activate")
    t2 = wall_ns()
    r.send(t2)
    assert h.spin_until(lambda: len(r.commands) == 4)
    np.testing.assert_array_equal(r.commands[3], expected[0])   # fresh state, t = 0 again
    assert ctrl.time_origin_ns == t2

    assert r.transition("deactivate")
    assert h.spin_until(lambda: len(r.commands) == 5) and r.commands[4] == [0.0, 0.0, 0.0]
    assert r.transition("cleanup")
    assert r.state() == "unconfigured" and ctrl.pub_command is None
    assert h.spin_until(lambda: r.pub.get_subscription_count() == 0)
    assert r.transition("configure") and r.transition("activate")   # a fresh loop again
    assert r.connected()
    assert r.transition("shutdown") and r.state() == "finalized"
    assert h.spin_until(lambda: len(r.commands) == 6) and r.commands[5] == [0.0, 0.0, 0.0]


def test_a_failed_transition_says_why_and_stays(rig):
    r = rig("-p", "controller:autostart:=false")
    assert not r.transition("activate")          # not configured: refused by the state machine
    assert r.state() == "unconfigured"


@pytest.mark.parametrize("state_qos, reliability", [
    (qos_profile_sensor_data, "best_effort"), (100, "reliable")])
def test_default_qos_matches_best_effort_and_reliable_publishers(rig, state_qos, reliability):
    r = rig(state_qos=state_qos)
    assert r.connected()
    assert r.fake.get_publishers_info_by_topic("/joint_states")[0].qos_profile.reliability \
        .name.lower() == reliability
    r.send(wall_ns())
    assert r.h.spin_until(lambda: len(r.commands) == 1)


def test_a_reliable_subscription_names_its_parameter_for_a_best_effort_driver(rig):
    r = rig("-p", "controller:qos.state.reliability:=reliable", state_qos=qos_profile_sensor_data)
    assert r.h.spin_until(lambda: r.node.qos_mismatches > 0)
    assert "joint_states" in r.node.last_qos_mismatch
    assert "qos.state.reliability" in r.node.last_qos_mismatch
    r.send(wall_ns())
    r.h.spin_for(0.2)
    assert r.commands == []


def test_sim_time_without_a_clock_is_refused_and_reported(rig):
    r = rig(use_sim_time=True)
    assert r.connected()
    diagnostics: list[DiagnosticArray] = []
    r.fake.create_subscription(DiagnosticArray, "/diagnostics", diagnostics.append, 10)
    r.send(wall_ns())
    assert r.h.spin_until(lambda: r.node.rejected == 1)
    assert "use_sim_time is true but nothing publishes /clock" in r.node.last_rejection
    assert r.node.intake.clock_status == "missing" and r.commands == []
    assert r.h.spin_until(lambda: any(s.level == DiagnosticStatus.ERROR for d in diagnostics
                                      for s in d.status), timeout_s=3.0)
    status = [s for d in diagnostics for s in d.status][-1]
    assert {kv.key: kv.value for kv in status.values}["clock"] == "missing"


def test_a_stamp_from_the_future_is_refused_and_the_next_ones_answered(rig):
    """More than one period ahead of the node clock is from the future (well inside
    state_timeout_s too); within a period is answered."""
    r = rig()
    assert r.connected()
    period_ns = round(r.node.loop.params.period_s * 1e9)
    assert 5 * period_ns < r.node.loop.params.state_timeout_s * 1e9
    for ahead_ns in (5_000 * MS, 5 * period_ns, period_ns + 200 * MS):
        before = r.node.rejected
        r.send(wall_ns() + ahead_ns)
        assert r.h.spin_until(lambda before=before: r.node.rejected == before + 1)
        assert "from the future" in r.node.last_rejection and "more than one period" in \
            r.node.last_rejection, r.node.last_rejection
    r.send(wall_ns() + period_ns // 2)
    assert r.h.spin_until(lambda: len(r.commands) == 1)
    r.send(wall_ns())
    assert r.h.spin_until(lambda: len(r.commands) == 1)
    r.send(wall_ns())
    assert r.h.spin_until(lambda: len(r.commands) == 2)


def test_observer_lifecycle_estimates_only_while_active(rig):
    r = rig("-p", "observer:autostart:=false", name="flexible_absmc_blf_observer",
            node=ObserverNode)
    estimates: list[JointState] = []
    r.fake.create_subscription(JointState, "observer/joint_states", estimates.append, 100)
    assert r.transition("configure") and r.transition("activate")
    names = r.node.joint_names
    pub = r.fake.create_publisher(JointState, "joint_states", 100)
    assert r.h.spin_until(lambda: pub.get_subscription_count() > 0 and
                          r.node.pub.get_subscription_count() > 0)
    t = wall_ns()
    zero = [0.0] * len(names)
    pub.publish(joint_state_msg(t, names, zero, effort=zero))
    assert r.h.spin_until(lambda: len(estimates) == 1)
    assert r.transition("deactivate")
    pub.publish(joint_state_msg(t + MS, names, zero, effort=zero))
    r.h.spin_for(0.2)
    assert len(estimates) == 1


@pytest.mark.parametrize("name, samples", [("scara_rbfnn_fsmc", 1000),
                                           ("two_link_flexible_impedance", 300)])
def test_wall_clock_stamps_from_any_epoch_give_the_simulators_trajectory(
        scenario_file, tmp_path, name, samples):
    """A driver stamping sample k at EPOCH + k·T (an arbitrary epoch): the laws see t = k·T, so
    the commands equal the offline loop's bit for bit, for a periodic reference (SCARA
    sinusoid) and for one with a start and an end (the two-link arm's quintic line)."""
    scen = with_overrides(load_scenario(scenario_file(name)), "plant_sim",
                          {"plant.external.on_s": 0.0} if "two_link" in name else {})
    params = scen.write_params_file(tmp_path / "params.yaml")
    sim_params, plant = scen.plant()
    loop = scen.controller()
    h = RosHarness(["--ros-args", "--params-file", str(params), "-p", "use_sim_time:=false",
                    "-p", "controller:state_timeout_s:=1.0e9"])   # stamps far from the wall
    try:
        ctrl = h.add(ControllerNode(loop.law.kind, context=h.context))
        fake = h.add(Node("fake_driver", context=h.context))
        got: list[np.ndarray] = []
        fake.create_subscription(Float64MultiArray, "commands/effort",
                                 lambda m: got.append(np.array(m.data)), 100)
        pub = fake.create_publisher(JointState, "joint_states", 100)
        wrench = fake.create_publisher(WrenchStamped, "wrench", 100)
        assert h.spin_until(lambda: pub.get_subscription_count() > 0 and
                            ctrl.pub_command.get_subscription_count() > 0 and
                            ("wrench" not in loop.law.reads or
                                 wrench.get_subscription_count() > 0))
        sim, ref_sim = Simulator(plant, sim_params), Simulator(scen.plant()[1], sim_params)
        for k in range(samples):
            stamp = EPOCH_NS + sim.t_ns
            q, dq = sim.measure()
            if "wrench" in loop.law.reads:
                wrench.publish(wrench_msg(stamp, plant.wrench(sim.t_ns * 1e-9, sim.x), "tool0"))
            pub.publish(joint_state_msg(stamp, plant.joint_names, q, dq))
            assert h.spin_until(lambda k=k: len(got) == k + 1), f"no command for sample {k}"
            # the offline loop, on its own simulator, at t = k·T
            q_ref, dq_ref = ref_sim.measure()
            reads_wrench = "wrench" in loop.law.reads
            w = plant.wrench(ref_sim.t_ns * 1e-9, ref_sim.x) if reads_wrench else None
            u_ref = loop.step(ref_sim.t_ns * 1e-9, q_ref, dq_ref, None, w).u
            np.testing.assert_array_equal(got[k], u_ref)
            sim.advance(got[k])
            ref_sim.advance(u_ref)
        assert ctrl.time_origin_ns == EPOCH_NS
    finally:
        h.close()


def test_the_hardware_overlay_turns_sim_time_and_autostart_off(scenario_file):
    """config/hardware/bringup.yaml after a scenario file: wall clock, managed start."""
    h = RosHarness(["--ros-args", "--params-file", str(scenario_file("scara_rbfnn_fsmc")),
                    "--params-file", str(scenario_file("hardware/bringup"))])
    try:
        ctrl = h.add(ControllerNode("rbfnn_fuzzy_smc", context=h.context))
        assert ctrl.get_parameter("use_sim_time").value is False
        assert not ctrl.get_clock().ros_time_is_active
        assert ctrl.lifecycle_state == "unconfigured" and ctrl.pub_command is None
    finally:
        h.close()


def test_a_backlog_of_states_is_dropped_and_only_the_newest_answered(rig):
    """States queued behind a newer one (a loop that fell behind, a reactivation) are never
    answered: the controller answers the present, and counts what it dropped."""
    r = rig()
    h, ctrl = r.h, r.node
    assert r.connected()
    t0 = wall_ns()
    for k in range(5):                       # published before the controller gets to them
        r.send(t0 + k * MS, q=(0.1 + k, 0.2, 0.3))
    time.sleep(0.2)
    assert h.spin_until(lambda: len(r.commands) >= 1)
    h.spin_for(0.2)
    assert len(r.commands) == 1 and ctrl.superseded == 4
    assert ctrl.time_origin_ns == t0 + 4 * MS          # the newest, answered first
    assert ctrl.status()["superseded"] == "4"


def test_a_state_beyond_a_soft_limit_sends_the_safe_command_once_and_deactivates(rig):
    r = rig("-p", "controller:limits.position_lower:=[-1.0, -1.0, -1.0]",
            "-p", "controller:limits.position_upper:=[1.0, 1.0, 1.0]",
            "-p", "controller:limits.velocity:=[5.0, 5.0, 5.0]")
    h, ctrl = r.h, r.node
    assert r.connected()
    t0 = wall_ns()
    r.send(t0)
    assert h.spin_until(lambda: len(r.commands) == 1) and any(r.commands[0])
    r.send(t0 + MS, dq=(0.0, -6.0, 0.0))
    assert h.spin_until(lambda: len(r.commands) == 2)
    assert r.commands[1] == [0.0, 0.0, 0.0] and r.state() == "inactive"
    assert ctrl.limit_stop.startswith("limits.velocity: joint2 measured at -6 rad/s or m/s, "
                                      "beyond its soft limit ±5 at t = 0.001000 s")
    r.send(t0 + 2 * MS, q=(0.1, 0.2, 1.5))
    h.spin_for(0.2)
    assert len(r.commands) == 2                           # nothing more while inactive
    assert r.transition("activate")
    r.send(wall_ns(), q=(0.1, 0.2, 1.5))
    assert h.spin_until(lambda: len(r.commands) == 3)
    assert r.commands[2] == [0.0, 0.0, 0.0] and r.state() == "inactive"
    assert "limits.position: joint3 measured at 1.5" in ctrl.limit_stop
