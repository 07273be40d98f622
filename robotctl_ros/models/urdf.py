"""Any serial arm from its URDF: the chain from a root link to a tip link, parsed by Pinocchio
into flat arrays, its dynamics the compiled kernels of :mod:`robotctl_ros.kernels.chain`.

Pinocchio reads the URDF (fixed joints merged into their parent bodies, continuous joints
kept as unbounded revolute ones); joints off the chain (a gripper's fingers, a second arm) are
locked at their neutral position and their bodies merged into the chain's
(``buildReducedModel``). The parsed :class:`Chain` never changes; Pinocchio's reduced model
stays beside it as the reference the kernels are tested against
(``test_urdf_model.py``). What the kernels do not support is refused in one line naming the
URDF element: mimic joints, floating and planar joints, closed chains (a link with two
parents), a moving body without mass, a lower limit above the upper one.

Units: m, rad, kg, kg·m², N·m (N for a prismatic joint).
"""
from __future__ import annotations

import contextlib
import functools
import os
import sys
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from robotctl_ros.kernels import chain as kernels
from robotctl_ros.models.base import Model, ModelData
from robotctl_ros.paramfile import resolve_path
from robotctl_ros.params import MAX_MAGNITUDE, REQUIRED, ParameterError, spec

#: the joint types the kernels support, and how Pinocchio names their models
_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
_CONTINUOUS = {"JointModelRUBX", "JointModelRUBY", "JointModelRUBZ",
               "JointModelRevoluteUnboundedUnaligned"}
_PRISMATIC = {"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"}
#: URDF joint types on a chain: moving ones, and fixed
_MOVING_TYPES = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class UrdfModelParams:
    """A chain of a URDF: where the URDF is, which links bound the chain, what it adds."""

    urdf: str = spec("", "the URDF file: a path (absolute or from the working directory) or "
                     "package://<package>/<path> (the shipped arms: package://robotctl_ros/"
                     "arms/ur5e.urdf, .../panda.urdf); give this or robot_description")
    robot_description: str = spec("", "the URDF text itself, as ROS nodes receive it on "
                                  "robot_description; give this or urdf")
    root_link: str = spec(REQUIRED, "the link the chain starts from: fixed, its frame the "
                          "root frame every pose, Jacobian and wrench is given in")
    tip_link: str = spec(REQUIRED, "the link the chain ends at: its frame is the tool frame")
    armature: tuple[float, ...] = spec((), "rotor inertia reflected to each joint, added to "
                                       "M(q)'s diagonal; empty: none", unit="kg·m² (kg "
                                       "prismatic)", low=0.0)
    gravity: tuple[float, ...] = spec((0.0, 0.0, -9.81), "gravity in the URDF's world frame "
                                      "(its root link's)", unit="m/s^2", size=3)
    damping: tuple[float, ...] = spec((), "viscous joint friction b per joint in the inverse "
                                      "dynamics (computed torque); empty: the URDF's "
                                      "<dynamics damping>", unit="N·m·s/rad (N·s/m)",
                                      low=0.0)
    friction: tuple[float, ...] = spec((), "Coulomb joint friction f_c per joint, as f_c "
                                       "tanh(q̇/friction_slope); empty: the URDF's <dynamics "
                                       "friction>", unit="N·m (N)", low=0.0)
    friction_slope: float = spec(0.01, "v_s of the smooth sign tanh(q̇/v_s) of the Coulomb "
                                 "friction", unit="rad/s (m/s)", low=0.0, strict_low=True)


@dataclass(frozen=True)
class Chain:
    """The chain root -> tip as flat arrays (n joints, chain order), root-frame placements."""

    joint_names: tuple[str, ...]
    #: per joint: 0 revolute, 1 prismatic, 2 revolute about +z (the kernels' shortcut);
    #: continuous (unbounded revolute)
    kinds: np.ndarray
    continuous: tuple[bool, ...]
    #: joint i's frame in joint i-1's (i = 0: in the root frame) at q_i = 0: (n, 3, 3), (n, 3)
    placement_R: np.ndarray
    placement_p: np.ndarray
    #: the unit axis of each joint in its own frame (n, 3)
    axis: np.ndarray
    #: the moving body of each joint (fixed children merged): mass (n,) [kg], centre of mass
    #: (n, 3) [m] and inertia about it (n, 3, 3) [kg·m²], in the joint's frame
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    #: the tool frame (the tip link's) in the last joint's frame
    tool_R: np.ndarray
    tool_p: np.ndarray
    #: the root frame in the URDF's world frame (locked joints above it at neutral)
    root_R: np.ndarray
    root_p: np.ndarray
    #: URDF <limit> and <dynamics> per joint (inf where none): position [rad, m], velocity
    #: [rad/s, m/s], effort [N·m, N], viscous damping [N·m·s/rad], Coulomb friction [N·m]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    damping: np.ndarray
    friction: np.ndarray
    #: every link's frame to draw: (name, the chain joint it moves with (-1: the root),
    #: rotation and origin in that joint's frame)
    link_frames: tuple[tuple[str, int, np.ndarray, np.ndarray], ...]
    #: the URDF text, for robot_description
    urdf_text: str

    @property
    def n(self) -> int:
        return len(self.joint_names)


def _bad(key: str, problem: str) -> ParameterError:
    """The error of a URDF problem (a short name: the messages are long)."""
    return ParameterError(key, problem)


#: a URDF larger than this is refused before it is parsed (a 7-joint arm's is tens of kB;
#: meshes are referenced, not inlined)
MAX_URDF_BYTES = 2 << 20
#: |xyz| of an <origin> [m]: a link (or its centre of mass) farther than this from its parent
#: is refused (the chain kernels work in the root's frame: 36,000 km away, m·r² has no digits
#: left for the arm's own inertia and the mass matrix comes out indefinite)
MAX_OFFSET_M = 100.0
#: the most joints that are not fixed a URDF may have (refused before parsing): Pinocchio's
#: data for n joints costs about n³ (100 joints 0.06 s, 400 joints 9 s: a time bomb); a
#: humanoid with hands has about 60, an arm 6 or 7
MAX_URDF_JOINTS = 128


def read_urdf(urdf: str, robot_description: str) -> tuple[str, str]:
    """(URDF text, the key it came from): from the file ``urdf`` or the text
    ``robot_description`` (exactly one given), at most :data:`MAX_URDF_BYTES`."""
    if bool(urdf) == bool(robot_description):
        raise _bad("urdf", "give the URDF as a file (urdf) or as text (robot_description), "
                   "exactly one of them")
    too_big = (f"a URDF over {MAX_URDF_BYTES} bytes is refused before parsing (an arm's is "
               f"tens of kB: are meshes inlined?)")
    if robot_description:
        if len(robot_description) > MAX_URDF_BYTES:
            raise _bad("robot_description", f"{len(robot_description)} characters: {too_big}")
        return robot_description, "robot_description"
    path = resolve_path(urdf, "urdf")
    try:
        if path.is_file() and path.stat().st_size > MAX_URDF_BYTES:
            raise _bad("urdf", f"'{urdf}' has {path.stat().st_size} bytes: {too_big}")
        return path.read_text(encoding="utf-8"), "urdf"
    except OSError as err:
        raise _bad("urdf", f"cannot read the URDF file '{urdf}' ({path}): "
                   f"{err.strerror or err}") from None


def _check_xml(text: str, key: str, root_link: str, tip_link: str) -> None:
    """What the kernels refuse, said with the URDF element: malformed XML, unknown links,
    closed chains; on the chain mimic, floating or planar joints and inverted limits; and
    what the chain moves, physically impossible values (:func:`_check_physics`)."""
    try:
        robot = ET.fromstring(text)
    except ET.ParseError as err:
        line, col = err.position
        raise _bad(key, f"malformed URDF XML at line {line}, column {col}: {err}") from None
    if robot.tag != "robot":
        raise _bad(key, f"the URDF's root element is <{robot.tag}>, not <robot>")
    free = sum(j.get("type") != "fixed" for j in robot.findall("joint"))
    if free > MAX_URDF_JOINTS:
        raise _bad(key, f"{free} joints that are not fixed: a URDF of at most "
                   f"{MAX_URDF_JOINTS} is read (an arm has 6 or 7; the model's data grows as "
                   f"n³)")
    links = [link.get("name") for link in robot.findall("link")]
    for which, link in (("root_link", root_link), ("tip_link", tip_link)):
        if link not in links:
            raise _bad(which, f"<link name='{link}'> is not in the URDF (its links: "
                       f"{', '.join(links) or 'none'})")
    path = _chain_path(_parents(robot, key), root_link, tip_link)
    for joint in path:
        _check_chain_joint(joint, key, root_link, tip_link)
    moving = [j for j in path if j.get("type") in _MOVING_TYPES]
    if not moving:
        raise _bad("tip_link", f"no moving joint between <link name='{root_link}'> and "
                   f"<link name='{tip_link}'>")
    moved = _subtree(robot, moving[0].find("child").get("link"))
    for joint in path[:path.index(moving[0])]:      # (the fixed ones placing the chain)
        _check_joint_numbers(joint, key)
    _check_physics(robot, key, moved)


def _parents(robot: ET.Element, key: str) -> dict[str, ET.Element]:
    """Each link's parent joint; a joint whose parent or child is not a link, or a link with
    two parents (a closed chain), refused naming the joint."""
    links = {link.get("name") for link in robot.findall("link")}
    parent_of: dict[str, ET.Element] = {}
    for joint in robot.findall("joint"):
        for end in ("parent", "child"):
            element = joint.find(end)
            if element is None or element.get("link") not in links:
                said = "none" if element is None else f"<{end} link='{element.get('link')}'>"
                raise _bad(key, f"<joint name='{joint.get('name')}'> {end}: {said} is not a "
                           f"link of the URDF")
        name = joint.find("child").get("link")
        if name in parent_of:
            raise _bad(key, f"<link name='{name}'> is the child of <joint name="
                       f"'{parent_of[name].get('name')}'> and <joint name='{joint.get('name')}'>"
                       f": a closed chain, which a URDF tree (and the kernels) cannot hold")
        parent_of[name] = joint
    return parent_of


def _chain_path(parent_of: dict[str, ET.Element], root_link: str, tip_link: str
                ) -> list[ET.Element]:
    """The joints from root_link down to tip_link, in order."""
    path, link = [], tip_link
    while link != root_link:
        joint = parent_of.get(link)
        if joint is None:
            raise _bad("tip_link", f"<link name='{tip_link}'> is not below <link name="
                       f"'{root_link}'> (root_link): no chain joins them")
        path.append(joint)
        link = joint.find("parent").get("link")
    return path[::-1]


def _check_chain_joint(joint: ET.Element, key: str, root_link: str, tip_link: str) -> None:
    name, kind = joint.get("name"), joint.get("type")
    where = f"<joint name='{name}' type='{kind}'>"
    if kind in ("floating", "planar"):
        raise _bad(key, f"{where} on the chain {root_link} -> {tip_link}: a {kind} joint "
                   f"(a moving base) is not supported; root the chain below it")
    if kind not in (*_MOVING_TYPES, "fixed"):
        raise _bad(key, f"{where}: the kernels support revolute, continuous, prismatic "
                   f"and fixed joints")
    if joint.find("mimic") is not None:
        raise _bad(key, f"{where} has a <mimic>: mimic joints are not supported on the chain")
    limit = joint.find("limit")
    if kind in ("revolute", "prismatic") and limit is not None:
        lo, hi = (_numbers(limit, a, f"{where}<limit>", key, "0")[0] for a in ("lower", "upper"))
        if lo > hi:
            raise _bad(key, f"{where}<limit lower='{lo:g}' upper='{hi:g}'>: lower above upper")


def _numbers(element: ET.Element, attribute: str, where: str, key: str,
             default: str = "0 0 0") -> np.ndarray:
    """The numbers of ``attribute`` (space-separated; three for a vector, ``xyz`` and
    ``rpy``, else one), refused unless so many, all finite and (but a <limit>'s, where 1e16
    is the exporters' "none") within ±MAX_MAGNITUDE."""
    text = element.get(attribute, default)
    count = 3 if attribute in ("xyz", "rpy") else 1
    try:
        values = np.array([float(v) for v in text.split()])
    except ValueError:
        raise _bad(key, f"{where} {attribute}='{text}': not numbers") from None
    if values.size != count:
        raise _bad(key, f"{where} {attribute}='{text}': {values.size} numbers, {count} needed")
    if not np.all(np.isfinite(values)):
        raise _bad(key, f"{where} {attribute}='{text}': not finite")
    if element.tag == "origin" and attribute == "xyz" and np.any(np.abs(values) > MAX_OFFSET_M):
        raise _bad(key, f"{where} {attribute}='{text}': beyond ±{MAX_OFFSET_M:g} m (no arm's "
                   f"link is that far from its parent; the kernels lose their digits)")
    if element.tag != "limit" and np.any(np.abs(values) > MAX_MAGNITUDE):
        raise _bad(key, f"{where} {attribute}='{text}': beyond ±{MAX_MAGNITUDE:g} (SI units: "
                   f"no arm has it)")
    return values


_INERTIA = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _check_inertial(link: ET.Element, key: str) -> None:
    """A link's <inertial> what a rigid body can have (physical consistency, Wensing et al.
    2017): finite; mass >= 0 kg; the inertia about the centre of mass symmetric with principal
    moments >= 0 satisfying the triangle inequalities I_a + I_b >= I_c (to a relative 1e-6, a
    CAD export's rounding); a massless link holds no inertia. (The limits of that set, which
    legal URDFs ship, pass: a massless frame, a point mass, a slender rod.)"""
    inertial = link.find("inertial")
    if inertial is None:
        return
    where = f"<link name='{link.get('name')}'>/<inertial>"
    mass_el, inertia_el = inertial.find("mass"), inertial.find("inertia")
    mass = _numbers(mass_el, "value", f"{where}/<mass>", key, "0")[0] \
        if mass_el is not None else 0.0
    if not mass >= 0.0:
        raise _bad(key, f"{where}/<mass value='{mass:g}'>: a mass must be >= 0 kg")
    origin = inertial.find("origin")
    if origin is not None:
        for attribute in ("xyz", "rpy"):
            _numbers(origin, attribute, f"{where}/<origin>", key)
    if inertia_el is None:
        return
    i = {name: _numbers(inertia_el, name, f"{where}/<inertia>", key, "0")[0]
         for name in _INERTIA}
    I = np.array([[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]],
                  [i["ixz"], i["iyz"], i["izz"]]])
    moments = np.linalg.eigvalsh(I)
    said = (f"{where}/<inertia ixx='{i['ixx']:g}' ixy='{i['ixy']:g}' ixz='{i['ixz']:g}' "
            f"iyy='{i['iyy']:g}' iyz='{i['iyz']:g}' izz='{i['izz']:g}'>")
    principal = [float(f"{m:.6g}") for m in moments]
    tolerance = max(1e-6 * abs(moments).max(), 1e-15)   # (a CAD export's rounding, 1e-35s)
    if mass == 0.0 and abs(moments).max() > 0.0:
        raise _bad(key, f"{said}: an inertia without mass (<mass value='0'>): no body has it")
    if moments[0] < -tolerance:
        raise _bad(key, f"{said}: not positive semidefinite (principal moments {principal} "
                   f"kg·m²): no body has it")
    if moments[0] + moments[1] < moments[2] - tolerance:
        raise _bad(key, f"{said}: the principal moments {principal} kg·m² break the triangle "
                   f"inequality ({principal[0]:g} + {principal[1]:g} < {principal[2]:g}): no "
                   f"body has it")


def _check_joint_numbers(joint: ET.Element, key: str) -> None:
    """A joint's <origin>, <axis> (a non-zero axis, normalised by the parser) and <limit>:
    finite, the limits ordered and the effort and velocity limits >= 0."""
    where = f"<joint name='{joint.get('name')}'>"
    origin = joint.find("origin")
    if origin is not None:
        for attribute in ("xyz", "rpy"):
            _numbers(origin, attribute, f"{where}/<origin>", key)
    axis = joint.find("axis")
    if axis is not None and joint.get("type") != "fixed":
        xyz = _numbers(axis, "xyz", f"{where}/<axis>", key, "1 0 0")
        if not np.linalg.norm(xyz) > 0.0:
            raise _bad(key, f"{where}/<axis xyz='{axis.get('xyz')}'>: an axis needs three "
                       f"values, not all zero")
        if abs(np.linalg.norm(xyz) - 1.0) > 1e-3:
            raise _bad(key, f"{where}/<axis xyz='{axis.get('xyz')}'>: not a unit vector "
                       f"(norm {np.linalg.norm(xyz):.6g}): give it normalized")
    limit = joint.find("limit")
    if limit is not None:
        values = {a: _numbers(limit, a, f"{where}/<limit>", key, "0")[0]
                  for a in ("lower", "upper", "effort", "velocity")}
        for a in ("effort", "velocity"):
            if values[a] < 0.0:
                raise _bad(key, f"{where}/<limit {a}='{values[a]:g}'>: must be >= 0")


def _subtree(robot: ET.Element, top: str) -> set[str]:
    """``top`` and every link below it: what the chain's first moving joint moves (the
    chain's links and the branches locked onto them)."""
    children: dict[str, list[str]] = {}
    for joint in robot.findall("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is not None and child is not None:
            children.setdefault(parent.get("link"), []).append(child.get("link"))
    out: set[str] = set()
    todo = [top]
    while todo:
        link = todo.pop()
        if link not in out:
            out.add(link)
            todo.extend(children.get(link, ()))
    return out


def _check_physics(robot: ET.Element, key: str, moved: set[str]) -> None:
    """The inertials of the ``moved`` links and the numbers of the joints above them,
    physically possible (before Pinocchio's parser sees the file; what does not move with the
    chain, a mobile base's antenna, is not the chain's)."""
    for link in robot.findall("link"):
        if link.get("name") in moved:
            _check_inertial(link, key)
    for joint in robot.findall("joint"):
        child = joint.find("child")
        if child is not None and child.get("link") in moved:
            _check_joint_numbers(joint, key)


def parent_joint(frame) -> int:
    return frame.parentJoint if hasattr(frame, "parentJoint") else frame.parent


def chain_model(text: str, key: str, root_link: str, tip_link: str):
    """The URDF's Pinocchio model reduced to the joints root_link -> tip_link (the others
    locked at neutral), its data at q = 0 (frames and joint Jacobians), and the root link's
    placement. Links are looked up as body frames (a joint may share a link's name)."""
    import pinocchio as pin
    failure = None
    with _stderr_captured() as said:
        try:
            full = pin.buildModelFromXML(joints_apart(text))
        except Exception as err:    # (Pinocchio's parser: its words, urdfdom's first line)
            failure = err
    if failure is not None:
        raise _bad(key, f"Pinocchio cannot build a model from this URDF: {failure}"
                   + (f" (urdfdom: {said[0]})" if said else ""))
    body = pin.FrameType.BODY
    tip_parent = parent_joint(full.frames[full.getFrameId(tip_link, body)])
    root_parent = parent_joint(full.frames[full.getFrameId(root_link, body)])
    support = list(full.supports[tip_parent])
    chain_ids = support[support.index(root_parent) + 1:]
    lock = [j for j in range(1, full.njoints) if j not in chain_ids]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    data = model.createData()
    q0 = pin.neutral(model)
    pin.framesForwardKinematics(model, data, q0)
    pin.computeJointJacobians(model, data, q0)
    return model, data, data.oMf[model.getFrameId(root_link, body)]


@contextlib.contextmanager
def _stderr_captured():
    """urdfdom writes its complaints to the process's stderr (fd 2): taken while Pinocchio
    parses, its ``Error:`` lines handed to the caller (a list, filled on exit), never left on
    the user's terminal."""
    said: list[str] = []
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield said
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            said += [line.strip().removeprefix("Error:").strip() for line in
                     sink.read().decode(errors="replace").splitlines()
                     if line.strip().startswith("Error:")]


#: appended to a joint's name that is also a link's, for Pinocchio (whose reduced models look
#: frames up by name alone), taken off again for the chain's joint names
_APART = "#joint"


def joints_apart(text: str) -> str:
    """The URDF with each joint named as a link renamed (its mimics too): legal URDF,
    Unitree's Z1 has ``gripperStator`` twice, that Pinocchio's buildReducedModel refuses."""
    robot = ET.fromstring(text)
    links = {link.get("name") for link in robot.findall("link")}
    shared = {j.get("name") for j in robot.findall("joint")} & links
    if not shared:
        return text
    for joint in robot.findall("joint"):
        if joint.get("name") in shared:
            joint.set("name", joint.get("name") + _APART)
        mimic = joint.find("mimic")
        if mimic is not None and mimic.get("joint") in shared:
            mimic.set("joint", mimic.get("joint") + _APART)
    return ET.tostring(robot, encoding="unicode")


def _joint(model, data, i: int, root, key: str) -> dict:
    """Joint i of the reduced model as the chain's per-joint entries (:class:`Chain`)."""
    import pinocchio as pin
    joint, name = model.joints[i], model.names[i].removesuffix(_APART)
    short = joint.shortname()
    if short not in _REVOLUTE | _CONTINUOUS | _PRISMATIC:
        raise _bad(key, f"<joint name='{name}'>: Pinocchio made it a {short}, which the "
                   f"kernels do not support")
    placement = model.jointPlacements[i] if i > 1 else root.inverse() * model.jointPlacements[i]
    # (a one-joint model's 6 x 1 Jacobian comes back as a vector)
    S = np.reshape(pin.getJointJacobian(model, data, i, pin.ReferenceFrame.LOCAL),
                   (6, -1))[:, joint.idx_v]
    prismatic, about_z = short in _PRISMATIC, short in ("JointModelRZ", "JointModelRUBZ")
    axis = S[:3] if prismatic else S[3:]
    body = model.inertias[i]
    if not body.mass > 0.0:
        raise _bad(key, f"<joint name='{name}'> moves a body without mass: give its child "
                   f"link an <inertial> (mass and inertia)")
    iq, iv = joint.idx_q, joint.idx_v
    bounded = short not in _CONTINUOUS
    return {"joint_names": name, "kinds": 1.0 if prismatic else (2.0 if about_z else 0.0),
            "continuous": not bounded,
            "axis": np.array([0.0, 0.0, 1.0]) if about_z else axis / np.linalg.norm(axis),
            "placement_R": placement.rotation.copy(),
            "placement_p": placement.translation.copy(), "mass": body.mass,
            "com": body.lever.copy(), "inertia": body.inertia.copy(),
            "lower": model.lowerPositionLimit[iq] if bounded else -np.inf,
            "upper": model.upperPositionLimit[iq] if bounded else np.inf,
            "velocity": model.velocityLimit[iv] if model.velocityLimit[iv] > 0 else np.inf,
            "effort": model.effortLimit[iv] if model.effortLimit[iv] > 0 else np.inf,
            "damping": model.damping[iv], "friction": model.friction[iv]}


def _link_frames(model, root) -> tuple:
    """Every body frame: (name, the chain joint it moves with (-1: the root), its rotation
    and origin in that joint's frame)."""
    import pinocchio as pin
    frames = []
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY:
            j = parent_joint(frame)
            place = frame.placement if j > 0 else root.inverse() * frame.placement
            frames.append((frame.name, j - 1, place.rotation.copy(), place.translation.copy()))
    return tuple(frames)


@functools.lru_cache(maxsize=16)
def load_chain(text: str, key: str, root_link: str, tip_link: str) -> Chain:
    """The chain root_link -> tip_link of the URDF ``text`` (``key``: where the text came
    from, for errors). Cached: the same URDF and links parse once per process."""
    import pinocchio as pin
    _check_xml(text, key, root_link, tip_link)
    model, data, root = chain_model(text, key, root_link, tip_link)
    n = model.njoints - 1
    joints = [_joint(model, data, i, root, key) for i in range(1, n + 1)]
    if not joints:
        raise _bad("tip_link", f"no moving joint between <link name='{root_link}'> and "
                   f"<link name='{tip_link}'>")
    tip = model.frames[model.getFrameId(tip_link, pin.FrameType.BODY)]
    if parent_joint(tip) != n:
        raise _bad("tip_link", f"<link name='{tip_link}'> does not move with the chain's last "
                   f"joint")
    column = {name: [j[name] for j in joints] for name in joints[0]}
    return Chain(
        joint_names=tuple(column["joint_names"]), continuous=tuple(column["continuous"]),
        **{name: np.array(column[name]) for name in column
           if name not in ("joint_names", "continuous")},
        tool_R=tip.placement.rotation.copy(), tool_p=tip.placement.translation.copy(),
        root_R=root.rotation.copy(), root_p=root.translation.copy(),
        link_frames=_link_frames(model, root), urdf_text=text)


def pack_chain(chain: Chain, armature: np.ndarray, gravity_world: np.ndarray,
               damping: np.ndarray, coulomb: np.ndarray, friction_slope: float) -> np.ndarray:
    """The packed model ``mp`` of the chain kernels (:data:`~robotctl_ros.kernels.chain.
    CHAIN_MODEL`), gravity turned into the root frame; the joints' friction the inverse
    dynamics adds (b, f_c per joint, v_s)."""
    I = chain.inertia
    columns = {"R": chain.placement_R.reshape(chain.n, 9), "p": chain.placement_p,
               "axis": chain.axis, "kind": chain.kinds, "mass": chain.mass, "com": chain.com,
               "inertia": np.column_stack([I[:, 0, 0], I[:, 0, 1], I[:, 0, 2], I[:, 1, 1],
                                           I[:, 1, 2], I[:, 2, 2]]), "armature": armature,
               "damping": damping, "coulomb": coulomb}
    links = np.vstack([kernels.CHAIN_LINK.pack(**{k: v[j] for k, v in columns.items()})
                       for j in range(chain.n)])
    return kernels.CHAIN_MODEL.pack(chain.n, n=chain.n, gravity=chain.root_R.T @ gravity_world,
                                    tool_R=chain.tool_R.ravel(), tool_p=chain.tool_p,
                                    friction_slope=friction_slope, links=links.ravel())


class UrdfModel(Model):
    """M(q), C(q, q̇) q̇ + g(q), q̈, the tool pose and Jacobian of a URDF chain (its kernels;
    the root frame throughout)."""

    kind = "urdf"
    Params = UrdfModelParams
    param_layout = kernels.CHAIN_MODEL
    inverse_dynamics_kernel = staticmethod(kernels.model_inverse)
    task_kinematics_kernel = staticmethod(kernels.task_kinematics)

    def __init__(self, p: UrdfModelParams):
        self.p = p
        text, key = read_urdf(p.urdf, p.robot_description)
        self.chain = load_chain(text, key, p.root_link, p.tip_link)
        self.n = self.chain.n
        self.joint_names = self.chain.joint_names
        self._per_joint(p.armature, "armature", np.zeros(self.n))
        self.armature = np.array(p.armature, float) if p.armature else np.zeros(self.n)
        self.damping = self._per_joint(p.damping, "damping", self.chain.damping)
        self.coulomb = self._per_joint(p.friction, "friction", self.chain.friction)
        self._packed = pack_chain(self.chain, self.armature, np.array(p.gravity, float),
                                  self.damping, self.coulomb, p.friction_slope)
        #: scratch entries of the kernels (a caller's :meth:`create_data`)
        self.work_size = kernels.work_size(self.n)

    def _per_joint(self, values: tuple[float, ...], key: str, default: np.ndarray
                   ) -> np.ndarray:
        """A per-joint parameter (n values, or none: ``default``)."""
        if values and len(values) != self.n:
            raise ParameterError(key, f"expected {self.n} values (one per joint of the "
                                 f"chain: {', '.join(self.joint_names)}) or none, got "
                                 f"{len(values)}")
        return np.array(values, float) if values else np.asarray(default, float)

    def pack(self) -> np.ndarray:
        """The packed model ``mp`` (:data:`~robotctl_ros.kernels.chain.CHAIN_MODEL`)."""
        return self._packed

    def joint_friction(self, dq: np.ndarray) -> np.ndarray:
        """b q̇ + f_c tanh(q̇/v_s) [N·m, N]: the joints' friction :meth:`inverse_dynamics`
        adds."""
        tau = np.zeros(self.n)
        kernels.joint_friction(self._packed, self._q(dq), tau)
        return tau

    def _q(self, q) -> np.ndarray:
        return np.ascontiguousarray(q, dtype=float)

    # -- dynamics ---------------------------------------------------------------------------
    def mass_matrix(self, q: np.ndarray, data: ModelData | None = None) -> np.ndarray:
        """M(q) + diag(armature), (n, n) [kg·m², kg]; ``data``: the caller's
        (:meth:`create_data`), written, or a fresh one (as every method here)."""
        M = np.empty(self.n * self.n)
        kernels.model_mass(self._packed, self._q(q), self._work(data), M)
        return M.reshape(self.n, self.n)

    def bias(self, q: np.ndarray, dq: np.ndarray, data: ModelData | None = None) -> np.ndarray:
        """C(q, q̇) q̇ + g(q) [N·m, N]."""
        b = np.empty(self.n)
        kernels.model_bias(self._packed, self._q(q), self._q(dq), self._work(data), b)
        return b

    def gravity(self, q: np.ndarray, data: ModelData | None = None) -> np.ndarray:
        """g(q): the torques that hold the arm still [N·m, N]."""
        return self.bias(q, np.zeros(self.n), data)

    def inverse_dynamics(self, q, dq, ddq, data: ModelData | None = None) -> np.ndarray:
        """τ = M(q) q̈ + C(q, q̇) q̇ + g(q) + the joints' friction (:meth:`joint_friction`;
        armature included) [N·m, N]."""
        tau = np.empty(self.n)
        kernels.model_inverse(self._packed, self._q(q), self._q(dq), self._q(ddq),
                              self._work(data), tau)
        return tau

    def forward_dynamics(self, q, dq, tau, data: ModelData | None = None) -> np.ndarray:
        """q̈ = (M + armature)⁻¹ (τ - C q̇ - g) [rad/s², m/s²]."""
        ddq = np.empty(self.n)
        kernels.model_forward(self._packed, self._q(q), self._q(dq), self._q(tau),
                              self._work(data), ddq)
        return ddq

    # -- kinematics -------------------------------------------------------------------------
    def pose(self, q: np.ndarray, data: ModelData | None = None) -> np.ndarray:
        """The tool frame's x = [p, φ_x, φ_y, φ_z] in the root frame (R = Rz Ry Rx)."""
        return self._kinematics(q, data)[0]

    def jacobian(self, q: np.ndarray, data: ModelData | None = None) -> np.ndarray:
        """The tool frame's geometric Jacobian [v; ω] in root axes, (6, n)."""
        return self._kinematics(q, data)[1].reshape(6, self.n)

    def _kinematics(self, q, data: ModelData | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x, J (6 n), the scratch the kernel wrote: every frame, :data:`CHAIN_SCRATCH`)."""
        x, J, w = np.empty(6), np.empty(6 * self.n), self._work(data)
        kernels.model_kinematics(self._packed, self._q(q), w, x, J)
        return x, J, w

    def frame_poses(self, q: np.ndarray, data: ModelData | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
        """(R (n + 1, 3, 3), p (n + 1, 3)): every joint frame and the tool frame, root frame
        (the kernel's per-joint scratch blocks, :data:`~robotctl_ros.kernels.chain.
        CHAIN_SCRATCH`)."""
        w = self._kinematics(q, data)[2]
        view = kernels.CHAIN_SCRATCH.slices(np.empty(kernels.PER_JOINT))
        rows = w[:kernels.PER_JOINT * (self.n + 1)].reshape(self.n + 1, kernels.PER_JOINT)
        return (rows[:, view["R"]].reshape(-1, 3, 3).copy(), rows[:, view["p"]].copy())

    def joint_points(self, q: np.ndarray, data: ModelData | None = None) -> np.ndarray:
        """The root origin, every joint origin and the tool origin (n + 2, 3) [m], root frame."""
        return np.vstack([np.zeros(3), self.frame_poses(q, data)[1]])

    def link_poses(self, q: np.ndarray, data: ModelData | None = None
                   ) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """Every link frame of the URDF (name, R, p), root frame: what the markers draw."""
        R, p = self.frame_poses(q, data)
        out = []
        for name, j, Rl, pl in self.chain.link_frames:
            Rj, pj = (np.eye(3), np.zeros(3)) if j < 0 else (R[j], p[j])
            out.append((name, Rj @ Rl, pj + Rj @ pl))
        return out

    def default_limits(self) -> dict[str, tuple[float, ...]]:
        """The URDF's limits as the controller's ``limits.*`` defaults: effort, velocity and
        position (each only where every joint has one)."""
        c, out = self.chain, {}
        if np.all(np.isfinite(c.effort)):
            out["effort"] = tuple(map(float, c.effort))
        if np.all(np.isfinite(c.velocity)):
            out["velocity"] = tuple(map(float, c.velocity))
        if np.all(np.isfinite(c.lower)) and np.all(np.isfinite(c.upper)):
            out["position_lower"] = tuple(map(float, c.lower))
            out["position_upper"] = tuple(map(float, c.upper))
        return out

