"""Any serial arm from its URDF as a plant (kind ``urdf``): the chain root_link -> tip_link with
the URDF's inertias, joint damping and friction, its position limits as stiff end stops, its
effort limits as the actuators' saturation (the plant node's ``limits.effort`` default,
counted), and an optional contact plane at the tool frame (equations in
:mod:`robotctl_ros.kernels.urdf_arm`). State x = [q, q̇]; input: joint efforts [N·m, N].

``joint_states`` carries q, q̇ and the applied efforts; with a plane, ``wrench`` carries what the
tool exerts on it and ``plant/outputs`` its magnitude. The ground truth adds the tool's task
coordinates x = [p, φ] (root frame) for task-space references.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from plant_sim.plants.base import Box, Plant, Skeleton
from robotctl_ros.kernels import chain
from robotctl_ros.kernels import urdf_arm as kernels
from robotctl_ros.models.task_space import TASK_COORDINATES
from robotctl_ros.models.urdf import UrdfModel, UrdfModelParams
from robotctl_ros.params import ParameterError, spec


@dataclass(frozen=True)
class EndStopParams:
    """The end stops at the URDF's position limits: a spring-damper that only pushes back."""

    stiffness: float = spec(1.0e4, "end-stop stiffness k_s", unit="N·m/rad (N/m prismatic)",
                            low=0.0)
    damping: float = spec(5.0, "end-stop damping c_s", unit="N·m·s/rad (N·s/m)", low=0.0)


@dataclass(frozen=True)
class ContactPlaneParams:
    """A rigid surface the tool frame's origin presses into (a table, a wall)."""

    normal: tuple[float, ...] = spec((), "the plane's normal n, into free space, root frame "
                                     "(normalised); empty: no plane", size=None)
    point: tuple[float, ...] = spec((0.0, 0.0, 0.0), "a point p_0 of the plane, root frame",
                                    unit="m", size=3)
    stiffness: float = spec(1.0e4, "surface stiffness k_e", unit="N/m", low=0.0)
    damping: float = spec(0.0, "surface damping c_e (only while pressing)", unit="N·s/m",
                          low=0.0)


@dataclass(frozen=True)
class UrdfPlantParams:
    model: UrdfModelParams = spec(UrdfModelParams, "the true arm: its URDF and chain")
    joint_names: tuple[str, ...] = spec((), "the chain's joints in state order (the URDF's "
                                        "names, root to tip); empty: all of them",
                                        unique=True)
    q0: tuple[float, ...] = spec((), "initial joint positions; empty: zeros",
                                 unit="rad or m")
    dq0: tuple[float, ...] = spec((), "initial joint velocities; empty: zeros",
                                  unit="rad/s or m/s")
    end_stop: EndStopParams = spec(EndStopParams, "the end stops at the URDF's position "
                                   "limits")
    contact: ContactPlaneParams = spec(ContactPlaneParams, "a contact plane at the tool")


class UrdfPlant(Plant):
    """A URDF arm: its chain's dynamics, damping, friction, end stops and a contact plane."""

    kind = "urdf"
    Params = UrdfPlantParams
    derivative_kernel = staticmethod(kernels.urdf_derivative)
    sensors_kernel = staticmethod(kernels.urdf_sensors)
    outputs_kernel = staticmethod(kernels.urdf_outputs)
    truth_kernel = staticmethod(kernels.urdf_truth)
    param_layout = kernels.URDF_PLANT
    truth_labels = TASK_COORDINATES
    wrench_frame = "base"

    def __init__(self, params: UrdfPlantParams):
        try:
            self.model = UrdfModel(params.model)
        except ParameterError as err:        # (its keys are the model section's)
            raise err.under("plant.model.") from None
        c = self.model.chain
        names = tuple(params.joint_names) or c.joint_names
        unknown = [j for j in names if j not in c.joint_names]
        if unknown:
            raise ParameterError("plant.joint_names", f"{unknown[0]} is not a joint of the "
                                 f"chain {params.model.root_link} -> {params.model.tip_link} "
                                 f"(its joints: {', '.join(c.joint_names)})")
        if names != c.joint_names:
            raise ParameterError("plant.joint_names", f"give the chain's joints in its order "
                                 f"{list(c.joint_names)} (the state's), got {list(names)}")
        super().__init__(replace(params, joint_names=names))
        for key in ("q0", "dq0"):
            got = getattr(params, key)
            if got and len(got) != self.n:
                raise ParameterError(f"plant.{key}", f"expected {self.n} values (one per "
                                     f"joint) or none, got {len(got)}")
        plane = params.contact
        self.has_plane = bool(plane.normal)
        normal = np.zeros(3)
        if self.has_plane:
            normal = np.array(plane.normal, float)
            norm = np.linalg.norm(normal) if normal.size == 3 else 0.0
            if not norm > 0.0:
                raise ParameterError("plant.contact.normal", f"needs 3 values, not all 0, got "
                                     f"{list(plane.normal)}")
            normal = normal / norm
        self.normal = normal
        self.wrench_sensor = self.has_plane
        self.output_labels = ("contact_force",) if self.has_plane else ()
        lower = np.where(np.isfinite(c.lower), c.lower, -1e300)
        upper = np.where(np.isfinite(c.upper), c.upper, 1e300)
        self.work_size = chain.work_size(self.n)
        self.robot_description = c.urdf_text
        self._packed = self.param_layout.pack(
            self.n, n=self.n, k_stop=params.end_stop.stiffness, c_stop=params.end_stop.damping,
            contact=float(self.has_plane), plane_point=plane.point, plane_normal=normal,
            k_e=plane.stiffness, c_e=plane.damping, damping=c.damping, friction=c.friction,
            lower=lower, upper=upper, model=self.model.pack())
        if self.has_plane:
            p0 = self.model.pose(self.initial_state()[:self.n])[:3]
            if (np.array(plane.point) - p0) @ normal > 0.0:
                raise ParameterError("plant.q0", f"puts the tool at {np.round(p0, 4).tolist()}"
                                     f" m, behind the contact plane: start in free space")

    def initial_state(self) -> np.ndarray:
        p = self.params
        return np.concatenate([p.q0 or np.zeros(self.n), p.dq0 or np.zeros(self.n)]
                              ).astype(float)

    def measure(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return x[:self.n].copy(), x[self.n:].copy()

    def effort_limit(self) -> np.ndarray:
        """The URDF's <limit effort> per joint (inf where it gives none)."""
        return self.model.chain.effort.copy()

    def check_step(self, step_s: float, key: str) -> None:
        """The end stops (and a plane) must be integrable at this step: ω h ≤ 1.5 with ω the
        stop's √(k_s / M_ii) at q(0), and c_s h / M_ii ≤ 1.5 (RK4 is stable to ≈ 2.8)."""
        M = np.diag(self.model.mass_matrix(self.initial_state()[:self.n]))
        stop = self.params.end_stop
        worst = float(np.max(np.maximum(np.sqrt(stop.stiffness / M), stop.damping / M)))
        if worst * step_s > 1.5:
            raise ParameterError(key, f"the integration step {step_s:g} s is too coarse for "
                                 f"the end stops (k_s = {stop.stiffness:g}, c_s = "
                                 f"{stop.damping:g} against M_ii down to {M.min():.3g}): raise "
                                 f"substeps or soften plant.end_stop")

    #: a 20 N contact drawn 10 cm long
    force_display_scale = 0.005

    def skeleton(self, q: np.ndarray) -> Skeleton:
        """The root, the joint origins and the tool origin, root frame."""
        points = self.model.joint_points(q)
        return Skeleton(points, tuple(range(1, self.n + 1)))

    def link_frames(self, q: np.ndarray) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """Every URDF link's frame at q, root frame."""
        return self.model.link_poses(q)

    def scenery(self) -> tuple[Box, ...]:
        """The contact plane: a thin 1 m square slab behind it, around the start pose."""
        if not self.has_plane:
            return ()
        point = np.array(self.params.contact.point, float)
        centre = point - 0.005 * self.normal
        size = np.where(np.abs(self.normal) > 0.9, 0.01, 1.0)
        return (Box(tuple(centre), tuple(size)),)
