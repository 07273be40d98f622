"""Writes the shipped arms' URDFs (robotctl_ros/arms/) from the manufacturers' published
tables (provenance: docs/models/arms.md), and the MuJoCo scene of the Panda at a table from
its URDF (needs MuJoCo). `python scripts/arms.py` rewrites them; `test_urdf_model.py` and
`test_mujoco_plant.py` check the files are what this script writes.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

from robotctl_ros.models.dh_urdf import DhLink, dh_urdf

PI = math.pi
ARMS = Path(__file__).resolve().parent.parent / "robotctl_ros" / "arms"

# UR5e: Universal Robots' "DH parameters for calculations of kinematics and dynamics"
# (standard DH; masses and centres of mass in the DH frames); limits from the UR5e data
# sheet (±360° but the elbow ±180°, 180°/s, 150 N·m size-3 and 28 N·m size-1 joints).
# Inertias: the diagonal tensors quoted with that table (APPROXIMATE, docs/models/arms.md).
_UR5E = [
    # a, d, alpha, mass, com, inertia (xx xy xz yy yz zz), lower, upper, velocity, effort
    (0.0, 0.1625, PI / 2, 3.761, (0.0, -0.02561, 0.00193), (0.0084, 0, 0, 0.0064, 0, 0.0084),
     -2 * PI, 2 * PI, PI, 150.0),
    (-0.425, 0.0, 0.0, 8.058, (0.2125, 0.0, 0.11336), (0.0078, 0, 0, 0.21, 0, 0.21),
     -2 * PI, 2 * PI, PI, 150.0),
    (-0.3922, 0.0, 0.0, 2.846, (0.15, 0.0, 0.0265), (0.0016, 0, 0, 0.0462, 0, 0.0462),
     -PI, PI, PI, 150.0),
    (0.0, 0.1333, PI / 2, 1.37, (0.0, -0.0018, 0.01634), (0.0016, 0, 0, 0.0016, 0, 0.0009),
     -2 * PI, 2 * PI, PI, 28.0),
    (0.0, 0.0997, -PI / 2, 1.3, (0.0, 0.0018, 0.01634), (0.0016, 0, 0, 0.0016, 0, 0.0009),
     -2 * PI, 2 * PI, PI, 28.0),
    (0.0, 0.0996, 0.0, 0.365, (0.0, 0.0, -0.001159), (0.0001, 0, 0, 0.0001, 0, 0.0001),
     -2 * PI, 2 * PI, PI, 28.0),
]

# Franka Emika Panda: Franka's published modified-DH table (Craig: a_{j-1}, d_j, α_{j-1}),
# joint limits (position, velocity, torque) from Franka's robot specification, flange 0.107 m;
# inertial values: the identified set of Gaz, Cognetti, Oliva, Robuffo Giordano, De Luca,
# "Dynamic identification of the Franka Emika Panda robot with retrieval of feasible
# parameters using penalty-based optimization", IEEE RA-L 4(4), 2019, in the DH frames.
_PANDA = [
    (0.0, 0.333, 0.0, 4.970684, (3.875e-03, 2.081e-03, -0.04762),
     (0.70337, -1.39e-04, 6.772e-03, 0.70661, 1.9169e-02, 9.117e-03),
     -2.8973, 2.8973, 2.175, 87.0),
    (0.0, 0.0, -PI / 2, 0.646926, (-3.141e-03, -2.872e-02, 3.495e-03),
     (7.962e-03, -3.925e-03, 1.0254e-02, 2.811e-02, 7.04e-04, 2.5995e-02),
     -1.7628, 1.7628, 2.175, 87.0),
    (0.0, 0.316, PI / 2, 3.228604, (2.7518e-02, 3.9252e-02, -6.6502e-02),
     (3.7242e-02, -4.761e-03, -1.1396e-02, 3.6155e-02, -1.2805e-02, 1.083e-02),
     -2.8973, 2.8973, 2.175, 87.0),
    (0.0825, 0.0, PI / 2, 3.587895, (-5.317e-02, 1.04419e-01, 2.7454e-02),
     (2.5853e-02, 7.796e-03, -1.332e-03, 1.9552e-02, 8.641e-03, 2.8323e-02),
     -3.0718, -0.0698, 2.175, 87.0),
    (-0.0825, 0.384, -PI / 2, 1.225946, (-1.1953e-02, 4.1065e-02, -3.8437e-02),
     (3.5549e-02, -2.117e-03, -4.037e-03, 2.9474e-02, 2.29e-04, 8.627e-03),
     -2.8973, 2.8973, 2.61, 12.0),
    (0.0, 0.0, PI / 2, 1.666555, (6.0149e-02, -1.4117e-02, -1.0517e-02),
     (1.964e-03, 1.09e-04, -1.158e-03, 4.354e-03, 3.41e-04, 5.433e-03),
     -0.0175, 3.7525, 2.61, 12.0),
    (0.088, 0.0, PI / 2, 7.35522e-01, (1.0517e-02, -4.252e-03, 6.1597e-02),
     (1.2516e-02, -4.28e-04, -1.196e-03, 1.0027e-02, -7.41e-04, 4.815e-03),
     -2.8973, 2.8973, 2.61, 12.0),
]


def _links(rows) -> list[DhLink]:
    return [DhLink(a, d, al, m, com, inertia, lo, hi, v, e)
            for a, d, al, m, com, inertia, lo, hi, v, e in rows]


def urdfs() -> dict[str, str]:
    """file name -> URDF text of every shipped arm."""
    return {
        "ur5e.urdf": dh_urdf("ur5e", _links(_UR5E), "standard", comment=(
            "UR5e from Universal Robots' published DH table, masses and centres of mass; "
            "written by scripts/arms.py (docs/models/arms.md)"),
            joint_names=("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                         "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"),
            link_names=("shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link",
                        "wrist_2_link", "wrist_3_link")),
        "panda.urdf": dh_urdf("panda", _links(_PANDA), "modified", tool_d=0.107, comment=(
            "Franka Emika Panda from Franka's published DH table and limits, inertial values "
            "of Gaz et al. 2019; written by scripts/arms.py (docs/models/arms.md)"),
            joint_names=tuple(f"panda_joint{j}" for j in range(1, 8)),
            link_names=tuple(f"panda_link{j}" for j in range(1, 8))),
    }


def main() -> int:
    ARMS.mkdir(exist_ok=True)
    for name, text in urdfs().items():
        (ARMS / name).write_text(text)
        print(f"wrote {ARMS / name}")
    (ARMS / "panda_table.xml").write_text(panda_table_scene())
    print(f"wrote {ARMS / 'panda_table.xml'}")
    return 0


def panda_table_scene() -> str:
    """The MuJoCo scene of config/panda_mujoco_table.yaml: the Panda URDF's arm (its motors,
    a 0.1 kg·m² armature per joint), a probe at tool0 (a massless 2 cm sphere on its own body,
    so that the force sensor at its site reads the contact alone) and a table whose top
    is at z = 0.53 m, compliant (MuJoCo's solref time constant 10 ms) and with friction 0.8.
    Needs MuJoCo (pip install .[mujoco])."""
    import mujoco
    spec = mujoco.MjSpec.from_file(str(ARMS / "panda.urdf"))
    spec.compiler.fusestatic = False
    spec.modelname = "panda_table"
    for joint in spec.joints:
        joint.armature = 0.1
        spec.add_actuator(name=f"{joint.name}_motor", target=joint.name,
                          trntype=mujoco.mjtTrn.mjTRN_JOINT)
    tool = spec.body("tool0")
    probe = tool.add_body(name="probe")
    probe.add_site(name="tool", pos=[0.0, 0.0, 0.0])
    probe.add_geom(name="probe", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.02, 0, 0],
                   mass=0.0, friction=[0.8, 0.005, 0.0001])
    spec.add_sensor(name="tool_force", type=mujoco.mjtSensor.mjSENS_FORCE,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname="tool")
    spec.worldbody.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX,
                            size=[0.4, 0.4, 0.02], pos=[0.35, 0.0, 0.51],
                            friction=[0.8, 0.005, 0.0001], solref=[0.01, 1.0])
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.timestep = 0.001
    return spec.to_xml()


if __name__ == "__main__":
    sys.exit(main())
