"""Careless and hostile input, table by table: scenario values, params files, messages, the CLI
and signals. Each case asserts its outcome: a refusal naming the key, topic or value (never a
traceback or a silent result), and nothing lost (bags complete, no orphan processes)."""
from __future__ import annotations

import errno
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rclpy.node import Node
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from conftest import CONFIG, scenarios
from plant_sim.simulator import PlantDiverged, Simulator
from robotctl_ros.bag.writer import BagWriter
from robotctl_ros.cli import main
from robotctl_ros.nodes.controller_node import ControllerNode
from robotctl_ros.paramfile import load_params_file
from robotctl_ros.params import ParameterError
from robotctl_ros.scenario import load_scenario, validate
from ros_helpers import NO_OVERLOAD_GUARD, RosHarness

SCARA = CONFIG / "scara_rbfnn_fsmc.yaml"
SMALL = CONFIG / "scara_smc.yaml"
NAMES = ("joint1", "joint2", "joint3")
MS = 1_000_000

# -- one reading of every value: robotctl's parser == rcl's --------------------------------------
SCALARS = {"a": "1e-3", "b": "1.0e308", "c": "1.0e+3", "d": ".5", "e": "5.", "f": "1_000",
           "g": "0x10", "h": "yes", "i": "On", "j": '"1e-3"', "k": "inf", "l": ".inf",
           "m": "nan", "o": "+12", "p": "012", "q": "1:30", "r": "~", "s": "[1e-3, 2.0]",
           "t": "-0", "u": "1E5", "v": "'true'", "w": "NO", "z": "0.1e1", "y": "-.inf",
           "bare_y": "y", "bare_n": "N", "coordinates": "[x, 'y', phi_x]"}


def test_params_files_mean_the_same_to_robotctl_and_to_rcl(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("n:\n  ros__parameters:\n" + "".join(f"    {k}: {v}\n"
                                                        for k, v in SCALARS.items()))
    ctx = rclpy.Context()
    rclpy.init(context=ctx, args=["--ros-args", "--params-file", str(path)])
    try:
        node = Node("n", context=ctx)
        rcl = {k: p.value for k, p in node._parameter_overrides.items()}
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
    ours = load_params_file(path)["n"]
    assert set(rcl) == set(ours) == set(SCALARS)
    for key, value in rcl.items():
        mine = ours[key]
        value = list(value) if isinstance(value, (list, tuple)) or hasattr(value, "tolist") \
            else value
        assert type(mine) is type(value), (key, mine, value)
        assert mine == value or (isinstance(value, float) and math.isnan(value)
                                 and math.isnan(mine)), (key, mine, value)


def test_a_written_params_file_reads_back_as_written_by_rcl_too():
    """write_params_file quotes the strings rcl would take for a bool or a number."""
    from robotctl_ros.paramfile import RclDumper, RclLoader
    values = ["y", "n", "x", "yes", "1e3", "012", "phi_x", "1_000", ""]
    assert yaml.load(yaml.dump({"k": values}, Dumper=RclDumper), Loader=RclLoader)["k"] == \
        values


# -- scenario values: each refused, naming its key ------------------------------------------------
def with_value(node: str, key: str, value):
    nodes = load_params_file(SCARA)
    nodes[node] = {**nodes[node], key: value}
    return nodes


SCENARIO_CASES = [
    ("plant_sim", "period_s", 1e-9, "plant_sim.period_s': must be >= 1e-06"),
    ("controller", "period_s", 1e-9, "controller.period_s': must be >= 1e-06"),
    ("plant_sim", "plant.joint_names", ["joint1", "joint1", "joint3"], "repeats ['joint1']"),
    ("controller", "joint_names", ["joint1", "joint1", "joint3"], "repeats ['joint1']"),
    ("controller", "joint_names", ["joint2", "joint1", "joint3"], "differ from the plant's"),
    ("controller", "law.lam", [], "controller.law.lam"),
    ("controller", "law.lam", [1.0] * 20000, "holds at most 10000"),
    ("plant_sim", "plant.model.m", [1.0, float("inf"), 1.0], "must be finite"),
    ("robotctl", "duration_s", float("inf"), "robotctl.duration_s': must be finite"),
    ("robotctl", "max_samples", 0, "robotctl.max_samples': must be >= 1"),
    ("controller", "qos.state.reliability", "sometimes", "must be one of"),
    ("controller", "autostart", "yes please", "expected true/false"),
    # names: none empty or blank
    ("controller", "joint_names", ["joint1", "", "joint3"],
     "controller.joint_names[1]': empty or blank name ''"),
    ("plant_sim", "plant.joint_names", ["joint1", "  ", "joint3"],
     "plant_sim.plant.joint_names[1]': empty or blank name"),
    # timing: a whole number of periods, at least one; rates no faster than the samples
    ("robotctl", "duration_s", 0.0005, "robotctl.duration_s': 0.0005 s is shorter than one "
     "period (0.001 s)"),
    ("robotctl", "duration_s", 1.0005, "robotctl.duration_s': 1.0005 s is not a whole number "
     "of periods of 0.001 s"),
    ("plant_sim", "duration_s", 0.0025, "plant_sim.duration_s': 0.0025 s is not a whole"),
    # a gain whose command makes the run meaningless: named, not "the state left the range"
    # values no arm has: refused by the schema in every path (file, node, live set, event)
    ("controller", "law.k_max", [1e308, 1e308, 1e308], "controller.law.k_max[0]': 1e+308 is "
     "beyond ±1e+12"),
    ("plant_sim", "plant.model.m", [1.0, -1e13, 1.0], "plant_sim.plant.model.m[1]': "),
]


@pytest.mark.parametrize("node, key, value, problem", SCENARIO_CASES,
                         ids=[f"{c[0]}.{c[1]}" for c in SCENARIO_CASES])
def test_scenario_values_are_refused_naming_the_key(node, key, value, problem):
    with pytest.raises(ParameterError) as err:
        validate(SCARA, with_value(node, key, value))
    assert problem in str(err.value)


def test_a_first_command_that_throws_the_plant_out_names_the_law():
    """Values inside the bounds that make the run meaningless: the gain the law's largest."""
    nodes = load_params_file(SCARA)
    nodes["controller"] = {**nodes["controller"], "law.k_max": [1e12] * 3}
    nodes["plant_sim"] = {**nodes["plant_sim"], "plant.model.m": [1e-6] * 3}
    with pytest.raises(ParameterError, match=r"controller.law': the first command from the "
                       r"plant's start .* \(the largest: law.k_max = 1e\+12\)"):
        validate(SCARA, nodes)


def test_finite_but_absurd_model_values_are_refused_naming_the_key():
    """1e308 N·m² of stiffness (it would overflow the modal analysis): the schema's bound."""
    path = CONFIG / "flexible_absmc_blf.yaml"
    nodes = load_params_file(path)
    nodes["plant_sim"] = {**nodes["plant_sim"], "plant.model.EI": 1e308}
    with pytest.raises(ParameterError, match=r"plant_sim.plant.model.EI': 1e\+308 is beyond"):
        validate(path, nodes)


@pytest.mark.compile_heavy     # (the UR5e's PD step: 50 s under numba 0.59 cold)
@pytest.mark.parametrize(("q1", "refused"), [(0.01, False), (0.2, True)])
def test_gains_the_actuators_cannot_follow_at_the_initial_error_are_refused(q1, refused):
    """The UR5e's PD (kp 2000 N·m/rad, limits.effort 150 N·m from its URDF): 0.01 rad of
    initial error asks 20 N·m, fine; 0.2 rad asks 400 N·m, which the actuators cannot give
    from the first sample on: refused naming the law's largest gain. A soft start
    (approach_s: the reference starts at the posture) takes the same error."""
    path = CONFIG / "ur5e_pd_gravity.yaml"
    nodes = load_params_file(path)
    q0 = [q1, -1.571, 1.571, -1.571, -1.571, 0.0]
    nodes["plant_sim"] = {**nodes["plant_sim"], "plant.q0": q0}
    if not refused:
        validate(path, nodes)
        return
    with pytest.raises(ParameterError, match=r"the first command, at the initial error, is "
                       r"cut to limits.effort \[150.0, 150.0, 150.0, 28.0") as err:
        validate(path, nodes)
    assert err.value.key == "controller.law.kp" and "kp = 2000" in err.value.problem
    nodes["controller"] = {**nodes["controller"], "approach_s": 1.0}
    validate(path, nodes)


def test_a_node_given_an_empty_list_names_the_key(tmp_path):
    """rcl hands a params file's empty list over untyped (NOT_SET): still the schema's error
    naming the key, not a TypeError."""
    path = tmp_path / "empty.yaml"
    path.write_text(SCARA.read_text().replace("lam: [2.5, 3.0, 14.0]", "lam: []"))
    h = RosHarness(["--ros-args", "--params-file", str(path)])
    try:
        with pytest.raises(ParameterError, match=r"controller.law.lam"):
            ControllerNode("rbfnn_fuzzy_smc", context=h.context)
    finally:
        h.close()


DUPLICATES = [
    ("    law:\n", "    law:\n      k: [1.0, 1.0, 1.0]\n", "controller.law.k",
     "lines 44 and 47"),                       # two k: lines under law:
    ("    law:\n", "    law:\n      kind: smc\n    law:\n", "controller.law", "lines 43 and 45"),
    ("controller:\n", "controller:\n  ros__parameters:\n    period_s: 0.001\ncontroller:\n",
     "controller", "lines 33 and 36"),          # a second controller section
    ("    use_sim_time: true\n", "    use_sim_time: true\n    use_sim_time: false\n",
     "/**.use_sim_time", "lines 8 and 9"),
]


@pytest.mark.parametrize("anchor, text, key, lines", DUPLICATES,
                         ids=[d[2] for d in DUPLICATES])
def test_a_key_given_twice_is_refused_naming_it_its_two_lines_and_the_file(
        tmp_path, anchor, text, key, lines):
    """YAML (and rcl) keep the second of two equal keys without a word; robotctl and every
    node refuse the file instead (the nodes check their --params-file before rcl reads it)."""
    from robotctl_ros.nodes.spin import check_params_files
    path = tmp_path / "dup.yaml"
    path.write_text(SMALL.read_text().replace(anchor, text, 1))
    for read in (load_params_file, lambda p: check_params_files(["--ros-args",
                                                                 "--params-file", str(p)])):
        with pytest.raises(ParameterError) as err:
            read(path)
        assert err.value.key == key and f"given twice in {path} ({lines})" in str(err.value)



def test_a_node_refuses_an_oversized_params_file_in_one_line_at_once(tmp_path):
    """By hand, ``smc --ros-args --params-file big.yaml``: refused before rcl parses it (rcl
    took over 10 s on a multi-megabyte file), one line, exit 1."""
    from robotctl_ros.launch import command
    from robotctl_ros.nodes.spin import check_params_files
    big = tmp_path / "big.yaml"
    big.write_text(SMALL.read_text() + "# " + "x" * (2 << 20) + "\n")
    t0 = time.monotonic()
    with pytest.raises(ParameterError, match="bytes: a params file over"):
        check_params_files(["--ros-args", "--params-file", str(big)])
    assert time.monotonic() - t0 < 1.0
    many = tmp_path / "many.yaml"
    many.write_text("controller:\n  ros__parameters:\n    x: [" + ", ".join(["1.0"] * 10_001)
                    + "]\n")
    with pytest.raises(ParameterError, match=r"controller.x': 10001 values"):
        check_params_files(["--params-file", str(many)])
    proc = subprocess.run(command("smc") + ["--ros-args", "--params-file", str(big)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1
    assert proc.stderr.strip().count("\n") == 0 and "a params file over" in proc.stderr


names = st.lists(st.sampled_from(["joint1", "joint2", "joint3", "", " ", "\t", "j"]),
                 min_size=0, max_size=4)


@settings(max_examples=100, deadline=None)
@given(leaf=st.sampled_from(sorted((node, key) for node, flat in
                                   load_params_file(SMALL).items() for key in flat)),
       value=st.one_of(st.integers(0, 9), st.floats(allow_nan=False), names))
def test_no_duplicated_key_gets_past_the_reading(tmp_path_factory, leaf, value):
    """Fuzz: any leaf of the scenario written a second time, with any value, right after the
    first: refused naming that key (the first the reading meets)."""
    node, key = leaf
    lines = SMALL.read_text().splitlines(keepends=True)
    leaf_name = key.rsplit(".", 1)[-1]
    depth = key.count(".") + 2                  # node, ros__parameters, the dotted parents
    indent = "  " * depth
    for i, line in enumerate(lines):
        if line.startswith(indent + leaf_name + ":") and _section_of(lines, i) == node:
            dup = f"{indent}{leaf_name}: {yaml.safe_dump(value, default_flow_style=True)}"
            lines.insert(i + 1, dup.split("\n...")[0].rstrip("\n") + "\n")
            break
    else:
        return                                  # (a leaf this reading cannot place)
    path = tmp_path_factory.mktemp("dup") / "dup.yaml"
    path.write_text("".join(lines))
    with pytest.raises(ParameterError, match="given twice"):
        load_params_file(path)


def _section_of(lines: list[str], i: int) -> str:
    """The top-level section the line i stands in."""
    for line in reversed(lines[:i]):
        if line and not line[0].isspace() and not line.startswith("#"):
            return line.split(":")[0].strip()
    return ""


@settings(max_examples=100, deadline=None)
@given(joints=names)
def test_no_blank_name_gets_past_validation(joints):
    """Fuzz: joint names with empty and blank entries: a named error, or (none blank) the
    ordinary checks."""
    try:
        validate(SCARA, with_value("controller", "joint_names", joints))
    except ParameterError as err:
        if any(not j.strip() for j in joints):
            assert "empty or blank name" in str(err) and err.key.startswith(
                "controller.joint_names[")


LEAVES = sorted((node, key) for node, flat in load_params_file(SCARA).items() for key in flat)
values = st.one_of(st.none(), st.booleans(), st.integers(-10**12, 10**12),
                   st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8),
                   st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=8),
                   st.lists(st.integers(-5, 5), max_size=8), st.lists(st.text(max_size=3),
                                                                       max_size=4))


@settings(max_examples=300, deadline=None)
@given(leaf=st.sampled_from(LEAVES), value=values)
def test_no_scenario_value_gets_past_validation_as_anything_but_a_named_error(leaf, value):
    """Fuzz: any value of any key of a scenario either validates into a scenario that builds
    its nodes' objects, or is a ParameterError naming a key; nothing else escapes."""
    node, key = leaf
    try:
        scen = validate(SCARA, with_value(node, key, value))
        scen.controller()
        scen.plant()
    except ParameterError as err:
        assert err.key, err


def test_run_length_is_bounded_and_says_how_to_lift_it():
    scen = load_scenario(SCARA)
    assert scen.samples(1.0) == 1000
    with pytest.raises(ParameterError, match=r"robotctl.max_samples.*raise robotctl.max_samples"):
        scen.samples(1e5)
    for bad in (float("inf"), float("nan"), 0.0, -1.0):
        with pytest.raises(ParameterError, match="--duration"):
            scen.samples(bad)


def test_oversized_and_unreadable_params_files_are_refused_at_once(tmp_path):
    big = tmp_path / "big.yaml"
    big.write_text("n:\n  ros__parameters:\n    x: [" + ", ".join(["1.0"] * 300_000) + "]\n")
    t0 = time.monotonic()
    with pytest.raises(ParameterError, match="bytes: a params file over"):
        load_params_file(big)
    assert time.monotonic() - t0 < 1.0                      # refused before parsing
    with pytest.raises(ParameterError, match="is a directory"):
        load_params_file(tmp_path)
    binary = tmp_path / "bin.yaml"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ParameterError, match="cannot be read|not valid YAML"):
        load_params_file(binary)


def test_an_absurd_command_stops_the_plant_instead_of_making_nan():
    sim_params, plant = load_scenario(SCARA).plant()
    sim = Simulator(plant, sim_params)
    x0 = sim.x.copy()
    with pytest.raises(PlantDiverged, match="left the finite range"):
        sim.advance(np.array([1e308, 0.0, 0.0]))
    np.testing.assert_array_equal(sim.x, x0)                # the bad step is not taken
    assert sim.k == 0


@pytest.mark.compile_heavy     # (every plant kind's step: minutes under numba 0.59 cold)
@pytest.mark.parametrize("path", scenarios())
def test_every_plant_bounds_the_commands_its_actuators_do_not_saturate(path):
    """Where no effort limit saturates, a command that would accelerate a joint by 1e6 rad/s²
    (m/s²) from the initial state is refused: the bound is the model's, per joint (0 on an
    undriven coordinate), and neither blocks a command inside it nor passes one beyond."""
    from plant_sim.simulator import ACCELERATION_BOUND, CommandError, check_command
    sim_params, plant = load_scenario(path).plant()
    sim = Simulator(plant, sim_params)
    actuated = np.array(plant.actuated)
    assert (sim.bound[~actuated] == 0).all()
    assert (np.isinf(sim.bound[actuated]) == np.isfinite(sim.limit[actuated])).all()
    finite = np.isfinite(sim.bound) & actuated
    assert (sim.bound[finite] > 0).all()
    names, topic = plant.joint_names, f"commands/{plant.input_kind}"
    check_command(np.where(finite, 0.5 * sim.bound, 0.0), names, topic, plant.actuated,
                  bound=sim.bound)
    for i in np.flatnonzero(finite):
        u = np.zeros(plant.n)
        u[i] = -2.0 * sim.bound[i]
        with pytest.raises(CommandError, match=f"for {names[i]} .* beyond the plant's bound"):
            check_command(u, names, topic, plant.actuated, bound=sim.bound)
        # what the bound means: that command accelerates the joint by about 1e6 rad/s² (the
        # probe's gain, friction and coupling included: within 2x), unless the plant's own
        # drive clamps first (a PMDC supply: ten times the command, the same acceleration)
        a, a10 = (acceleration(sim, i, c * sim.bound[i]) for c in (1.0, 10.0))
        assert a <= 2 * ACCELERATION_BOUND, (names[i], a)
        assert a10 < 5 * a or a >= 0.5 * ACCELERATION_BOUND, (names[i], a)


def test_the_plants_start_up_line_gives_its_actuator_limits_and_command_bound():
    sim_params, plant = load_scenario(SCARA).plant()
    line = Simulator(plant, sim_params).actuators()
    assert line.startswith("actuator limits: none (limits.effort not set); commands refused "
                           "beyond [")
    limited = with_value("plant_sim", "limits.effort", [80.0, 80.0, 40.0])
    sim_params, plant = validate(SCARA, limited).plant()
    assert Simulator(plant, sim_params).actuators().startswith(
        "actuator limits: [80.0, 80.0, 40.0] (saturated samples counted); commands refused "
        "beyond [inf, inf, inf]")


def acceleration(sim, i: int, command: float) -> float:
    """q̈_i [rad/s²] over the first period of ``command`` on joint i alone, less the unforced."""
    u = np.zeros(sim.plant.n)
    free = sim.plant.measure(sim.one_period(u))[0][i]
    u[i] = command
    return 2 * abs(sim.plant.measure(sim.one_period(u))[0][i] - free) / sim.period_ns ** 2 * 1e18


# -- messages into the nodes ---------------------------------------------------------------------
# (before the module's controller fixture: its node publishes commands on this domain until
# the module ends, a second commander for any plant here)
def command(*values) -> bytes:
    """A serialized command, as the plant's raw subscription takes it."""
    return serialize_message(Float64MultiArray(data=list(values)))


def realtime_plant(scenario_file):
    from robotctl_ros.nodes.plant_node import PlantNode
    h = RosHarness(["--ros-args", "--params-file", str(scenario_file("scara_smc")),
                    "-p", "plant_sim:mode:=realtime", "-p", "plant_sim:period_s:=0.01",
                    "-p", "use_sim_time:=false",
                    "-p", "controller:period_s:=0.01", *NO_OVERLOAD_GUARD])
    return h, h.add(PlantNode(context=h.context))


def test_a_flood_is_counted_and_refused_and_a_persisting_one_stops_the_plant(scenario_file):
    h, plant = realtime_plant(scenario_file)
    try:
        rogue = h.add(Node("rogue", context=h.context)).create_publisher(
            Float64MultiArray, "commands/effort", 10)
        assert h.spin_until(lambda: plant.commands.check_publishers() == 1)
        plant.started = True
        count, held = plant.commands.count, plant.realtime.held
        count.states_out = 1                        # one state out: one command taken
        for _ in range(5):
            plant.commands.on_command(command(1.0, 2.0, 3.0))
        assert count.commands_in == 1 and count.flooded == 4
        assert plant.status()["flooded"] == "4" and not plant.done
        for _ in range(11):                         # what two senders do: two commands per
            count.state_published()                 # state; stop, safe command
            plant.commands.on_command(command(1.0, 2.0, 3.0))
            plant.commands.on_command(command(1.0, 2.0, 3.0))
        assert plant.done and "two senders" in plant.failure and not held.u_hold.any()
        del rogue
    finally:
        h.close()


def test_a_command_beyond_the_bound_is_refused_counted_and_the_good_one_held(scenario_file):
    """The SCARA sets no limits.effort: 1e308 (finite) is refused like a non-finite command,
    the last good command held, the run going on; the start-up line gives the bound."""
    h, plant = realtime_plant(scenario_file)
    try:
        plant.started = True
        held, count = plant.realtime.held, plant.commands.count
        count.states_out = 1
        plant.commands.on_command(command(1.0, 2.0, 3.0))
        for values in ([1e308, 0.0, 0.0], [0.0, -1e9, 0.0], [0.0, 0.0, float("inf")]):
            count.state_published()
            before = plant.commands.rejected
            plant.commands.on_command(command(*values))
            assert plant.commands.rejected == before + 1
            assert "beyond the plant's bound" in plant.commands.last_rejection or \
                "non-finite" in plant.commands.last_rejection, plant.commands.last_rejection
            np.testing.assert_array_equal(held.u_hold, [1.0, 2.0, 3.0])
        assert not plant.done and plant.status()["rejected"] == "3"
    finally:
        h.close()


def test_a_second_command_publisher_stops_the_plant_naming_it(scenario_file):
    """One commander: the plant locks onto the first publisher; a second one means the safe
    command and a stop, said once naming its node, not a counter."""
    h, plant = realtime_plant(scenario_file)
    try:
        first = h.add(Node("commander", context=h.context)).create_publisher(
            Float64MultiArray, "commands/effort", 10)
        assert h.spin_until(lambda: plant.commands.commander.node == "commander")
        plant.started = True
        held = plant.realtime.held
        plant.commands.count.states_out = 1
        plant.commands.on_command(command(1.0, 2.0, 3.0))
        np.testing.assert_array_equal(held.u_hold, [1.0, 2.0, 3.0])
        second = h.add(Node("intruder", context=h.context)).create_publisher(
            Float64MultiArray, "commands/effort", 10)
        assert h.spin_until(lambda: plant.done, timeout_s=5.0)
        assert "node 'intruder' besides the commander ('commander')" in plant.failure
        assert not held.u_hold.any()                     # the safe command 'zero'
        plant.commands.count.states_out = 2
        plant.commands.on_command(command(9.0, 9.0, 9.0))   # nothing more applied
        assert not held.u_hold.any()
        del first, second
    finally:
        h.close()




@pytest.fixture(scope="module")
def controller():
    h = RosHarness(["--ros-args", "--params-file", str(SCARA), "-p", "use_sim_time:=false",
                    "-p", "controller:state_timeout_s:=1.0e9"])
    ctrl = h.add(ControllerNode("rbfnn_fuzzy_smc", context=h.context))
    sink = h.add(Node("sink", context=h.context))
    sink.create_subscription(Float64MultiArray, "commands/effort", lambda m: None, 10)
    assert h.spin_until(lambda: ctrl.pub_command.get_subscription_count() > 0)
    yield ctrl
    h.close()


MESSAGE_CASES = [
    (("joint1", "joint2", "joint3", "joint1"), [0.0] * 4, [0.0] * 4, "named more than once"),
    (("joint1", "joint2"), [0.0] * 2, [0.0] * 2, "joints ['joint3'] missing"),
    (NAMES, [0.0, 1e400, 0.0], [0.0] * 3, "non-finite position"),
    (NAMES, [0.0] * 3, [], "3 names but 3 positions and 0 velocities"),
]


@pytest.mark.parametrize("names, q, dq, problem", MESSAGE_CASES,
                         ids=[c[3] for c in MESSAGE_CASES])
def test_unusable_states_are_refused_naming_the_problem(controller, names, q, dq, problem):
    before = controller.rejected
    t = time.time_ns() + (len(problem) << 20)   # a new stamp for each case
    msg = JointState(name=list(names), position=list(q), velocity=list(dq))
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t, 1_000_000_000)
    controller.responder.on_state(serialize_message(msg))
    assert controller.rejected == before + 1 and problem in controller.last_rejection


finite = st.floats(allow_nan=True, allow_infinity=True, width=64)


@settings(max_examples=150, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(names=st.lists(st.sampled_from(["joint1", "joint2", "joint3", "gripper", ""]),
                      max_size=6),
       q=st.lists(finite, max_size=6), dq=st.lists(finite, max_size=6),
       effort=st.lists(finite, max_size=6),
       stamp=st.integers(min_value=0, max_value=2**62))
def test_no_joint_state_makes_the_controller_raise(controller, names, q, dq, effort, stamp):
    """Fuzz: any JointState is answered or refused with a reason; the callback never raises
    and never publishes a non-finite command."""
    msg = JointState(name=names, position=q, velocity=dq, effort=effort)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp % (2**31 * 10**9),
                                                            1_000_000_000)
    before = controller.rejected
    controller.responder.on_state(serialize_message(msg))
    assert np.all(np.isfinite(controller.last_command))
    assert controller.rejected >= before


# -- the CLI: one line, no traceback, 2 for what was given (flags, scenario, bags, --out), 1 for
#    a run that failed ---------------------------------------------------------------------------
def cli(argv, capsys) -> tuple[int, str]:
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    return code, err


def test_cli_errors_are_one_line_with_the_right_code(tmp_path, capsys):
    scen = SCARA
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    garbage = tmp_path / "garbage"
    garbage.mkdir()
    (garbage / "bag.mcap").write_bytes(os.urandom(4096))
    cases = [
        (["simulate", scen, "--out", a_file], 2, "is a file, not a run directory"),
        (["simulate", tmp_path, "--out", tmp_path / "o1"], 2, "is a directory"),
        (["simulate", scen, "--duration", "inf", "--out", tmp_path / "o2"], 2, "--duration"),
        (["simulate", scen, "--duration", "-1", "--out", tmp_path / "o3"], 2, "--duration"),
        (["simulate", scen, "--duration", "1e5", "--out", tmp_path / "o4"], 2, "max_samples"),
        (["simulate", scen, "--duration", "0.01", "--out", "/proc/no/such/place"], 1,
         "robotctl: error:"),
        (["bag", "recover", garbage], 2, "nothing recoverable"),
        (["bag", "recover", tmp_path / "missing"], 2, "no .mcap file"),
        (["report", garbage], 2, "metadata.yaml is missing"),
    ]
    for argv, code, text in cases:
        got, err = cli(argv, capsys)
        assert (got, text in err) == (code, True), (argv, got, err)
        assert "Traceback" not in err and err.count("\n") == 1, (argv, err)
    assert not (tmp_path / "garbage.recovered").exists()


@pytest.mark.slow
def test_compare_refuses_other_robots_and_keeps_what_it_wrote(tmp_path, capsys):
    for name in ("scara_smc", "planar_ismc"):
        assert main(["simulate", str(CONFIG / f"{name}.yaml"), "--duration", "0.05",
                     "--out", str(tmp_path / name)]) == 0
    code, err = cli(["compare", tmp_path / "scara_smc", tmp_path / "planar_ismc",
                     "--out", tmp_path / "cmp"], capsys)
    assert code == 2 and "different robots" in err
    assert main(["compare", str(tmp_path / "scara_smc"), str(tmp_path / "scara_smc"),
                 "--out", str(tmp_path / "cmp")]) == 0
    code, err = cli(["compare", tmp_path / "scara_smc", tmp_path / "scara_smc",
                     "--out", tmp_path / "cmp"], capsys)
    assert code == 2 and "refusing to overwrite" in err


def test_a_full_disk_is_a_clean_failure(tmp_path, capsys, monkeypatch):
    calls = {"n": 0}
    real, real_rows = BagWriter.write, BagWriter.write_rows

    def full(self, count):
        calls["n"] += count
        if calls["n"] > 2000:
            raise OSError(errno.ENOSPC, "No space left on device", str(self.path))

    def fill_up(self, topic, t_ns, data):
        full(self, 1)
        return real(self, topic, t_ns, data)

    def fill_up_rows(self, stamps, messages):       # (the compiled loop's bulk write)
        full(self, len(stamps) * len(messages))
        return real_rows(self, stamps, messages)
    monkeypatch.setattr(BagWriter, "write", fill_up)
    monkeypatch.setattr(BagWriter, "write_rows", fill_up_rows)
    code, err = cli(["simulate", SCARA, "--duration", "1.0", "--out", tmp_path / "run"],
                    capsys)
    assert code == 1 and "No space left on device" in err and "Traceback" not in err
    info = json.loads((tmp_path / "run" / "run.json").read_text())   # the run says it failed
    assert info["status"] == "failed" and "No space left on device" in info["error"]
    report = (tmp_path / "run" / "report.md").read_text()
    assert report.startswith("**Failed**") and "No space left on device" in report


def test_a_recorder_whose_disk_fills_says_so_counts_the_loss_and_fails(tmp_path,
                                                                        monkeypatch):
    from robotctl_ros.nodes.recorder_node import RecorderNode
    h = RosHarness(["--ros-args", "-p", f"recorder:output:={tmp_path / 'bag'}",
                    "-p", "recorder:topics:=[commands/effort]"])
    try:
        rec = h.add(RecorderNode(context=h.context))
        pub = h.add(Node("talker", context=h.context)).create_publisher(
            Float64MultiArray, "commands/effort", 100)
        assert h.spin_until(rec.connected)
        pub.publish(Float64MultiArray(data=[1.0]))
        assert h.spin_until(lambda: rec.counts.get("/commands/effort") == 1)

        def full(*_a):
            raise OSError(errno.ENOSPC, "No space left on device")
        # (under BagWriter.write: the MCAP writer taking the message)
        monkeypatch.setattr(rec.bag._mcap, "add_message", full)
        for _ in range(3):
            pub.publish(Float64MultiArray(data=[2.0]))
        assert h.spin_until(lambda: rec.lost == 3)
        assert "No space left on device" in rec.failure and "bag recover" in rec.failure
    finally:
        h.close()


def test_a_half_written_offline_bag_is_recovered(tmp_path):
    """Offline bags are flushed in bounded chunks: half the file still holds messages."""
    writer = BagWriter(tmp_path / "bag")
    from robotctl_ros.runner import simulate
    simulate(load_scenario(SCARA), 2.0, bag=writer)
    writer.close()
    (mcap,) = (tmp_path / "bag").glob("*.mcap")
    data = mcap.read_bytes()
    mcap.write_bytes(data[:len(data) // 2])
    (tmp_path / "bag" / "metadata.yaml").unlink()
    assert main(["bag", "recover", str(tmp_path / "bag")]) == 0
    from robotctl_ros.bag.reader import read_topics
    recovered = read_topics(tmp_path / "bag.recovered")
    assert len(recovered["/joint_states"]) > 500


# -- stopping a run: its nodes stop with it ------------------------------------------------------
def robotctl(*args: str, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", "import sys; from robotctl_ros.cli import "
                             "main; sys.exit(main())", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def node_processes(run_dir: Path) -> list[int]:
    """PIDs of processes started with this run's params file."""
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if str(run_dir) in (entry / "cmdline").read_bytes().decode(errors="ignore"):
                    pids.append(int(entry.name))
            except OSError:
                pass
    return pids


def wait_for(cond, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(0.1)
    return False


@pytest.mark.wallclock
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL])
def test_a_realtime_run_stopped_by_a_signal_leaves_no_node_and_a_closed_bag(tmp_path, sig):
    run = tmp_path / "run"
    proc = robotctl("run", str(CONFIG / "scara_smc.yaml"), "--mode", "realtime",
                    "--duration", "30", "--out", str(run))
    try:
        assert wait_for(lambda: (run / "logs" / "plant_sim.log").exists()
                        and "plant 'scara'" in (run / "logs" / "plant_sim.log").read_text(),
                        30.0), "the plant never started"
        assert len(node_processes(run)) >= 3
        time.sleep(1.0)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert wait_for(lambda: not node_processes(run), 20.0), node_processes(run)
    assert wait_for(lambda: (run / "bag" / "metadata.yaml").exists(), 10.0)
    if sig == signal.SIGINT:                                # reported as failed, not complete
        info = json.loads((run / "run.json").read_text())
        assert info["status"] == "failed" and "interrupted" in info["error"]
    else:                                                   # (nothing could say anything)
        assert not (run / "metrics.json").exists()
    if sig == signal.SIGINT:
        assert proc.returncode == 130 and "robotctl: interrupted" in err
        assert "Traceback" not in err
