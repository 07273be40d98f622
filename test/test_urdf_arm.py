"""A URDF arm as a plant (damping, friction, end stops, effort saturation, a contact plane),
the controller's limits from the URDF, the model-based baselines and the joint via-point
reference on the shipped arms; their scenarios compiled == per sample."""
from __future__ import annotations

import numpy as np
import pytest
from test_urdf_model import SYNTHETIC

from conftest import CONFIG, assert_records_equal
from plant_sim.plants.urdf import UrdfPlant, UrdfPlantParams
from robotctl_ros.models.urdf import UrdfModelParams
from robotctl_ros.params import ParameterError
from robotctl_ros.reference.via_points import JointViaPoints, ViaPointsParams
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario, validate, with_values

PANDA = UrdfModelParams(urdf="package://robotctl_ros/arms/panda.urdf", root_link="base_link",
                        tip_link="tool0")
READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def panda(**kw) -> UrdfPlant:
    return UrdfPlant(UrdfPlantParams(model=PANDA, q0=tuple(READY), **kw))


def test_the_plant_adds_the_urdfs_damping_and_friction_to_the_chains_dynamics():
    plant = UrdfPlant(UrdfPlantParams(model=UrdfModelParams(
        robot_description=SYNTHETIC, root_link="world", tip_link="tool")))
    x = np.array([0.3, -0.4, 0.05, 0.2, 1.5, -0.5, 0.1, 0.7])
    u = np.array([2.0, -1.0, 5.0, 0.3])
    c = plant.model.chain
    tau = u - c.damping * x[4:] - c.friction * np.sign(x[4:])
    np.testing.assert_allclose(plant.derivative(0.0, x, u)[4:],
                               plant.model.forward_dynamics(x[:4], x[4:], tau), rtol=1e-12)


def test_an_end_stop_pushes_back_beyond_the_urdfs_limit_and_only_pushes():
    plant = panda()
    g = plant.model.gravity(READY)
    x = np.concatenate([READY, np.zeros(7)])
    x[3] = -0.0698 + 0.01                         # 0.01 rad beyond joint 4's upper limit
    k = plant.params.end_stop.stiffness
    tau = g.copy()
    tau[3] += k * (-0.0698 - x[3])
    np.testing.assert_allclose(plant.derivative(0.0, x, g)[7:],
                               plant.model.forward_dynamics(x[:7], x[7:], tau), rtol=1e-9)
    x[10] = -50.0                                 # leaving the stop fast: no pull
    tau = g - 0.0 * x[7:]
    np.testing.assert_allclose(plant.derivative(0.0, x, g)[7:],
                               plant.model.forward_dynamics(x[:7], x[7:], tau), rtol=1e-9)


def test_the_actuators_saturate_at_the_urdfs_effort_unless_the_node_says_otherwise():
    scen = load_scenario(CONFIG / "panda_computed_torque.yaml")
    from plant_sim.simulator import Simulator
    sim_params, plant = scen.plant()
    np.testing.assert_array_equal(Simulator(plant, sim_params).limit,
                                  [87, 87, 87, 87, 12, 12, 12])
    scen = with_values(scen, {"plant_sim.limits.effort": [50.0]})
    sim_params, plant = scen.plant()
    np.testing.assert_array_equal(Simulator(plant, sim_params).limit, [50.0] * 7)


def test_the_contact_plane_pushes_the_tool_out_and_the_sensor_reads_what_it_exerts():
    free = panda()
    p0 = free.model.pose(READY)[:3]
    # a table 1 cm below the tool at the start, then the arm moved 2 cm down into it
    plane = dict(normal=(0.0, 0.0, 2.0), point=(0.0, 0.0, p0[2] - 0.01), stiffness=5000.0)
    from plant_sim.plants.urdf import ContactPlaneParams
    plant = panda(contact=ContactPlaneParams(**plane))
    assert plant.wrench_sensor and plant.output_labels == ("contact_force",)
    J = plant.model.jacobian(READY)
    dq = np.linalg.lstsq(J[:3], [0.0, 0.0, -0.02], rcond=None)[0]
    q = READY + dq
    depth = (p0[2] - 0.01) - plant.model.pose(q)[2]
    assert depth > 0.005
    x = np.concatenate([q, np.zeros(7)])
    u = np.zeros(7)
    f = 5000.0 * depth
    wrench = plant.wrench(0.0, x)
    np.testing.assert_allclose(wrench, [0, 0, -f, 0, 0, 0], rtol=1e-9, atol=1e-12)
    assert plant.outputs(0.0, x) == pytest.approx([f], rel=1e-9)
    tau = plant.model.jacobian(q)[:3].T @ [0.0, 0.0, f]
    np.testing.assert_allclose(plant.derivative(0.0, x, u)[7:],
                               plant.model.forward_dynamics(q, np.zeros(7), tau), rtol=1e-9)
    with pytest.raises(ParameterError, match="behind the contact plane"):
        panda(contact=ContactPlaneParams(normal=(0.0, 0.0, 1.0), point=tuple(p0 + 0.01)))
    with pytest.raises(ParameterError, match="plant.contact.normal"):
        panda(contact=ContactPlaneParams(normal=(0.0, 0.0, 0.0)))


def test_a_step_too_coarse_for_the_end_stops_and_a_joint_off_the_chain_are_refused():
    with pytest.raises(ParameterError, match="too coarse for the end stops"):
        panda().check_step(0.01, "substeps")
    with pytest.raises(ParameterError, match="gripper_joint is not a joint of the chain"):
        UrdfPlant(UrdfPlantParams(model=PANDA, joint_names=("gripper_joint",)))
    with pytest.raises(ParameterError, match="in its order"):
        UrdfPlant(UrdfPlantParams(model=PANDA, joint_names=tuple(
            f"panda_joint{j}" for j in (2, 1, 3, 4, 5, 6, 7))))


def test_the_controllers_limits_default_to_the_urdfs_and_given_ones_win():
    scen = load_scenario(CONFIG / "panda_computed_torque.yaml")
    limits = scen.controller().params.limits
    assert limits.effort == (87.0,) * 4 + (12.0,) * 3
    assert limits.velocity == (2.175,) * 4 + (2.61,) * 3
    assert limits.position_lower[3] == -3.0718 and limits.position_upper[5] == 3.7525
    given = with_values(scen, {"controller.limits.effort": [50.0] * 7,
                               "controller.limits.position_lower": [-9.0] * 7,
                               "controller.limits.position_upper": [9.0] * 7})
    limits = given.controller().params.limits
    assert limits.effort == (50.0,) * 7 and limits.position_upper == (9.0,) * 7
    assert limits.velocity == (2.175,) * 4 + (2.61,) * 3


def test_a_controller_whose_joints_differ_from_its_urdf_models_is_refused():
    scen = load_scenario(CONFIG / "panda_computed_torque.yaml")
    names = [f"panda_joint{j}" for j in (1, 2, 3, 4, 5, 7, 6)]
    with pytest.raises(ParameterError, match="controller.joint_names.*in this order"):
        with_values(scen, {"controller.joint_names": names}).controller()


@pytest.mark.compile_heavy
def test_computed_torque_tracks_by_orders_of_magnitude_better_than_rbfnn_fsmc():
    """Same arm and motion: the model-based law's error is the sample delay's alone."""
    ct = simulate(load_scenario(CONFIG / "panda_computed_torque.yaml"), 2.0)
    rb = simulate(load_scenario(CONFIG / "panda_rbfnn_fsmc.yaml"), 2.0)
    e_ct = np.abs(ct.q - ct.qd).max()
    e_rb = np.abs(rb.q - rb.qd).max()
    assert e_ct < 1e-4 and e_rb > 30 * e_ct


@pytest.mark.compile_heavy
def test_pd_gravity_holds_a_posture_and_computed_torque_needs_a_dynamics_model():
    scen = load_scenario(CONFIG / "ur5e_pd_gravity.yaml")
    q0 = scen.plant()[1].initial_state()[:6]
    scen = with_values(scen, {"controller.reference.times": [0.0, 1.0],
                              "controller.reference.positions": [*q0, *q0]})
    rec = simulate(scen, 1.0)
    assert np.abs(rec.q - q0).max() < 1e-9          # ĝ exact: nothing moves
    with pytest.raises(ParameterError, match="needs a nominal model with compiled inverse "
                                             "dynamics"):
        from robotctl_ros.control.baselines import ComputedTorque, ComputedTorqueParams
        from robotctl_ros.models.puma560 import Puma560Model
        p = load_scenario(CONFIG / "puma_fs_impedance.yaml").plant()[1].params.model
        ComputedTorque(ComputedTorqueParams(kp=(1.0,) * 6, kd=(1.0,) * 6),
                       tuple(f"joint{j}" for j in range(1, 7)), 0.001, model=Puma560Model(p))


def test_the_via_points_pass_through_each_point_at_rest_with_smooth_rates():
    times = (0.5, 1.5, 2.0, 3.0)
    q = np.array([[0.0, 1.0], [0.5, 0.0], [1.0, -0.5], [0.2, 0.2]])
    ref = JointViaPoints(ViaPointsParams(times=times, positions=tuple(q.ravel())), 2)
    for t, qj in zip(times, q, strict=True):
        np.testing.assert_allclose(ref.sample(t).q, qj, atol=1e-12)
        np.testing.assert_allclose(ref.sample(t).ddq, 0.0, atol=1e-9)
    # at an inner point the mean of the adjacent slopes where they agree, else a stop
    np.testing.assert_allclose(ref.sample(1.5).dq, [0.75, -1.0])
    np.testing.assert_allclose(ref.sample(2.0).dq, [0.0, 0.0], atol=1e-12)
    for t in np.linspace(0.51, 2.99, 40):      # q̇_d and q̈_d are the derivatives
        h = 1e-6
        a, b = ref.sample(t - h), ref.sample(t + h)
        np.testing.assert_allclose((b.q - a.q) / (2 * h), ref.sample(t).dq, atol=1e-6)
        np.testing.assert_allclose((b.dq - a.dq) / (2 * h), ref.sample(t).ddq, atol=1e-4)
    np.testing.assert_allclose(ref.sample(0.0).q, q[0])
    np.testing.assert_allclose(ref.sample(9.0).q, q[-1])
    assert not ref.sample(9.0).dq.any()
    with pytest.raises(ParameterError, match="increase strictly"):
        JointViaPoints(ViaPointsParams(times=(0.0, 0.0), positions=(0.0, 1.0)), 1)
    with pytest.raises(ParameterError, match="expected 2 rows of 2 values"):
        JointViaPoints(ViaPointsParams(times=(0.0, 1.0), positions=(0.0, 1.0, 2.0)), 2)


@pytest.mark.parametrize("name, seconds", [
    pytest.param("panda_computed_torque", 1.0, marks=pytest.mark.compile_heavy),
    pytest.param("ur5e_rbfnn_fsmc", 1.0, marks=pytest.mark.slow),
    pytest.param("ur5e_pd_gravity", 1.0, marks=pytest.mark.slow),
])
def test_the_urdf_scenarios_run_compiled_as_per_sample(name, seconds):
    scen = load_scenario(CONFIG / f"{name}.yaml")
    assert_records_equal(simulate(scen, seconds), simulate(scen, seconds, per_sample=True))


def test_the_markers_draw_every_urdf_link_frame_as_axes():
    from rclpy.serialization import deserialize_message
    from visualization_msgs.msg import MarkerArray

    from robotctl_ros.visual.markers import AXIS_LENGTH, MarkerParams, RobotScene
    plant = panda()
    scene = RobotScene(plant, MarkerParams(), 1_000_000)
    msg = deserialize_message(scene.frame(0, READY, np.zeros(6), None), MarkerArray)
    by_ns = {m.ns: m for m in msg.markers}
    frames = plant.link_frames(READY)
    names = [name for name, _, _ in frames]
    assert {"base_link", "panda_link7", "tool0"} <= set(names)
    for axis, ns in enumerate(("frames_x", "frames_y", "frames_z")):
        points = np.array([[p.x, p.y, p.z] for p in by_ns[ns].points]).reshape(-1, 2, 3)
        assert len(points) == len(frames)
        for (_, R, origin), (a, b) in zip(frames, points, strict=True):
            np.testing.assert_allclose(a, origin, atol=1e-12)
            np.testing.assert_allclose(b - a, AXIS_LENGTH * R[:, axis], atol=1e-12)
    tool = dict((n, p) for n, _, p in frames)["tool0"]
    np.testing.assert_allclose(tool, plant.model.pose(READY)[:3], atol=1e-12)


def test_the_plant_node_publishes_the_urdf_on_robot_description_latched(tmp_path):
    """A subscriber that comes after the publication still gets it (transient local)."""
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from std_msgs.msg import String

    from robotctl_ros.nodes.plant_node import PlantNode
    from ros_helpers import RosHarness
    params = load_scenario(CONFIG / "panda_computed_torque.yaml").write_params_file(
        tmp_path / "params.yaml")
    h = RosHarness(["--ros-args", "--params-file", str(params), "-p",
                    "plant_sim:autostart:=false"])
    try:
        h.add(PlantNode(context=h.context))
        late = h.add(Node("late_viewer", context=h.context))
        got: list = []
        late.create_subscription(String, "robot_description", got.append, QoSProfile(
            depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        assert h.spin_until(lambda: bool(got), 10.0), "no robot_description"
        assert got[0].data == (REPO_ARMS / "panda.urdf").read_text()
    finally:
        h.close()


REPO_ARMS = CONFIG.parent / "robotctl_ros" / "arms"


def with_law(name: str, law: dict, **reference) -> object:
    """The scenario ``name`` with its controller's law (and reference keys) replaced."""
    scen = load_scenario(CONFIG / f"{name}.yaml")
    ctrl = {k: v for k, v in scen.nodes["controller"].items()
            if not k.startswith("law.") and not (reference and k.startswith("reference."))}
    ctrl.update({f"law.{k}": v for k, v in law.items()})
    ctrl.update({f"reference.{k}": v for k, v in reference.items()})
    return validate(scen.path, {**scen.nodes, "controller": ctrl})


ISMC_ON_PANDA = {"kind": "ismc", "kp": [20.0] * 7, "ki": [100.0] * 7, "ks": [5.0] * 7,
                 "phi": 0.05}


AFISMC_ON_PANDA = {   # seed 001's tuners (config/planar_afismc.yaml), K̄_s per Panda joint
    "kind": "afismc", "gain_input_centres": [-0.01, -0.005, 0.0, 0.005, 0.01],
    "gain_input_half_width": 0.005, "gain_output_centres": [0.0, 0.25, 0.5, 0.75, 1.0],
    "gain_output_half_width": 0.25,
    "kp_rules": [0, 0, 0, 1, 2, 0, 1, 1, 1, 2, 0, 1, 2, 3, 4, 2, 3, 3, 3, 4, 2, 3, 4, 4, 4],
    "ki_rules": [4, 0, 4, 1, 0, 4, 3, 3, 2, 0, 3, 3, 2, 1, 0, 2, 3, 1, 1, 0, 2, 1, 0, 0, 0],
    "kp_offset": 10.0, "kp_scale": 20.0, "ki_offset": 50.0, "ki_scale": 100.0,
    "ks_centres": [-0.01, -2 / 300, -1 / 300, 0.0, 1 / 300, 2 / 300, 0.01],
    "ks_half_width": 1 / 300, "ks_rules": [0, 1, 2, 3, 4, 5, 6], "ks_bar": [5.0] * 7}


@pytest.mark.parametrize("law", [
    pytest.param(ISMC_ON_PANDA, id="ismc", marks=pytest.mark.compile_heavy),
    pytest.param(AFISMC_ON_PANDA, id="afismc", marks=pytest.mark.slow),
    pytest.param({"kind": "smc", "lam": [10.0] * 7, "k": [30.0] * 4 + [5.0] * 3}, id="smc",
                 marks=pytest.mark.slow),
])
def test_the_joint_space_laws_run_on_a_urdf_arm_compiled_as_per_sample(law):
    """ISMC on the Panda's URDF nominal model (the integral sliding mode's τ_eq by the chain's
    Newton-Euler): tracks the via points, compiled == per sample."""
    scen = with_law("panda_computed_torque", law)
    rec = simulate(scen, 1.5)
    assert_records_equal(rec, simulate(scen, 1.5, per_sample=True))
    # (measured: ISMC 2.1e-6 rad, AFISMC's seed-001 gains 1.9e-3, the sign SMC 3.1e-3)
    assert np.abs(rec.q - rec.qd).max() < {"ismc": 1e-5, "afismc": 5e-3, "smc": 1e-2}[
        law["kind"]]


@pytest.mark.compile_heavy
def test_the_impedance_law_follows_a_task_circle_at_the_tool_frame_of_a_7_joint_arm():
    """fs_impedance (effort form) on the Panda in free space, a 2 cm circle at the tool frame
    (the table moved away): compiled == per sample, the tool on the circle."""
    scen = load_scenario(CONFIG / "panda_fs_impedance_table.yaml")
    x0 = [0.2449, 0.0, 0.5612]
    scen = with_law("panda_fs_impedance_table", {
        k.split(".", 1)[1]: v for k, v in scen.nodes["controller"].items()
        if k.startswith("law.")}, kind="task_circle", centre=[x0[0], x0[1] + 0.02, x0[2]],
        radius=0.02, omega=3.141592653589793, orientation=[2.7731, 0.346, -0.8501])
    scen = with_values(scen, {"plant_sim.plant.contact.point": [0.0, 0.0, 0.0]})
    rec = simulate(scen, 3.0)
    assert_records_equal(rec, simulate(scen, 3.0, per_sample=True))
    assert rec.joint_names[:3] == ("x", "y", "z")
    late = rec.t > 2.0
    assert np.abs(rec.q[late, :3] - rec.qd[late, :3]).max() < 3e-3    # (measured 1.2 mm)


@pytest.mark.compile_heavy
def test_the_impedance_contact_with_a_table_settles_at_the_target_impedances_force():
    """Panda on the table: the force settles within 15 % of the equilibrium of the target
    stiffness K_r against the table's k_e (z = (K_r z_d + k_e z_0) / (K_r + k_e)), and the run
    is the same compiled and per sample."""
    scen = load_scenario(CONFIG / "panda_fs_impedance_table.yaml")
    rec = simulate(scen, 6.0)
    assert_records_equal(rec, simulate(scen, 6.0, per_sample=True))
    K_r, k_e, z_d, z_0 = 1500.0, 20000.0, 0.5112, 0.53
    expected = k_e * (z_0 - (K_r * z_d + k_e * z_0) / (K_r + k_e))
    f = rec.outputs[:, 0]
    assert f[rec.t < 1.2].max() == 0.0                        # free space until the table
    assert f[-1] == pytest.approx(expected, rel=0.15)
