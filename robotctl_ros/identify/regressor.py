"""The joint torque regressor of a URDF chain, τ = Y(q, q̇, q̈) θ: per moving body its ten
inertial parameters in its joint's frame (Pinocchio's ``computeJointTorqueRegressor``, the order
of ``Inertia.toDynamicParameters``: m, m·c (3), the inertia at the frame's origin xx, xy, yy,
xz, yz, zz), then per joint the drive's: armature I_a (q̈), viscous friction f_v (q̇), Coulomb
friction f_c (sgn q̇, the plant's sign) and an offset f_o. The regressor (the parsed chain)
never changes; the work of a sample goes into a :meth:`ChainRegressor.create_data`."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robotctl_ros.models.urdf import UrdfModel, chain_model, parent_joint

#: a body's parameters, Pinocchio's order (at the joint frame's origin)
BODY = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
#: a joint's drive parameters
DRIVE = ("Ia", "fv", "fc", "fo")


@dataclass(frozen=True)
class ChainRegressor:
    """Y of the chain of ``model`` (a :class:`~robotctl_ros.models.urdf.UrdfModel`)."""

    pin_model: object          # Pinocchio's model of the chain (gravity set)
    joint_names: tuple[str, ...]
    body_names: tuple[str, ...]  # each joint's child link (the body it moves)
    continuous: np.ndarray       # (n,) bool: Pinocchio's (cos, sin) joints
    names: tuple[str, ...]       # the parameters, "<link>.<BODY>" then "<joint>.<DRIVE>"

    @classmethod
    def of(cls, model: UrdfModel) -> ChainRegressor:
        import pinocchio as pin
        p = model.p
        text = model.chain.urdf_text
        pm, _, _ = chain_model(text, "urdf", p.root_link, p.tip_link)
        pm.gravity = pin.Motion(np.array(p.gravity, float), np.zeros(3))
        n = model.n
        bodies = tuple(pm.frames[next(f for f in range(len(pm.frames))
                                      if pm.frames[f].type == pin.FrameType.BODY
                                      and parent_joint(pm.frames[f]) == j)].name
                       for j in range(1, n + 1))
        names = tuple(f"{b}.{s}" for b in bodies for s in BODY) + tuple(
            f"{j}.{s}" for j in model.joint_names for s in DRIVE)
        return cls(pm, model.joint_names, bodies, np.array(model.chain.continuous), names)

    @property
    def n(self) -> int:
        return len(self.joint_names)

    def create_data(self):
        return self.pin_model.createData()

    def rows(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, data=None) -> np.ndarray:
        """Y of N samples (q, q̇, q̈ each (N, n)): (N, n, p)."""
        import pinocchio as pin
        data = data or self.create_data()
        N, n = q.shape
        out = np.zeros((N, n, 14 * n))
        qp = self._pin_q(q)
        for k in range(N):
            out[k, :, :10 * n] = pin.computeJointTorqueRegressor(self.pin_model, data, qp[k],
                                                                 dq[k], ddq[k])
        drive = out[:, :, 10 * n:].reshape(N, n, n, 4)
        for i in range(n):
            drive[:, i, i] = np.column_stack([ddq[:, i], dq[:, i], np.sign(dq[:, i]),
                                              np.ones(N)])
        return out

    def _pin_q(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio's configurations: [cos, sin] for a continuous joint."""
        if not self.continuous.any():
            return q
        cols = []
        for i in range(self.n):
            cols += [np.cos(q[:, i]), np.sin(q[:, i])] if self.continuous[i] else [q[:, i]]
        return np.column_stack(cols)

    def parameters(self, model: UrdfModel) -> np.ndarray:
        """θ of ``model`` (its URDF's bodies, its armature, damping and friction; no offset)."""
        pm = chain_model(model.chain.urdf_text, "urdf", model.p.root_link, model.p.tip_link)[0]
        bodies = np.concatenate([pm.inertias[j].toDynamicParameters()
                                 for j in range(1, self.n + 1)])
        drive = np.column_stack([model.armature, model.damping, model.coulomb,
                                 np.zeros(self.n)])
        return np.concatenate([bodies, drive.ravel()])
