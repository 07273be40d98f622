"""The URDF chain kernels against Pinocchio (CRBA, RNEA, ABA, frame Jacobian) at 200 random
states for every shipped arm, a synthetic chain with every supported joint kind, the serial
arms of example-robot-data where it is installed (``pip install .[arms-test]``), and the PUMA
560 written as a URDF from the project's own values against its dedicated kernels; the URDF
elements the kernels refuse, each in one line."""
from __future__ import annotations

import dataclasses
import math
import re
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robotctl_ros.models.dh_urdf import DhLink, dh_urdf
from robotctl_ros.models.urdf import UrdfModel, UrdfModelParams, joints_apart
from robotctl_ros.params import ParameterError

ROOT = Path(__file__).resolve().parent.parent
ARMS = ROOT / "robotctl_ros" / "arms"
TOL = 1e-10
#: Pinocchio 3+ carries the armature in CRBA, RNEA and ABA (2.x ignores it)
ARMATURE_IN_PINOCCHIO = int(pin.__version__.split(".")[0]) >= 3

#: every kind the kernels take: an unaligned revolute joint, a fixed joint merged, a
#: continuous joint, a prismatic joint off the axes, a gripper branch off the chain (locked),
#: URDF damping and friction
SYNTHETIC = """<?xml version="1.0"?>
<robot name="synthetic">
  <link name="world"/>
  <link name="base">
    <inertial>
    <mass value="2"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
    </inertial>
    </link>
  <joint name="mount" type="fixed"><parent link="world"/><child link="base"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.2 -0.1 0.4"/></joint>
  <link name="a"><inertial><origin xyz="0.05 0.02 0.1" rpy="0.3 0.1 -0.2"/><mass value="3.1"/>
    <inertia ixx="0.05" ixy="0.001" ixz="-0.002" iyy="0.04" iyz="0.003" izz="0.03"/>
    </inertial>
    </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0.3 0.4 0.866"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/>
    <dynamics damping="0.5" friction="0.1"/>
    </joint>
  <link name="a_cover"><inertial><origin xyz="0.1 0 0"/><mass value="0.4"/>
    <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.004"/></inertial></link>
  <joint name="cover" type="fixed"><parent link="a"/><child link="a_cover"/>
    <origin xyz="0 0.05 0.1" rpy="0.5 0 0"/></joint>
  <link name="b"><inertial><origin xyz="0.2 0 0"/><mass value="2.2"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.06"/></inertial></link>
  <joint name="j2" type="continuous"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.3" rpy="1.5707963 0 0"/><axis xyz="0 0 1"/>
    <limit effort="40" velocity="4"/></joint>
  <link name="c"><inertial><origin xyz="0 0 0.05"/><mass value="1.3"/>
    <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.001"/></inertial></link>
  <joint name="j3" type="prismatic"><parent link="b"/><child link="c"/>
    <origin xyz="0.4 0 0" rpy="0 0.3 0"/><axis xyz="0.6 0 0.8"/>
    <limit lower="-0.1" upper="0.2" effort="100" velocity="0.5"/></joint>
  <link name="d"><inertial><origin xyz="0.01 0.02 0.03"/><mass value="0.7"/>
    <inertia ixx="0.001" ixy="0.0001" ixz="0" iyy="0.0015" iyz="0" izz="0.001"/></inertial></link>
  <joint name="j4" type="revolute"><parent link="c"/><child link="d"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.7"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/></joint>
  <link name="finger"><inertial><origin xyz="0 0 0.02"/><mass value="0.1"/>
    <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="finger_joint" type="prismatic"><parent link="d"/><child link="finger"/>
    <origin xyz="0 0.03 0.05"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
    </joint>
  <link name="tool"/>
  <joint name="tool_fixed" type="fixed"><parent link="d"/><child link="tool"/>
    <origin xyz="0 0 0.12" rpy="0 0.4 0"/></joint>
</robot>
"""


def reference(text: str, root: str, tip: str):
    """Pinocchio's own model of the chain: the URDF with every joint off the path root -> tip
    locked at neutral (buildReducedModel), and its tip frame."""
    full = pin.buildModelFromXML(joints_apart(text))    # (a joint named as a link: renamed)
    tip_frame = full.frames[full.getFrameId(tip, pin.FrameType.BODY)]
    parent = getattr(tip_frame, "parentJoint", None)
    parent = tip_frame.parent if parent is None else parent
    support = set(full.supports[parent])
    lock = [j for j in range(1, full.njoints) if j not in support]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    return model, model.getFrameId(tip, pin.FrameType.BODY)


def pin_q(model, q: np.ndarray) -> np.ndarray:
    """Pinocchio's configuration of joint angles q: [cos, sin] for a continuous joint."""
    out = []
    for j, qi in zip(model.joints[1:], q, strict=True):
        out += [math.cos(qi), math.sin(qi)] if j.nq == 2 else [qi]
    return np.array(out)


def relative(a, b) -> float:
    """|a - b| relative to |b|, or absolute where b is all but 0 (a vertical rotor: no bias)."""
    return float(np.max(np.abs(np.asarray(a) - b)) / max(np.max(np.abs(b)), 1e-12))


def check_against_pinocchio(text: str, root: str, tip: str, states: int = 200,
                            seed: int = 0) -> None:
    model = UrdfModel(UrdfModelParams(robot_description=text, root_link=root, tip_link=tip))
    ref, tip_id = reference(text, root, tip)
    data = ref.createData()
    assert ref.nv == model.n
    rng = np.random.default_rng(seed)
    c = model.chain
    lo = np.where(np.isfinite(c.lower), c.lower, -math.pi)
    hi = np.where(np.isfinite(c.upper), c.upper, math.pi)
    for _ in range(states):
        q, dq = rng.uniform(lo, hi), rng.uniform(-2, 2, model.n)
        ddq, tau = rng.uniform(-5, 5, model.n), rng.uniform(-20, 20, model.n)
        qp = pin_q(ref, q)
        M = pin.crba(ref, data, qp)
        M = np.triu(M) + np.triu(M, 1).T
        assert relative(model.mass_matrix(q), M) < TOL
        assert relative(model.bias(q, dq), pin.rnea(ref, data, qp, dq, np.zeros(model.n))) < TOL
        assert relative(model.inverse_dynamics(q, dq, ddq) - model.joint_friction(dq),
                        pin.rnea(ref, data, qp, dq, ddq)) < TOL
        assert relative(model.forward_dynamics(q, dq, tau), pin.aba(ref, data, qp, dq, tau)) \
            < TOL
        J = np.reshape(pin.computeFrameJacobian(ref, data, qp, tip_id,
                                                pin.ReferenceFrame.LOCAL_WORLD_ALIGNED),
                       (6, -1))         # (one joint's comes back as a vector)
        assert relative(model.jacobian(q), J) < TOL
        pin.updateFramePlacements(ref, data)
        p = data.oMf[tip_id].translation
        assert relative(model.pose(q)[:3], p) < TOL


@pytest.mark.parametrize("arm", ["ur5e", "panda"])
def test_the_shipped_arms_equal_pinocchio_at_200_random_states(arm):
    check_against_pinocchio((ARMS / f"{arm}.urdf").read_text(), "base_link", "tool0")


def test_every_joint_kind_fixed_joints_and_a_locked_branch_equal_pinocchio():
    check_against_pinocchio(SYNTHETIC, "world", "tool")
    model = UrdfModel(UrdfModelParams(robot_description=SYNTHETIC, root_link="world",
                                      tip_link="tool"))
    c = model.chain
    assert c.joint_names == ("j1", "j2", "j3", "j4")       # the finger is off the chain
    assert c.continuous == (False, True, False, False)
    assert c.kinds.tolist() == [0.0, 2.0, 1.0, 0.0]       # unaligned, about z, prismatic
    assert np.isinf(c.lower[1]) and np.isinf(c.upper[1])
    np.testing.assert_allclose(c.damping, [0.5, 0, 0, 0])
    np.testing.assert_allclose(c.friction, [0.1, 0, 0, 0])
    np.testing.assert_allclose(c.effort, [50, 40, 100, 10])


def test_a_chain_rooted_below_the_urdfs_root_equals_pinocchio_in_its_root_frame():
    """Root the chain at link 'a' (j1 locked): dynamics equal; the pose is in a's frame."""
    model = UrdfModel(UrdfModelParams(robot_description=SYNTHETIC, root_link="a",
                                      tip_link="tool", gravity=(0.0, 0.0, -9.81)))
    ref, tip_id = reference(SYNTHETIC, "world", "tool")
    data = ref.createData()
    rng = np.random.default_rng(3)
    for _ in range(50):
        q, dq = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        full_q = np.concatenate([[0.0], q])
        qp, v = pin_q(ref, full_q), np.concatenate([[0.0], dq])
        M = pin.crba(ref, data, qp)
        M = np.triu(M) + np.triu(M, 1).T
        assert relative(model.mass_matrix(q), M[1:, 1:]) < TOL
        assert relative(model.bias(q, dq), pin.rnea(ref, data, qp, v, np.zeros(4))[1:]) < TOL
        pin.framesForwardKinematics(ref, data, qp)
        a = data.oMf[ref.getFrameId("a")]
        tool = a.inverse() * data.oMf[tip_id]
        assert relative(model.pose(q)[:3], tool.translation) < TOL


def test_the_armature_adds_to_the_mass_matrix_diagonal_and_to_the_torque():
    text = (ARMS / "panda.urdf").read_text()
    arm = np.linspace(0.05, 0.2, 7)
    bare = UrdfModel(UrdfModelParams(robot_description=text, root_link="base_link",
                                     tip_link="tool0"))
    geared = UrdfModel(UrdfModelParams(robot_description=text, root_link="base_link",
                                       tip_link="tool0", armature=tuple(arm)))
    q, dq, ddq = np.full(7, 0.3), np.full(7, -0.2), np.linspace(-1, 1, 7)
    np.testing.assert_allclose(geared.mass_matrix(q), bare.mass_matrix(q) + np.diag(arm),
                               rtol=TOL, atol=1e-14)
    np.testing.assert_allclose(geared.inverse_dynamics(q, dq, ddq),
                               bare.inverse_dynamics(q, dq, ddq) + arm * ddq, rtol=TOL)
    if ARMATURE_IN_PINOCCHIO:
        ref, _ = reference(text, "base_link", "tool0")
        ref.armature = arm
        data = ref.createData()
        tau = np.linspace(-3, 3, 7)
        assert relative(geared.forward_dynamics(q, dq, tau), pin.aba(ref, data, q, dq, tau)) \
            < TOL


def test_the_shipped_urdfs_are_what_scripts_arms_writes():
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        import arms
    finally:
        sys.path.remove(str(ROOT / "scripts"))
    for name, text in arms.urdfs().items():
        assert (ARMS / name).read_text() == text, f"{name}: run python scripts/arms.py"


def test_the_puma_560_written_as_a_urdf_reproduces_its_dedicated_kernels():
    """The PUMA's DH table and inertias of config/puma_fs_impedance.yaml as a URDF: M, C q̇ + g
    equal the dedicated kernels (kernels.puma) to 1e-10 at 200 random states."""
    from conftest import CONFIG
    from robotctl_ros.kernels import puma
    from robotctl_ros.models.puma560 import Puma560Model
    from robotctl_ros.scenario import load_scenario
    published = load_scenario(CONFIG / "puma_fs_impedance.yaml").plant()[1].params.model
    inertia = np.reshape(published.inertia, (6, 3)).copy()
    # a URDF holds what a body can have (checked at load); the published inertias are not all
    # that: link 1's is its moment about its own axis (y in its DH frame) alone, and half of
    # it about each other axis (which never act: link 1 turns about y only) changes nothing;
    # link 3's break the triangle inequality (0.066 + 0.0125 < 0.086): izz 0.025 here, for
    # both models
    inertia[0, [0, 2]] = inertia[0, 1] / 2
    inertia[2, 2] = 0.025
    p = dataclasses.replace(published, inertia=tuple(inertia.ravel()))
    links = [DhLink(p.a[j], p.d[j], p.alpha[j], max(p.m[j], 1e-300), tuple(p.r_c[3 * j:3 * j + 3]),
                    (inertia[j, 0], 0, 0, inertia[j, 1], 0, inertia[j, 2]),
                    -math.pi, math.pi, 10.0, 100.0) for j in range(6)]
    text = dh_urdf("puma560", links, "standard")
    model = UrdfModel(UrdfModelParams(robot_description=text, root_link="base_link",
                                      tip_link="tool0", gravity=(0.0, 0.0, -p.g)))
    dedicated = Puma560Model(p)
    mp, w = dedicated.pack(), np.zeros(puma.PLANT_WORK)
    D, b = np.empty(36), np.empty(6)
    rng = np.random.default_rng(7)
    for _ in range(200):
        q, dq = rng.uniform(-math.pi, math.pi, 6), rng.uniform(-2, 2, 6)
        puma.mass_and_bias(mp, q, dq, np.zeros(6), w, D, b)
        assert relative(model.mass_matrix(q), D.reshape(6, 6)) < TOL
        assert relative(model.bias(q, dq), b) < TOL
        assert relative(model.gravity(q), dedicated.gravity(q)) < TOL
        assert relative(model.pose(q)[:3], dedicated.pose(q)[:3]) < TOL


# -- example-robot-data (optional: pip install .[arms-test]) ---------------------------------
#: example-robot-data 6's fixed-base serial arms (and pendulums): each must build and equal
#: Pinocchio; the rest of its URDFs (hands, humanoids, quadrupeds, drones) must build or be
#: refused in one line
ERD_ARMS = {"ur_description/urdf/ur3_robot.urdf", "ur_description/urdf/ur5_robot.urdf",
            "ur_description/urdf/ur10_robot.urdf", "ur_description/urdf/ur3_gripper.urdf",
            "ur_description/urdf/ur5_gripper.urdf",
            "ur_description/urdf/ur3_joint_limited_robot.urdf",
            "ur_description/urdf/ur5_joint_limited_robot.urdf",
            "ur_description/urdf/ur10_joint_limited_robot.urdf",
            "panda_description/urdf/panda.urdf", "panda_description/urdf/panda_collision.urdf",
            "kinova_description/robots/kinova.urdf", "xarm_description/urdf/xarm7.urdf",
            "z1_description/urdf/z1.urdf", "so_arm_description/urdf/so100.urdf",
            "so_arm_description/urdf/so101.urdf", "baxter_description/urdf/baxter.urdf",
            "talos_data/robots/talos_left_arm.urdf",
            "finger_edu_description/robots/finger_edu.urdf",
            "asr_twodof_description/urdf/TwoDofs.urdf",
            "double_pendulum_description/urdf/double_pendulum.urdf",
            "double_pendulum_description/urdf/double_pendulum_continuous.urdf",
            "double_pendulum_description/urdf/double_pendulum_simple.urdf"}


def _robots_dir() -> Path | None:
    """example-robot-data's robots/ (the wheel puts it under its cmeel prefix), or None."""
    from importlib import metadata
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        return None
    for rel in ("cmeel.prefix/share/example-robot-data/robots", "share/example-robot-data/robots"):
        path = Path(dist.locate_file(rel))
        if path.is_dir():
            return path
    return None


def deepest_chain(text: str) -> tuple[str, str]:
    """(root, tip) of the URDF's longest chain without a mimic joint: the root link and the
    leaf below the most moving joints."""
    robot = ET.fromstring(text)
    parent = {j.find("child").get("link"): j for j in robot.findall("joint")}
    links = [link.get("name") for link in robot.findall("link")]
    root = next(name for name in links if name not in parent)
    best, tip = -1, root
    for link in links:
        moving, node, ok = 0, link, True
        while node in parent:
            joint = parent[node]
            ok &= joint.find("mimic") is None
            moving += joint.get("type") in ("revolute", "continuous", "prismatic")
            node = joint.find("parent").get("link")
        if ok and moving > best:
            best, tip = moving, link
    return root, tip


def _erd_urdfs() -> list:
    robots = _robots_dir()
    if robots is None:
        return [pytest.param(None, marks=pytest.mark.skip(
            reason="example-robot-data is not installed (pip install .[arms-test])"))]
    return sorted(str(p.relative_to(robots)) for p in robots.rglob("*.urdf"))


def test_every_serial_arm_listed_is_in_example_robot_data():
    robots = _robots_dir()
    if robots is None:
        pytest.skip("example-robot-data is not installed (pip install .[arms-test])")
    assert ERD_ARMS <= set(_erd_urdfs()), sorted(ERD_ARMS - set(_erd_urdfs()))


@pytest.mark.parametrize("path", _erd_urdfs())
def test_every_urdf_of_example_robot_data_builds_or_is_refused_in_one_line(path):
    """Its deepest chain: a serial arm builds and equals Pinocchio; any other URDF equals
    Pinocchio too or is refused with a ParameterError naming the element (a hand's inertia
    breaking the triangle inequality, a link moved without mass), never another exception."""
    text = (_robots_dir() / path).read_text()
    if not ET.fromstring(text).findall("link"):          # (an empty xacro stub: ur3.urdf)
        with pytest.raises(ParameterError, match="is not in the URDF \\(its links: none\\)"):
            _model(text, "base_link", "tool0")
        return
    root, tip = deepest_chain(text)
    if path in ERD_ARMS:
        check_against_pinocchio(text, root, tip, states=50)
        return
    try:
        check_against_pinocchio(text, root, tip, states=20)
    except ParameterError as err:           # (one line, naming the element or the key)
        assert "\n" not in str(err) and ("<link name=" in err.problem or "<joint name=" in
                                         err.problem or err.key == "tip_link"), str(err)


# -- what is refused, in one line -------------------------------------------------------------
def _model(text: str, root="world", tip="tool", **kw):
    return UrdfModel(UrdfModelParams(robot_description=text, root_link=root, tip_link=tip,
                                     **kw))


@pytest.mark.parametrize(("edit", "key", "words"), [
    (lambda s: s.replace("</robot>", ""), "robot_description", "malformed URDF XML at line"),
    (lambda s: s.replace('type="continuous"', 'type="floating"'), "robot_description",
     "<joint name='j2' type='floating'>"),
    (lambda s: s.replace('type="continuous"', 'type="planar"'), "robot_description",
     "a planar joint"),
    (lambda s: s.replace('type="continuous"', 'type="spherical"'), "robot_description",
     "the kernels support revolute, continuous, prismatic and fixed"),
    (lambda s: s.replace('<limit lower="-0.1" upper="0.2"', '<limit lower="0.3" upper="0.2"'),
     "robot_description", "<joint name='j3' type='prismatic'><limit lower='0.3' upper='0.2'>"),
    (lambda s: s.replace('<axis xyz="0.6 0 0.8"/>',
                         '<axis xyz="0.6 0 0.8"/><mimic joint="j1"/>'),
     "robot_description", "<joint name='j3' type='prismatic'> has a <mimic>"),
    (lambda s: s.replace('<joint name="j4" type="revolute"><parent link="c"/>',
                         '<joint name="j4" type="revolute"><parent link="b"/>').replace(
        '<joint name="tool_fixed"', '<joint name="loop" type="fixed"><parent link="a"/>'
        '<child link="d"/></joint><joint name="tool_fixed"'),
     "robot_description", "is the child of <joint name='j4'> and <joint name='loop'>"),
])
def test_bad_urdfs_are_refused_naming_the_element(edit, key, words):
    with pytest.raises(ParameterError) as err:
        _model(edit(SYNTHETIC))
    assert err.value.key == key and words in err.value.problem, str(err.value)
    assert "\n" not in str(err.value)


def test_a_moving_link_without_inertia_is_refused():
    text = re.sub(r'<link name="c">.*?</link>', '<link name="c"/>', SYNTHETIC, flags=re.S)
    assert text != SYNTHETIC
    with pytest.raises(ParameterError, match="<joint name='j3'> moves a body without mass"):
        _model(text)


@pytest.mark.parametrize(("kw", "key", "words"), [
    (dict(root="nowhere"), "root_link", "<link name='nowhere'> is not in the URDF"),
    (dict(tip="nothing"), "tip_link", "<link name='nothing'> is not in the URDF"),
    (dict(root="b", tip="a"), "tip_link", "is not below <link name='b'>"),
    (dict(root="a", tip="a_cover"), "tip_link", "no moving joint between"),
    (dict(armature=(0.1, 0.2)), "armature", "expected 4 values"),
])
def test_bad_chains_are_refused_naming_the_key(kw, key, words):
    args = {"root": "world", "tip": "tool", **kw}
    with pytest.raises(ParameterError) as err:
        _model(SYNTHETIC, args.pop("root"), args.pop("tip"), **args)
    assert err.value.key == key and words in err.value.problem, str(err.value)


def test_a_missing_file_and_both_or_no_sources_are_refused():
    with pytest.raises(ParameterError, match="cannot read the URDF file 'no/such.urdf'"):
        UrdfModel(UrdfModelParams(urdf="no/such.urdf", root_link="a", tip_link="b"))
    with pytest.raises(ParameterError, match="exactly one of them"):
        UrdfModel(UrdfModelParams(urdf="x.urdf", robot_description=SYNTHETIC, root_link="a",
                                  tip_link="b"))
    with pytest.raises(ParameterError, match="package 'no_such_package' not found"):
        UrdfModel(UrdfModelParams(urdf="package://no_such_package/x.urdf", root_link="a",
                                  tip_link="b"))


def test_a_urdf_too_large_to_be_an_arm_is_refused_before_parsing(tmp_path):
    """A URDF over MAX_URDF_BYTES (file or text) is refused at once, naming its key."""
    import time

    from robotctl_ros.models.urdf import MAX_URDF_BYTES
    padding = "<!-- " + "x" * MAX_URDF_BYTES + " -->"
    big = SYNTHETIC.replace("</robot>", padding + "</robot>")
    path = tmp_path / "big.urdf"
    path.write_text(big)
    for kwargs, key in (({"urdf": str(path)}, "urdf"),
                        ({"robot_description": big}, "robot_description")):
        start = time.monotonic()
        with pytest.raises(ParameterError, match="refused before parsing") as err:
            UrdfModel(UrdfModelParams(root_link="world", tip_link="tool", **kwargs))
        assert err.value.key == key and time.monotonic() - start < 1.0


def test_a_urdf_with_more_joints_than_the_bound_is_refused_before_parsing():
    """Pinocchio's data grows as n³ in the joints (400 take 9 s, benchmarks/
    bench_urdf_parse.py): over MAX_URDF_JOINTS, refused at once; at the bound, it loads."""
    from robotctl_ros.models.urdf import MAX_URDF_JOINTS
    link = DhLink(0.1, 0.05, 0.3, 1.0, (0.05, 0.0, 0.0), (0.01, 0, 0, 0.01, 0, 0.015),
                  -3.0, 3.0, 2.0, 50.0)
    ok = UrdfModel(UrdfModelParams(robot_description=dh_urdf("ok", [link] * MAX_URDF_JOINTS,
                                                             "standard"),
                                   root_link="base_link", tip_link="tool0"))
    assert ok.n == MAX_URDF_JOINTS
    start = time.monotonic()
    with pytest.raises(ParameterError, match=f"{MAX_URDF_JOINTS + 1} joints that are not "
                       f"fixed: a URDF of at most {MAX_URDF_JOINTS} is read"):
        UrdfModel(UrdfModelParams(robot_description=dh_urdf(
            "big", [link] * (MAX_URDF_JOINTS + 1), "standard"), root_link="base_link",
            tip_link="tool0"))
    assert time.monotonic() - start < 1.0


def test_a_joint_named_as_a_link_builds_links_are_found_as_bodies():
    """Legal URDF (Unitree's Z1 names a link and a joint ``gripperStator``): the chain's links
    are looked up as body frames, so the same model results."""
    same = SYNTHETIC.replace('<joint name="tool_fixed"', '<joint name="tool"')
    assert same != SYNTHETIC
    np.testing.assert_array_equal(_model(same).pack(), _model(SYNTHETIC).pack())


def test_what_only_urdfdom_refuses_is_said_in_the_one_line_not_on_stderr(capfd):
    """A revolute joint without <limit>: urdfdom's own words captured into the line."""
    text = SYNTHETIC.replace('<limit lower="-3" upper="3" effort="10" velocity="5"/>', "")
    with pytest.raises(ParameterError, match=r"\(urdfdom: Joint \[j4\] is of type REVOLUTE "
                       r"but it does not specify limits\)"):
        _model(text)
    assert "Error" not in capfd.readouterr().err


@pytest.mark.parametrize(("old", "new", "words"), [
    ('<origin xyz="0 0 0.1" rpy="0 0 0.7"/>', '<origin xyz="0 0.1"/>',
     "<joint name='j4'>/<origin> xyz='0 0.1': 2 numbers, 3 needed"),
    ('<mass value="0.7"/>', '<mass value=""/>',
     "<link name='d'>/<inertial>/<mass> value='': 0 numbers, 1 needed"),
    ('<mass value="0.7"/>', '<mass value="1e300"/>',
     "value='1e300': beyond ±1e+12"),
    ('<origin xyz="0.1 -0.2 0.3" rpy="0.2 -0.1 0.4"/>', '<origin xyz="0 36401256 0"/>',
     "<joint name='mount'>/<origin> xyz='0 36401256 0': beyond ±100 m"),
    ('<axis xyz="1 0 0"/>', '<axis xyz="2 0 0"/>',
     "<joint name='j4'>/<axis xyz='2 0 0'>: not a unit vector (norm 2)"),
    ('<joint name="j4" type="revolute"><parent link="c"/>',
                         '<joint name="j4" type="revolute"><parent link="nowhere"/>',
     "<joint name='j4'> parent: <parent link='nowhere'> is not a link of the URDF"),
    ('<mass value="0.7"/>', '<mass value="-0.7"/>',
     "<link name='d'>/<inertial>/<mass value='-0.7'>: a mass must be >= 0 kg"),
    ('<mass value="0.7"/>', '<mass value="0"/>',
     "izz='0.001'>: an inertia without mass (<mass value='0'>)"),
    ('ixx="0.001" ixy="0.0001"', 'ixx="0.004" ixy="0.0001"',
     "break the triangle inequality"),
    ('ixx="0.001" ixy="0.0001"', 'ixx="inf" ixy="0.0001"',
     "<link name='d'>/<inertial>/<inertia> ixx='inf': not finite"),
    ('ixx="0.001" ixy="0.0001"', 'ixx="nan" ixy="0.0001"',
     "<link name='d'>/<inertial>/<inertia> ixx='nan': not finite"),
    ('ixx="0.001" ixy="0.0001"', 'ixx="-0.001" ixy="0.0001"',
     "<link name='d'>/<inertial>/<inertia ixx='-0.001' ixy='0.0001' ixz='0' iyy='0.0015' "
     "iyz='0' izz='0.001'>: not positive semidefinite"),
    ('<origin xyz="0.01 0.02 0.03"/><mass value="0.7"/>',
                         '<origin xyz="0.01 nan 0.03"/><mass value="0.7"/>',
     "<link name='d'>/<inertial>/<origin> xyz='0.01 nan 0.03': not finite"),
    ('<axis xyz="1 0 0"/>\n    <limit lower="-3"',
                         '<axis xyz="0 0 0"/>\n    <limit lower="-3"',
     "<joint name='j4'>/<axis xyz='0 0 0'>: an axis needs three values, not all zero"),
    ('<limit lower="-3" upper="3" effort="10" velocity="5"/>',
                         '<limit lower="-3" upper="inf" effort="10" velocity="5"/>',
     "<limit> upper='inf': not finite"),
    ('<limit lower="-3" upper="3" effort="10" velocity="5"/>',
                         '<limit lower="-3" upper="3" effort="-10" velocity="5"/>',
     "<joint name='j4'>/<limit effort='-10'>: must be >= 0"),
])
def test_physically_impossible_urdf_values_are_refused_before_parsing(old, new, words):
    """Checked before Pinocchio's parser (its stderr never is the message), one line naming
    the element; the key is where the URDF came from (the scenario adds its section)."""
    text = SYNTHETIC.replace(old, new)
    assert text != SYNTHETIC
    with pytest.raises(ParameterError) as err:
        _model(text)
    assert err.value.key == "robot_description" and words in err.value.problem, str(err.value)
    assert "\n" not in str(err.value)


# -- fuzz: any attribute value, a model or one line ---------------------------------------------
_NUMERIC = re.compile(r'(\b(?:xyz|rpy|value|ixx|ixy|ixz|iyy|iyz|izz|lower|upper|effort|velocity|'
                      r'damping|friction)=")([^"]*)(")')
_SLOTS = len(_NUMERIC.findall(SYNTHETIC))
_value = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                   st.lists(st.floats(allow_nan=True, allow_infinity=True, width=32),
                            max_size=4).map(lambda v: " ".join(map(repr, v))),
                   st.text(alphabet="0123456789.-+eEinfa ", max_size=12))


@settings(max_examples=120, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(edits=st.dictionaries(st.integers(0, _SLOTS - 1), _value, min_size=1, max_size=4))
def test_any_urdf_attribute_value_gives_a_model_or_one_line(capfd, edits):
    """Fuzz: the synthetic arm with up to four numeric attributes replaced by anything (numbers
    of any size, NaN, inf, several or none, garbage): a model whose mass matrix is finite and
    symmetric positive definite, or a ParameterError in one line, never another exception."""
    slot = iter(range(_SLOTS))
    text = _NUMERIC.sub(lambda m: m.group(1) + edits.get(next(slot), m.group(2)) + m.group(3),
                        SYNTHETIC)
    try:
        model = _model(text)
    except ParameterError as err:
        assert "\n" not in str(err), str(err)
        return
    finally:
        assert "Error:" not in capfd.readouterr().err     # (urdfdom's stderr: never shown)
    M = model.mass_matrix(np.zeros(model.n))
    assert np.isfinite(M).all() and np.allclose(M, M.T)
    assert np.linalg.eigvalsh(M).min() >= -1e-9 * max(1.0, np.abs(M).max()), M
