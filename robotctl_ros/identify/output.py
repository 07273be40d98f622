"""What identification writes: the identified URDF (the same kinematics, each moving body's
<inertial> and each chain joint's <dynamics damping friction> from θ̂), the nominal section a
scenario loads, and the report's tables and figures."""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import yaml

from robotctl_ros.identify.regressor import BODY, DRIVE


def body_inertial(theta_b: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """(m [kg], c [m], I about c [kg·m²]) of a body's ten parameters (Pinocchio's order, the
    inertia at the frame's origin)."""
    m, h = theta_b[0], theta_b[1:4]
    ixx, ixy, iyy, ixz, iyz, izz = theta_b[4:]
    I_o = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    c = h / m if m > 0 else np.zeros(3)
    return m, c, I_o - m * (c @ c * np.eye(3) - np.outer(c, c))


def _fixed_below(robot: ET.Element, link: str) -> list[str]:
    """The links fixed to ``link`` (through fixed joints only): merged into its body."""
    out, todo = [], [link]
    while todo:
        parent = todo.pop()
        for j in robot.findall("joint"):
            if j.get("type") == "fixed" and j.find("parent").get("link") == parent:
                child = j.find("child").get("link")
                out.append(child)
                todo.append(child)
    return out


def identified_urdf(text: str, bodies: tuple[str, ...], joints: tuple[str, ...],
                    theta: np.ndarray) -> str:
    """``text`` with each body's inertial from θ (the links fixed to it lose theirs: the body
    holds them) and each joint's damping and friction."""
    robot = ET.fromstring(text)
    links = {link.get("name"): link for link in robot.findall("link")}
    nb = len(BODY) * len(bodies)
    for b, name in enumerate(bodies):
        m, c, I = body_inertial(theta[len(BODY) * b:len(BODY) * (b + 1)])
        for merged in _fixed_below(robot, name):
            for old in links[merged].findall("inertial"):
                links[merged].remove(old)
        link = links[name]
        for old in link.findall("inertial"):
            link.remove(old)
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz=" ".join(f"{v:.10g}" for v in c), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=f"{m:.10g}")
        ET.SubElement(inertial, "inertia", ixx=f"{I[0, 0]:.10g}", ixy=f"{I[0, 1]:.10g}",
                      ixz=f"{I[0, 2]:.10g}", iyy=f"{I[1, 1]:.10g}", iyz=f"{I[1, 2]:.10g}",
                      izz=f"{I[2, 2]:.10g}")
    drive = theta[nb:].reshape(len(joints), len(DRIVE))
    by_name = {j.get("name"): j for j in robot.findall("joint")}
    for i, name in enumerate(joints):
        joint = by_name[name]
        for old in joint.findall("dynamics"):
            joint.remove(old)
        ET.SubElement(joint, "dynamics", damping=f"{drive[i, 1]:.10g}",
                      friction=f"{drive[i, 2]:.10g}")
    ET.indent(robot)
    return ET.tostring(robot, encoding="unicode") + "\n"


def nominal_section(urdf: Path, root: str, tip: str, theta: np.ndarray, n: int,
                    gravity, slope: float) -> dict:
    """The controller's ``nominal`` section of the identified model (flat, dotted)."""
    drive = theta[-n * len(DRIVE):].reshape(n, len(DRIVE))
    return {"nominal.kind": "urdf", "nominal.urdf": str(urdf.resolve()),
            "nominal.root_link": root, "nominal.tip_link": tip,
            "nominal.armature": [float(v) for v in drive[:, 0]],
            "nominal.gravity": [float(v) for v in gravity],
            "nominal.friction_slope": float(slope)}


def write_nominal(path: Path, section: dict, source: str) -> None:
    """The nominal section as a params file's controller section."""
    nested: dict = {}
    for key, value in section.items():
        node = nested
        parts = key.split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = value
    path.write_text(f"# the controller's nominal model identified by robotctl identify from "
                    f"{source}\n" + yaml.safe_dump({"controller": {"ros__parameters": nested}},
                                                   sort_keys=False))
