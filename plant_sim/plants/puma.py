"""PUMA 560 driven by permanent-magnet DC motors through gears, touching a stiff wall
(seed 003; docs/models/puma_pmdc.md 1.1-1.6). State x = [q, q̇, I_a] (18), input: voltages.

    (D(q) + J_m r⁻²) q̈ = K_m r⁻¹ I_a - C(q, q̇) q̇ - g(q) - B_m r⁻² q̇ - J_vᵀ(q) F_e
    L İ_a = sat(v) - R I_a - K_b r⁻¹ q̇
    F_e = [f_e, 0, 0],  f_e = k_e (p_x - x_e) while p_x >= x_e, else 0   (a frictionless spring)

F_e is the force the end effector exerts on the wall (+x while penetrating; the robot feels
-F_e), published on ``wrench`` in the base frame. ``joint_states``: q, q̇ and, in ``effort``,
the measured armature currents I_a [A]. ``plant/outputs``: the contact force f_e [N] and the
end-effector pose x = [p, φ] [m, rad]. The equations run as the kernels of
:mod:`robotctl_ros.kernels.puma`; the Pinocchio model (``self.model``) draws the arm and is the
reference the kernels are tested against.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from plant_sim.plants.base import Box, Plant, Skeleton
from robotctl_ros.kernels import puma as kernels
from robotctl_ros.models.pmdc import PmdcDrives, PmdcParams
from robotctl_ros.models.puma560 import JOINTS, Puma560Model, Puma560Params
from robotctl_ros.models.task_space import TASK_COORDINATES
from robotctl_ros.params import REQUIRED, ParameterError, spec


@dataclass(frozen=True)
class WallParams:
    x_e: float = spec(REQUIRED, "wall plane x = x_e (seed 003: 0.55 m)", unit="m")
    k_e: float = spec(REQUIRED, "wall stiffness (seed 003: 5000 N/m)", unit="N/m", low=0.0)


@dataclass(frozen=True)
class PumaPmdcPlantParams:
    joint_names: tuple[str, ...] = spec(REQUIRED, "joint names, in DH order", size=JOINTS,
                                        unique=True)
    model: Puma560Params = spec(Puma560Params, "true kinematic and inertial values")
    motors: PmdcParams = spec(PmdcParams, "true motor, gear and amplifier values")
    wall: WallParams = spec(WallParams, "the environment")
    q0: tuple[float, ...] = spec(REQUIRED, "initial joint angles", unit="rad", size=JOINTS)
    dq0: tuple[float, ...] = spec(REQUIRED, "initial joint rates", unit="rad/s", size=JOINTS)
    I0: tuple[float, ...] = spec(REQUIRED, "initial armature currents", unit="A", size=JOINTS)


class PumaPmdcPlant(Plant):
    kind = "puma560_pmdc"
    Params = PumaPmdcPlantParams
    input_kind = "voltage"
    wrench_frame = "base"
    wrench_sensor = True
    output_labels = ("contact_force", "tip_x", "tip_y", "tip_z", "tip_phi_x", "tip_phi_y",
                     "tip_phi_z")
    #: the ground truth carries the task coordinates x = [p, φ] and ẋ = J_a q̇ after the joints
    #: (what a task-space reference is compared with)
    truth_labels = TASK_COORDINATES
    derivative_kernel = staticmethod(kernels.pmdc_derivative)
    param_layout = kernels.PUMA_PLANT
    sensors_kernel = staticmethod(kernels.pmdc_sensors)
    outputs_kernel = staticmethod(kernels.pmdc_outputs)
    truth_kernel = staticmethod(kernels.pmdc_truth)
    work_size = kernels.PLANT_WORK

    def __init__(self, params: PumaPmdcPlantParams):
        super().__init__(params)
        self.drives = PmdcDrives(params.motors, JOINTS, "plant.motors")
        self.model = Puma560Model(params.model, armature=self.drives.armature)
        p0 = self.model.fk(np.array(params.q0))[0]
        wall = params.wall
        if p0[0] >= wall.x_e:
            raise ParameterError("plant.q0", f"puts the end effector at x = {p0[0]:.4f} m, "
                                 f"inside the wall (x_e = {wall.x_e} m): start in free space")
        d = self.drives
        self._packed = self.param_layout.pack(
            model=self.model.pack(), R=d.R, L=d.L, emf=d.emf_per_rate,
            torque_per_amp=d.torque_per_amp, viscous=d.viscous, armature=d.armature,
            v_max=params.motors.v_max, x_e=wall.x_e, k_e=wall.k_e)

    def contact(self, q: np.ndarray) -> tuple[float, np.ndarray]:
        """(f_e [N], the joint torques J_vᵀ [f_e, 0, 0] it causes [N·m])."""
        tau = np.empty(JOINTS)
        f = kernels.pmdc_contact(self._packed, np.asarray(q, float), self._scratch(None), tau, 0)
        return f, tau

    def initial_state(self) -> np.ndarray:
        p = self.params
        return np.concatenate([p.q0, p.dq0, p.I0]).astype(float)

    def measure(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return x[:JOINTS].copy(), x[JOINTS:2 * JOINTS].copy()

    def measured_effort(self, x: np.ndarray, u_applied: np.ndarray) -> np.ndarray:
        return x[2 * JOINTS:].copy()

    #: a 20 N contact drawn 10 cm long
    force_display_scale = 0.005

    def skeleton(self, q: np.ndarray) -> Skeleton:
        """The six joint origins and the tool point, from the model's frames."""
        return Skeleton(self.model.joint_points(q), tuple(range(JOINTS)))

    def scenery(self) -> tuple[Box, ...]:
        """The wall: the plane x = x_e, drawn 1 m square around the start pose."""
        p0 = self.model.fk(np.array(self.params.q0))[0]
        return (Box((self.params.wall.x_e + 0.005, p0[1], p0[2]), (0.01, 1.0, 1.0)),)
