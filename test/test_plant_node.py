"""The plant node: lockstep pairing, and refusal of bad commands with the state untouched."""
from __future__ import annotations

import time

import numpy as np
import pytest
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from robotctl_ros.kernels.steps import CLOCK
from robotctl_ros.nodes.conversions import stamp_ns
from robotctl_ros.nodes.plant_node import PlantNode
from robotctl_ros.scenario import load_scenario
from ros_helpers import NO_OVERLOAD_GUARD, RosHarness, plant_rig


@pytest.fixture
def rig(scenario_file):
    """A plant node (not started) and a fake controller that records the states it gets."""
    h = RosHarness(["--ros-args", "--params-file", str(scenario_file("scara_rbfnn_fsmc")),
                    "-p", "plant_sim:autostart:=false", "-p", "plant_sim:duration_s:=0.05"])
    plant = h.add(PlantNode(context=h.context))
    fake = h.add(Node("fake_controller", context=h.context))
    states: list[JointState] = []  # one per sample stamp (lockstep re-sends dropped)
    raw: list[JointState] = []       # every message received

    def on_state(msg):
        raw.append(msg)
        if not states or stamp_ns(msg.header.stamp) > stamp_ns(states[-1].header.stamp):
            states.append(msg)

    fake.create_subscription(JointState, "joint_states", on_state, 100)
    pub = fake.create_publisher(Float64MultiArray, "commands/effort", 100)
    assert h.spin_until(lambda: pub.get_subscription_count() > 0 and
                        plant.pub_state.get_subscription_count() > 0)
    yield h, plant, pub, states, raw
    h.close()


def send(pub, values):
    msg = Float64MultiArray()
    msg.data = [float(v) for v in values]
    pub.publish(msg)


def test_each_command_answers_the_outstanding_sample(rig):
    h, plant, pub, states, raw = rig
    send(pub, [1.0, 2.0, 3.0])  # before start: no outstanding sample
    assert h.spin_until(lambda: plant.lockstep.pairing.unsolicited == 1)
    assert plant.sim.k == 0
    plant.start()
    for k in range(50):
        assert h.spin_until(lambda k=k: len(states) == k + 1), f"no state for sample {k}"
        assert stamp_ns(states[k].header.stamp) == k * 1_000_000
        if k > 0:  # effort of sample k is the command that answered sample k-1
            assert list(states[k].effort) == [float(k - 1), -float(k - 1), 0.5]
        send(pub, [float(k), -float(k), 0.5])
    assert h.spin_until(lambda: plant.done)
    assert plant.sim.k == 50 and len(states) == 50
    send(pub, [0.0, 0.0, 0.0])  # after the last sample: refused, no integration
    assert h.spin_until(lambda: plant.lockstep.pairing.unsolicited == 2)
    assert plant.sim.k == 50


@pytest.mark.parametrize("values, problem", [
    ([float("nan"), 0.0, 0.0], r"commands/effort: non-finite value nan for joint1 \(index 0\)"),
    ([0.0, float("inf"), 0.0], r"commands/effort: non-finite value inf for joint2"),
    ([0.0, 0.0], r"commands/effort: expected 3 values \(joint1, joint2, joint3\), got 2"),
    ([0.0, 0.0, 0.0, 0.0], r"commands/effort: expected 3 values .* got 4"),
    ([], r"commands/effort: expected 3 values .* got 0"),
])
def test_bad_command_refused_state_untouched(rig, values, problem):
    h, plant, pub, states, raw = rig
    plant.start()
    assert h.spin_until(lambda: len(states) == 1)
    x0, k0 = plant.sim.x.copy(), plant.sim.k
    send(pub, values)
    assert h.spin_until(lambda: plant.commands.rejected == 1)
    assert plant.commands.last_rejection and __import__("re").search(
        problem, plant.commands.last_rejection)
    assert np.array_equal(plant.sim.x, x0) and plant.sim.k == k0
    assert plant.lockstep.pairing.outstanding
    send(pub, [0.0, 0.0, 0.0])  # a valid command then answers the same sample
    assert h.spin_until(lambda: plant.sim.k == k0 + 1)


def test_lockstep_resends_until_answered(rig):
    h, plant, pub, states, raw = rig
    plant.start()
    assert h.spin_until(lambda: len(raw) >= 2, timeout_s=5.0)
    assert {stamp_ns(s.header.stamp) for s in raw} == {0}  # the same sample, re-sent
    assert plant.sim.k == 0


@pytest.mark.wallclock   # (wall clock: not in the oldest-versions subset, which runs at nice 19)
def test_realtime_mode_holds_the_latest_command(scenario_file):
    """Realtime: the plant ticks on the wall clock whether or not commands arrive, and applies
    the latest valid command (zero-order hold) over each period."""
    from robotctl_ros.nodes.controller_node import ControllerNode
    # the law's kernels loaded (or compiled, on an empty cache) before the plant ticks: built
    # later in this one thread, a cold compile would stall the ticks for seconds and leave
    # states older than the controller's state_timeout_s
    load_scenario(scenario_file("scara_rbfnn_fsmc")).controller()
    h = RosHarness(["--ros-args", "--params-file", str(scenario_file("scara_rbfnn_fsmc")),
                    "-p", "plant_sim:mode:=realtime", "-p", "plant_sim:period_s:=0.01",
                    "-p", "use_sim_time:=false",
                    "-p", "controller:period_s:=0.01", "-p", "plant_sim:duration_s:=0.5",
                    *NO_OVERLOAD_GUARD])
    try:
        plant = h.add(PlantNode(context=h.context))
        fake = h.add(Node("observer", context=h.context))
        states: list[JointState] = []
        fake.create_subscription(JointState, "joint_states", states.append, 100)
        assert h.spin_until(lambda: plant.sim.k >= 5, 10.0)  # ticks with no controller at all
        assert np.array_equal(plant.sim.u_applied, np.zeros(3))
        ctrl = h.add(ControllerNode("rbfnn_fuzzy_smc", context=h.context))
        assert h.spin_until(lambda: plant.done, 20.0)
        assert plant.sim.k == 50 and plant.commands.rejected == 0
        stamps = [stamp_ns(s.header.stamp) for s in states]
        assert stamps == sorted(set(stamps))  # one state per tick, in order
        # as a hardware driver: wall-clock stamps, the deadlines' (one period apart, or more
        # where deadlines were skipped: the controller built in this thread stalls the ticks),
        # no /clock
        gaps = np.diff(stamps)
        assert stamps[0] > 1_700_000_000 * 10**9 and not (gaps % 10_000_000).any()
        assert (gaps // 10_000_000 - 1).sum() <= plant.deadline.skipped
        assert CLOCK not in plant.telemetry and plant.count_publishers("/clock") == 0
        assert ctrl.rejected == 0 and np.any(plant.sim.u_applied != 0.0)  # commands applied
    finally:
        h.close()


@pytest.mark.wallclock   # (wall clock: the trip within 0.4 s of the controller's end)
@pytest.mark.parametrize("safe", ["zero", "hold"])
def test_realtime_watchdog_applies_the_safe_command_and_releases_it(scenario_file, safe):
    """The controller (in its own context, as if in its own process) stops mid-run: within
    command_timeout_s the plant applies the safe command and says so; a restarted controller's
    commands release it."""
    from robotctl_ros.nodes.controller_node import ControllerNode
    args = ["--ros-args", "--params-file", str(scenario_file("scara_rbfnn_fsmc")),
            "-p", "plant_sim:mode:=realtime", "-p", "plant_sim:period_s:=0.005",
            "-p", "use_sim_time:=false",
            "-p", "controller:period_s:=0.005", "-p", "controller:state_timeout_s:=5.0",
            "-p", "plant_sim:command_timeout_s:=0.1", "-p", f"plant_sim:safe_command:={safe}",
            *NO_OVERLOAD_GUARD]
    world = RosHarness(args)
    plant = world.add(PlantNode(context=world.context))
    brains: list[RosHarness] = []

    def start_controller():
        brain = RosHarness(args)
        brain.add(ControllerNode("rbfnn_fuzzy_smc", context=brain.context))
        brains.append(brain)

    def spin_until(cond, timeout_s):
        deadline = time.monotonic() + timeout_s
        while not cond():
            if time.monotonic() > deadline:
                return False
            for h in [world] + [b for b in brains if b.context.ok()]:
                h.executor.spin_once(timeout_sec=0.001)
        return True
    try:
        start_controller()
        assert spin_until(lambda: plant.commands.watchdog.last_command_at is not None
                          and plant.sim.k > 40, 10)
        assert np.any(plant.realtime.held.u_hold != 0.0) and not plant.commands.watchdog.tripped
        brains[0].close()                      # the controller dies
        t0 = time.monotonic()
        assert spin_until(lambda: plant.commands.watchdog.tripped, 2.0)
        assert time.monotonic() - t0 < 0.1 + 0.3   # the timeout plus scheduling slack
        held = plant.realtime.held
        expected = np.zeros(3) if safe == "zero" else held.u_hold.copy()  # the last valid
        assert np.any(expected != 0.0) or safe == "zero"
        spin_until(lambda: False, 0.05)
        np.testing.assert_array_equal(plant.sim.u_applied, expected)
        start_controller()                     # restarted
        assert spin_until(lambda: not plant.commands.watchdog.tripped, 10.0)
        spin_until(lambda: False, 0.05)
        assert not np.array_equal(plant.sim.u_applied, expected)     # control resumed
    finally:
        for b in brains:
            b.close()
        world.close()


@pytest.mark.parametrize("safe", ["zero", "hold"])
def test_sustained_deadline_misses_stop_the_realtime_plant(scenario_file, safe):
    """The overload guard on the plant's loop: more than max_consecutive_misses late ticks
    apply the safe command and stop the run with the loop's figures (the process exits 1)."""
    h = RosHarness(["--ros-args", "--params-file", str(scenario_file("scara_smc")),
                    "-p", "plant_sim:mode:=realtime", "-p", "use_sim_time:=false",
                    "-p", "plant_sim:realtime.max_consecutive_misses:=3",
                    "-p", f"plant_sim:safe_command:={safe}"])
    try:
        plant = h.add(PlantNode(context=h.context))
        plant.realtime_tick(0)                     # starts (no readers awaited)
        plant.realtime.held.u_hold = np.array([1.0, 2.0, 3.0])  # (as if a controller had
        #                                                         commanded)
        for _ in range(3):
            plant.realtime_tick(600_000)           # 0.6 ms late at 1 kHz, three in a row
        assert not plant.done
        plant.realtime_tick(600_000)
        assert plant.done and plant.sim.k == 3
        assert plant.failure.startswith("plant_sim: realtime loop: 4 ticks in a row more than "
                                        "half a period late (> realtime."
                                        "max_consecutive_misses = 3")
        held = [0.0, 0.0, 0.0] if safe == "zero" else [1.0, 2.0, 3.0]
        assert f"the safe command '{safe}' {held} applied and the run stopped" in plant.failure
        assert plant.realtime.held.u_hold.tolist() == held
    finally:
        h.close()


def test_a_labelled_command_in_another_order_is_refused_naming_both_orders(rig):
    from std_msgs.msg import MultiArrayDimension
    h, plant, pub, states, raw = rig
    plant.start()
    assert h.spin_until(lambda: len(states) == 1)
    msg = Float64MultiArray(data=[1.0, 2.0, 3.0])
    msg.layout.dim = [MultiArrayDimension(label="joint2,joint1,joint3", size=3, stride=3)]
    pub.publish(msg)
    assert h.spin_until(lambda: plant.commands.rejected == 1) and plant.sim.k == 0
    assert plant.commands.last_rejection.startswith(
        "commands/effort: command labelled for the joints [joint2, joint1, joint3], this "
        "receiver takes [joint1, joint2, joint3] in that order")


def test_the_actuators_saturate_a_huge_command_and_the_plant_keeps_running(scenario_file):
    """One 1e308 command from anyone: applied at the actuators' limit, counted, no stop."""
    h, plant, _, states, pub = plant_rig(scenario_file("scara_rbfnn_fsmc"),
                                         "-p", "plant_sim:duration_s:=0.05",
                                         "-p", "plant_sim:limits.effort:=[80.0, 80.0, 40.0]")
    try:
        plant.start()
        assert h.spin_until(lambda: len(states) >= 1)
        send(pub, [1e308, -1e308, 1.0])
        assert h.spin_until(lambda: plant.sim.k == 1)
        np.testing.assert_array_equal(plant.sim.u_applied, [80.0, -80.0, 1.0])
        assert plant.status()["saturated"] == "1" and not plant.failure
        send(pub, [0.0, 0.0, 0.0])
        assert h.spin_until(lambda: plant.sim.k == 2) and np.isfinite(plant.sim.x).all()
    finally:
        h.close()


def test_the_periods_of_skipped_deadlines_are_integrated_with_the_held_command(scenario_file):
    """A realtime plant that stalled: the periods of the deadlines wholly past are integrated
    with the command held (the arm moves on, as a real one does), so the next sample published
    is the one its wall-clock stamp names, and its state the one of as many periods offline."""
    from plant_sim.simulator import Simulator
    from robotctl_ros.scenario import with_values
    h = RosHarness(["--ros-args", "--params-file", str(scenario_file("scara_smc")),
                    "-p", "plant_sim:mode:=realtime", "-p", "plant_sim:period_s:=0.01",
                    "-p", "plant_sim:autostart:=true", "-p", "use_sim_time:=false",
                    "-p", "controller:period_s:=0.01", *NO_OVERLOAD_GUARD])
    try:
        plant = h.add(PlantNode(context=h.context))
        states: list[JointState] = []
        h.add(Node("reader", context=h.context)).create_subscription(
            JointState, "joint_states", states.append, 100)
        mode, sim = plant.realtime, plant.sim
        mode.tick(0)                                 # sample 0 (no readers are waited for)
        mode.tick(0)                                 # sample 1
        mode.deadline.skipped += 3                   # a stall: three deadlines wholly past
        mode.tick(0)
        assert sim.k == 5
        assert h.spin_until(lambda: len(states) == 3)
        stamps = [stamp_ns(s.header.stamp) for s in states]
        assert np.diff(stamps).tolist() == [10_000_000, 40_000_000]   # 4 periods apart
        sim_params, model = with_values(load_scenario(scenario_file("scara_smc")),
                                        {"plant_sim.period_s": 0.01,
                                         "controller.period_s": 0.01}).plant()
        offline = Simulator(model, sim_params)
        for _ in range(5):
            offline.advance(np.zeros(3))             # (no controller: the zero command held)
        np.testing.assert_array_equal(sim.x, offline.x)
    finally:
        h.close()


def test_the_deadlines_wait_for_sample_0s_command(scenario_file):
    """A launched realtime plant (``wait_for_first_command``) publishes sample 0 and starts its
    deadlines once its command has come (the first message on each topic costs milliseconds;
    offline, sample 0's command acts over the first period): nothing is integrated before."""
    h = RosHarness(["--ros-args", "--params-file", str(scenario_file("scara_smc")),
                    "-p", "plant_sim:mode:=realtime", "-p", "plant_sim:period_s:=0.01",
                    "-p", "plant_sim:autostart:=true", "-p", "plant_sim:wait_for_subscribers:=1",
                    "-p", "plant_sim:wait_for_first_command:=true",
                    "-p", "use_sim_time:=false", "-p", "controller:period_s:=0.01",
                    *NO_OVERLOAD_GUARD])
    try:
        plant = h.add(PlantNode(context=h.context))
        fake = h.add(Node("fake_controller", context=h.context))
        states: list[JointState] = []
        fake.create_subscription(JointState, "joint_states", states.append, 100)
        pub = fake.create_publisher(Float64MultiArray, "commands/effort", 10)
        assert h.spin_until(lambda: plant.started, 10.0)
        t0 = time.monotonic()
        h.spin_until(lambda: False, 0.3)             # 30 periods, no answer
        assert plant.sim.k == 0 and len(states) == 1 and time.monotonic() - t0 < 2.0
        send(pub, [1.0, 2.0, 3.0])                   # sample 0's command: the clock starts
        assert h.spin_until(lambda: plant.sim.k >= 3, 5.0)
        np.testing.assert_array_equal(plant.sim.u_applied, [1.0, 2.0, 3.0])
    finally:
        h.close()
