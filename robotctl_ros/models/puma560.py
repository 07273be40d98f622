"""PUMA 560 kinematics and link dynamics (seed 003; docs/models/puma_pmdc.md 1.1-1.3), on
Pinocchio (RNEA / CRBA / ABA in compiled code, built here from the standard DH table).

Standard DH (Corke/Paul): T_j = Rz(q_j) Tz(d_j) Tx(a_j) Rx(α_j); base frame at the shoulder,
no tool or base transform, end effector = DH frame 6, gravity along -z0. Each link's centre of
mass and principal inertia are given in its DH frame j (Corke & Armstrong-Hélouvry 1994, as in
Corke's Robotics Toolbox Puma560, values in the scenario YAML).

Task coordinates x = [p, φ] with R = Rz(φ_z) Ry(φ_y) Rx(φ_x) (seed eq. 48), and the analytical
Jacobian J_a = blkdiag(I3, T(φ)⁻¹) J_geo, ω = T(φ) φ̇ (seed eq. 8, 15).
Units: m, rad, kg, kg·m², N·m.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from robotctl_ros.kernels.puma import FRAMES, PUMA_MODEL, task_kinematics
from robotctl_ros.models.base import Model
from robotctl_ros.models.task_space import euler_rate_matrix_inverse, rpy_zyx
from robotctl_ros.params import REQUIRED, spec

JOINTS = 6
#: Pinocchio 3 carries the armature in CRBA and ABA; 2.x (the last release for numpy 1.x)
#: ignores it there, so the model adds it itself
_ARMATURE_IN_DYNAMICS = int(pin.__version__.split(".")[0]) >= 3
#: names of the task coordinates x = [p, φ] (ground truth, task-space references)
@dataclass(frozen=True)
class Puma560Params:
    a: tuple[float, ...] = spec(REQUIRED, "DH link lengths a_j", unit="m", size=JOINTS)
    d: tuple[float, ...] = spec(REQUIRED, "DH offsets d_j (d1 = 0: base at the shoulder)",
                                unit="m", size=JOINTS)
    alpha: tuple[float, ...] = spec(REQUIRED, "DH twists α_j", unit="rad", size=JOINTS)
    m: tuple[float, ...] = spec(REQUIRED, "link masses", unit="kg", low=0.0, size=JOINTS)
    r_c: tuple[float, ...] = spec(REQUIRED, "centres of mass in DH frame j, 3 per link "
                                  "(x1, y1, z1, x2, ..)", unit="m", size=3 * JOINTS)
    inertia: tuple[float, ...] = spec(REQUIRED, "principal inertias about the centre of mass in "
                                      "DH frame j axes, 3 per link (Ixx1, Iyy1, Izz1, ..)",
                                      unit="kg·m^2", low=0.0, size=3 * JOINTS)
    g: float = spec(REQUIRED, "gravity along -z0", unit="m/s^2", low=0.0)


def _dh(d: float, a: float, alpha: float) -> pin.SE3:
    """The fixed part Tz(d) Tx(a) Rx(α) of a DH transform."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    return pin.SE3(np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]]),
                   np.array([a, 0.0, d]))


class Puma560Model(Model):
    """PUMA 560 on Pinocchio. Joint j of the Pinocchio model rotates about z of DH frame j-1;
    its body frame is DH frame j-1 rotated by q_j, so DH frame j (where the inertial data live)
    is that frame times the fixed Tz(d_j) Tx(a_j) Rx(α_j)."""

    kind = "puma560"
    param_layout = PUMA_MODEL
    task_kinematics_kernel = staticmethod(task_kinematics)
    work_size = FRAMES

    Params = Puma560Params

    def __init__(self, p: Puma560Params, armature: np.ndarray | None = None):
        """``armature``: rotor inertias reflected to the joints, added to D(q)'s diagonal
        (J_m r⁻² of the motors, docs/models/puma_pmdc.md 1.5) [kg·m²]; none for a link-only
        model."""
        self.p = p
        self.n = JOINTS
        model = pin.Model()
        model.gravity = pin.Motion(np.array([0.0, 0.0, -p.g]), np.zeros(3))
        parent, placement = 0, pin.SE3.Identity()
        for j in range(JOINTS):
            joint = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{j + 1}")
            fixed = _dh(p.d[j], p.a[j], p.alpha[j])
            com = np.array(p.r_c[3 * j:3 * j + 3])
            I = np.diag(p.inertia[3 * j:3 * j + 3])
            model.appendBodyToJoint(joint, fixed.act(pin.Inertia(p.m[j], com, I)),
                                    pin.SE3.Identity())
            parent, placement = joint, fixed
        self.tool = model.addFrame(pin.Frame("tool", parent, 0, placement, pin.FrameType.OP_FRAME))
        self._armature = np.zeros(JOINTS)
        if armature is not None:
            model.armature = np.asarray(armature, dtype=float)
            self._armature = np.asarray(armature, dtype=float)
        self.model = model
        self.data = model.createData()

    def pack(self) -> np.ndarray:
        """The packed model ``mp``: :data:`~robotctl_ros.kernels.puma.PUMA_MODEL` (link values)."""
        p = self.p
        return PUMA_MODEL.pack(a=p.a, d=p.d, cos_alpha=[math.cos(a) for a in p.alpha],
                               sin_alpha=[math.sin(a) for a in p.alpha], m=p.m, r_c=p.r_c,
                               inertia=p.inertia, g=p.g)

    # -- kinematics -------------------------------------------------------------------------
    def fk(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """End-effector position [m] and rotation matrix in the base frame."""
        pin.framesForwardKinematics(self.model, self.data, q)
        M = self.data.oMf[self.tool]
        return M.translation.copy(), M.rotation.copy()

    def joint_points(self, q: np.ndarray) -> np.ndarray:
        """Origins of the six joints and the tool frame (7, 3) [m], base frame."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return np.array([self.data.oMi[j].translation for j in range(1, JOINTS + 1)]
                        + [self.data.oMf[self.tool].translation])

    def pose(self, q: np.ndarray) -> np.ndarray:
        """x = [p, φ_x, φ_y, φ_z]."""
        p, R = self.fk(q)
        return np.concatenate([p, rpy_zyx(R)])

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Geometric Jacobian [v; ω] of the end effector in base-frame axes, (6, 6)."""
        return pin.computeFrameJacobian(self.model, self.data, q, self.tool,
                                        pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).copy()

    def analytical_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(x, J_a) with ẋ = J_a q̇ (J_a = blkdiag(I3, T(φ)⁻¹) J_geo), one kinematics pass."""
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)       # also the joint placements
        pin.updateFramePlacement(model, data, self.tool)
        M = data.oMf[self.tool]
        x = np.concatenate([M.translation, rpy_zyx(M.rotation)])
        J = pin.getFrameJacobian(model, data, self.tool, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        J[3:] = euler_rate_matrix_inverse(x[3:]) @ J[3:]
        return x, J

    # -- dynamics ---------------------------------------------------------------------------
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """D(q), symmetric (CRBA fills the upper triangle)."""
        M = pin.crba(self.model, self.data, q)
        M = np.triu(M) + np.triu(M, 1).T
        return M if _ARMATURE_IN_DYNAMICS else M + np.diag(self._armature)

    def coriolis_matrix(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """C(q, q̇) of Pinocchio (Ḋ - 2C skew symmetric)."""
        return pin.computeCoriolisMatrix(self.model, self.data, q, dq).copy()

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """g(q): the torque that holds the arm [N·m]."""
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def bias(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """C(q, q̇) q̇ + g(q) [N·m] (RNEA at zero acceleration)."""
        return pin.nonLinearEffects(self.model, self.data, q, dq).copy()

    def forward_dynamics(self, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """q̈ = (D + armature)⁻¹ (τ - C q̇ - g) by the articulated-body algorithm (Pinocchio
        2.x: by CRBA and a Cholesky solve, with the armature added)."""
        if _ARMATURE_IN_DYNAMICS:
            return pin.aba(self.model, self.data, q, dq, tau).copy()
        L = np.linalg.cholesky(self.mass_matrix(q))
        rhs = tau - self.bias(q, dq)
        return np.linalg.solve(L.T, np.linalg.solve(L, rhs))

    def potential_energy(self, q: np.ndarray) -> float:
        return float(pin.computePotentialEnergy(self.model, self.data, q))

    def kinetic_energy(self, q: np.ndarray, dq: np.ndarray) -> float:
        return float(pin.computeKineticEnergy(self.model, self.data, q, dq))

