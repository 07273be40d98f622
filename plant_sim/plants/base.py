"""What every simulated plant provides to the simulator and the plant node."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple, Protocol, runtime_checkable

import numpy as np

from plant_sim.integrators import rk4_zoh
from robotctl_ros.kernels import as_f64, integrate
from robotctl_ros.kernels.bind import bind
from robotctl_ros.kernels.integrate import work_array
from robotctl_ros.kernels.layout import ParamLayout
from robotctl_ros.params import ParameterError
from robotctl_ros.registry import Registry


class Skeleton(NamedTuple):
    """The arm drawn as one polyline from its base to its end effector, frame ``base`` [m]
    (a flexible link sampled along its deflected shape); ``joints`` index its joint points."""

    points: np.ndarray          # (k, 3)
    joints: tuple[int, ...]


class Box(NamedTuple):
    """A fixed obstacle to draw (the PUMA's wall), frame ``base``: centre and size [m]."""

    center: tuple[float, float, float]
    size: tuple[float, float, float]


#: each plant class's compiled RK4 ``advance`` (code, not data: loaded once)
_ADVANCE: dict[type, object] = {}


@dataclass
class PlantWork:
    """One run's scratch of a plant's kernels (:meth:`Plant.make_work`): the plant object is
    its parameters and never changes once built; what its kernels write each call lives here,
    owned by whoever integrates it (the simulator), as Pinocchio's ``Data`` beside its
    ``Model``."""

    #: the kernels' scratch ``w`` (``work_size`` entries)
    scratch: np.ndarray
    #: the RK4 stages of :meth:`Plant.integrate`
    #: (:func:`~robotctl_ros.kernels.integrate.work_array`)
    stages: np.ndarray


@runtime_checkable
class PlantEngine(Protocol):
    """What the simulator, the plant node and the markers call on a plant: the contract a
    plant engine fulfils. :class:`Plant` fulfils it for an ODE ẋ = f(t, x, u) (RK4 on its
    kernels or its :meth:`Plant.derivative`); an engine that integrates itself (MuJoCo,
    :class:`plant_sim.plants.mujoco.MujocoPlant`) overrides what it differs in: its state,
    its own data per run (:meth:`make_work`, a :class:`PlantWork`), :meth:`integrate` and
    the sensors it reads."""

    kind: str
    params: Any
    joint_names: tuple[str, ...]
    n: int
    actuated: tuple[bool, ...]
    input_kind: str
    output_labels: tuple[str, ...]
    truth_labels: tuple[str, ...]
    velocity_sensors: bool
    wrench_sensor: bool

    def initial_state(self) -> np.ndarray: ...
    def make_work(self, nx: int | None = None) -> PlantWork: ...
    def integrate(self, t: float, x: np.ndarray, u: np.ndarray, period_s: float,
                  substeps: int, work: PlantWork | None = None) -> np.ndarray: ...
    def measure(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]: ...
    def measured_effort(self, x: np.ndarray, u_applied: np.ndarray) -> np.ndarray: ...
    def effort_limit(self) -> np.ndarray: ...
    def check_step(self, step_s: float, key: str) -> None: ...
    def outputs(self, t: float, x: np.ndarray, work: PlantWork | None = None
                ) -> np.ndarray: ...
    def ground_truth(self, x: np.ndarray, work: PlantWork | None = None
                     ) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]: ...
    def wrench(self, t: float, x: np.ndarray, work: PlantWork | None = None
               ) -> np.ndarray: ...
    def skeleton(self, q: np.ndarray) -> Skeleton: ...
    def scenery(self) -> tuple[Box, ...]: ...
    def link_frames(self, q: np.ndarray) -> list[tuple[str, np.ndarray, np.ndarray]]: ...


class Plant:
    """A continuous-time plant ẋ = f(t, x, u) with what its sensors measure.

    A plant is one file, declared under its ``kind`` in the entry-point group
    ``robotctl_ros.plants``; the simulator integrates it (RK4, u held over the period).

    Parameters
    ----------
    params : Params
        The plant's validated parameters (``plant.*`` of the plant node); ``joint_names``
        among them.

    Attributes
    ----------
    Params : type
        The parameter schema.
    input_kind : {"effort", "voltage"}
        What it takes [N·m or N, V]: one entry per joint, joint order.
    joint_names : tuple of str
        Its coordinates (n), the names ``joint_states`` carries.
    actuated : tuple of bool
        False on a coordinate no actuator drives (a flexible mode): its command must be 0.
    output_labels, truth_labels : tuple of str
        Extra outputs on ``plant/outputs`` (tip deflection, contact force, ...) and extra
        ground-truth coordinates (a task pose).
    velocity_sensors, wrench_sensor : bool
        Whether ``joint_states`` carries rates, and the plant measures an external wrench.
    derivative_kernel, sensors_kernel, param_layout, work_size
        The compiled f(t, x, u, p, w, out) and sensors, the layout of their packed ``p``
        (:meth:`pack`) and the scratch's size, where it has kernels.

    Methods
    -------
    initial_state()
        x_0.
    measure(x)
        What the sensors give: (q, q̇ or None).
    derivative(t, x, u)
        ẋ without a kernel.
    outputs(t, x, work=None)
        The ``output_labels``' values; like :meth:`ground_truth` and :meth:`wrench`, it takes
        the run's scratch ``work`` (:meth:`make_work`, owned by the simulator) for its
        kernels: an override accepts it, and may ignore it.

    Examples
    --------
    The worked example's pendulum (docs/extending.md)::

        class Pendulum(Plant):
            Params = PendulumParams

            def initial_state(self):
                return np.array([self.params.q0, 0.0])

            def derivative(self, t, x, u):
                ...

            def measure(self, x):
                return x[:1], x[1:]
    """

    Params: ClassVar[type]
    kind: ClassVar[str]
    input_kind: ClassVar[str] = "effort"
    wrench_frame: ClassVar[str] = "tool0"  # frame of the wrench topic's force
    #: whether the plant measures an external force (a law that reads the wrench needs one;
    #: without, the wrench topic carries zeros)
    wrench_sensor: ClassVar[bool] = False

    def __init__(self, params):
        self.params = params
        self.joint_names: tuple[str, ...] = tuple(params.joint_names)
        self.n = len(self.joint_names)
        self.actuated: tuple[bool, ...] = (True,) * self.n

    output_labels: tuple[str, ...] = ()

    #: the compiled derivative kernel ẋ = f(t, x, u, p, out), or None
    derivative_kernel: ClassVar = None
    #: compiled ``sensors(t, x, u_applied, p, w, q, dq, effort, wrench)``: what joint_states
    #: and the wrench carry before sensor faults, where the ground truth is (x[:n], x[n:]);
    #: ``outputs(t, x, p, w, out)`` of ``output_labels``; ``truth(x, p, w, pos, vel)`` of
    #: ``truth_labels``, ground-truth coordinates besides the joints (a task pose and its
    #: rates); None: the compiled loop cannot run it
    sensors_kernel: ClassVar = None
    outputs_kernel: ClassVar = None
    truth_kernel: ClassVar = None
    truth_labels: ClassVar[tuple[str, ...]] = ()
    #: entries of the scratch array ``w`` the plant's kernels write their intermediates to
    work_size: ClassVar[int] = 0
    #: the fields of the kernels' packed parameters (:meth:`pack`), declared beside the kernels
    param_layout: ClassVar[ParamLayout | None] = None
    #: whether joint_states carries velocities
    velocity_sensors: bool = True

    def initial_state(self) -> np.ndarray:
        raise NotImplementedError

    def pack(self) -> np.ndarray:
        """The packed parameters ``p`` of ``derivative_kernel`` (laid out by ``param_layout``;
        packed once, in ``__init__``)."""
        return self._packed

    def make_work(self, nx: int | None = None) -> PlantWork:
        """The kernels' scratch for one run of a state of ``nx`` entries (default: the initial
        state's)."""
        nx = self.initial_state().size if nx is None else nx
        return PlantWork(np.zeros(self.work_size), work_array(nx))

    def _scratch(self, work: PlantWork | None) -> np.ndarray:
        """The run's scratch, or a fresh one for a call outside a run."""
        return work.scratch if work is not None else np.zeros(self.work_size)

    def derivative(self, t: float, x: np.ndarray, u: np.ndarray,
                   work: PlantWork | None = None) -> np.ndarray:
        """ẋ = f(t, x, u) (the kernel's, where the plant has one)."""
        out = np.empty(len(x))
        self.derivative_kernel(float(t), np.asarray(x, float), np.asarray(u, float),
                               self.pack(), self._scratch(work), out)
        return out

    def integrate(self, t: float, x: np.ndarray, u: np.ndarray, period_s: float,
                  substeps: int, work: PlantWork | None = None) -> np.ndarray:
        """x(t + period_s) from x(t) with u held: ``substeps`` classical RK4 steps (the
        compiled ``advance`` of the plant's derivative kernel, else :func:`rk4_zoh` on
        :meth:`derivative`), its stages in ``work`` (the run's :meth:`make_work`; a fresh one
        if not given). The first call loads (or compiles) the kernels: call it once before a
        deadline loop starts."""
        if self.derivative_kernel is None:
            return rk4_zoh(self.derivative, t, x, u, period_s, substeps)
        advance = _ADVANCE.get(type(self))
        if advance is None:       # (the compiled code, loaded once per plant class)
            advance = _ADVANCE[type(self)] = bind(
                [integrate.advance], {"derivative": type(self).derivative_kernel}).advance
        work = work if work is not None else self.make_work(len(x))
        out = np.empty(len(x))
        advance(float(t), np.asarray(x, float), np.asarray(u, float), self.pack(),
                float(period_s), int(substeps), work.stages, work.scratch, out)
        return out

    def measure(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """What the joint sensors give: positions and velocities, each (n,); velocities None
        where the plant has no velocity sensors (then ``joint_states`` carries no velocity)."""
        raise NotImplementedError

    def measured_effort(self, x: np.ndarray, u_applied: np.ndarray) -> np.ndarray:
        """The ``effort`` of ``joint_states``: by default the command applied over the period
        that ended now (torques); a motor-driven plant reports its armature currents [A]."""
        return u_applied

    def effort_limit(self) -> np.ndarray:
        """|u_i| the plant's own actuators pass (inf: no limit of their own), (n,): the default
        of the plant node's ``limits.effort`` (a URDF's effort limits)."""
        return np.full(self.n, np.inf)

    def check_step(self, step_s: float, key: str) -> None:
        """Refuse an integration step too coarse for the plant (ParameterError naming key)."""

    def outputs(self, t: float, x: np.ndarray, work: PlantWork | None = None) -> np.ndarray:
        """Values of ``output_labels`` at state x, (len(output_labels),): the outputs kernel's,
        where the plant has one; ``work``: the run's scratch (:meth:`make_work`), as for
        :meth:`ground_truth` and :meth:`wrench`."""
        out = np.zeros(len(self.output_labels))
        if self.output_labels and self.outputs_kernel is not None:
            self.outputs_kernel(float(t), as_f64(x), self.pack(), self._scratch(work), out)
        return out

    def ground_truth(self, x: np.ndarray, work: PlantWork | None = None
                     ) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
        """The full true state as (names, positions, velocities), for evaluation only: the
        joints, then the ``truth_labels`` coordinates."""
        q, dq = self.measure(x)
        if not self.truth_labels:
            return self.joint_names, q, dq
        pos, vel = np.empty(len(self.truth_labels)), np.empty(len(self.truth_labels))
        self.truth_kernel(np.asarray(x, float), self.pack(), self._scratch(work), pos, vel)
        return (self.joint_names + self.truth_labels, np.concatenate([q, pos]),
                np.concatenate([dq, vel]))

    def wrench(self, t: float, x: np.ndarray, work: PlantWork | None = None) -> np.ndarray:
        """External force and torque at the end effector, (fx, fy, fz, tx, ty, tz) [N, N·m]:
        the sensors kernel's, where the plant has one; else none."""
        wrench = np.zeros(6)
        if self.sensors_kernel is not None:
            q = np.empty(self.n)
            self.sensors_kernel(float(t), as_f64(x), np.zeros(self.n), self.pack(),
                                self._scratch(work), q, np.empty(self.n), np.empty(self.n),
                                wrench)
        return wrench

    #: length of the drawn force arrow per newton [m/N]
    force_display_scale: ClassVar[float] = 0.01

    def skeleton(self, q: np.ndarray) -> Skeleton:
        """The arm at positions q (n,) (joint angles [rad] / m, modal coordinates), from its
        own kinematics."""
        raise NotImplementedError

    def scenery(self) -> tuple[Box, ...]:
        """Fixed obstacles to draw with the arm."""
        return ()

    #: the arm's URDF text where it has one (published on ``robot_description``)
    robot_description: str | None = None

    def link_frames(self, q: np.ndarray) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """Named frames to draw at positions q: (name, R (3, 3), origin (3,)), frame ``base``
        (a URDF arm's links); none by default."""
        return []


def check_sizes(params, names: tuple[str, ...], n: int, what: str) -> None:
    """Each named per-coordinate parameter has n values, else a ParameterError naming it."""
    for name in names:
        got = len(getattr(params, name))
        if got != n:
            raise ParameterError(f"plant.{name}", f"expected {n} values ({what}), got {got}")


PLANTS: Registry[Plant] = Registry("plant", "plants", Plant)
