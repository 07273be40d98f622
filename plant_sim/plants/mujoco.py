"""MuJoCo as a plant engine (kind ``mujoco``, the optional extra ``pip install .[mujoco]``): an
MJCF scene (or a URDF MuJoCo loads) stepped by MuJoCo itself, for contact-rich work (a table, a
box to push, friction cones) the compiled URDF plant cannot do. The controller side keeps its
own nominal model (``nominal.kind: urdf``).

Per sample: the named joints' actuators (torque motors) hold the command over the period,
``substeps`` calls of ``mj_step`` at period / substeps with the scenario's integrator. The state
x is MuJoCo's physics state [qpos, qvel, act] and the constraint solver's warm start (so a step
from x is the same step wherever it is taken: lockstep and offline runs give the same numbers).
``joint_states`` carries the named joints' q, q̇ and the applied efforts; with ``force_sensor``,
``wrench`` carries what the tool exerts on its environment (the sensor's reading in the world
frame) and ``plant/outputs`` its magnitude; with ``tool_site``,
the ground truth adds the site's task coordinates x = [p, φ] (R = Rz Ry Rx) and ẋ = [v, T(φ)⁻¹ ω].

Loading a URDF adds a torque motor on each named joint (a URDF has no actuators) and, where
``tool_site`` names a link, a site at its origin. Refused in one line: MuJoCo not installed, a
model that does not compile (MuJoCo's message, with the file), joints, actuators, sites or
sensors not found, an actuator that is not a torque motor on its joint.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from plant_sim.plants import mujoco_checks as checks
from plant_sim.plants.base import Box, Plant, PlantWork, Skeleton
from robotctl_ros.models.task_space import (
    TASK_COORDINATES,
    euler_rate_matrix_inverse,
    rpy_zyx,
)
from robotctl_ros.paramfile import resolve_path
from robotctl_ros.params import REQUIRED, ParameterError, spec

INTEGRATORS = ("RK4", "implicitfast", "implicit", "Euler")


@dataclass(frozen=True)
class MujocoPlantParams:
    model: str = spec(REQUIRED, "the MJCF scene, or a URDF MuJoCo loads: a path or "
                      "package://<package>/<path> (package://robotctl_ros/arms/...)")
    joint_names: tuple[str, ...] = spec(REQUIRED, "the actuated joints, in command order",
                                        unique=True, min_size=1)
    actuators: tuple[str, ...] = spec((), "each joint's torque motor (MJCF actuator names, "
                                      "one per joint); empty: the model's motor on each "
                                      "joint, or one added where it has none (a URDF)")
    armature: tuple[float, ...] = spec((), "rotor inertia reflected to each named joint "
                                       "(replacing the model's); empty: the model's",
                                       unit="kg·m²", low=0.0)
    integrator: str = spec("RK4", "MuJoCo's integrator", choices=INTEGRATORS)
    tool_site: str = spec("", "the site (or, in a URDF, the link) whose pose the ground truth "
                          "adds as task coordinates; empty: none")
    force_sensor: str = spec("", "a MuJoCo force sensor at the tool: the wrench's force "
                             "(what the tool exerts, world frame); empty: no wrench")
    q0: tuple[float, ...] = spec((), "initial positions of the named joints; empty: the "
                                 "model's qpos0", unit="rad or m")
    dq0: tuple[float, ...] = spec((), "initial joint velocities; empty: zeros",
                                  unit="rad/s or m/s")


def _mujoco():
    try:
        import mujoco
    except ImportError:
        raise ParameterError("plant.kind", "plant 'mujoco' needs MuJoCo: pip install "
                             "'robotctl_ros[mujoco]' (or pip install mujoco)") from None
    checks.route_warnings(mujoco)
    return mujoco


@dataclass
class MujocoWork(PlantWork):
    """One run's MuJoCo data (the model's ``MjData``: what ``mj_step`` and ``mj_forward``
    write; the compiled kernels' scratch and stages are empty: MuJoCo steps itself), and which
    state x its forward pass was last computed at (the wrench, the outputs and the ground
    truth of a sample share one ``mj_forward``)."""

    data: object = None
    forwarded: np.ndarray | None = None


class MujocoPlant(Plant):
    """A MuJoCo model stepped by MuJoCo, its named joints driven by torque motors."""

    kind = "mujoco"
    Params = MujocoPlantParams
    force_display_scale = 0.005

    def __init__(self, params: MujocoPlantParams):
        super().__init__(params)
        mj = self._mj
        path = resolve_path(params.model, "plant.model")
        if not path.is_file():
            raise ParameterError("plant.model", f"no such file '{params.model}' ({path})")
        warned = len(checks.WARNINGS)
        try:
            spec_ = mj.MjSpec.from_file(str(path))
        except Exception as err:           # (MuJoCo's parser: its own words)
            raise ParameterError("plant.model", f"MuJoCo cannot load '{params.model}': "
                                 f"{checks.one_line(err)}") from None
        checks.check_loaded(warned, params.model)
        self._edit(spec_, params, path.suffix.lower() == ".urdf")
        try:
            self.mj_model = spec_.compile()
        except Exception as err:
            raise ParameterError("plant.model", f"MuJoCo cannot compile '{params.model}': "
                                 f"{checks.one_line(err)}") from None
        m = self.mj_model
        checks.check_physics(mj, m, params.model)
        self._bad = checks.bad_warnings(mj)
        m.opt.integrator = getattr(mj.mjtIntegrator, f"mjINT_{params.integrator.upper()}")
        n = self.n
        self._jnt = [mj.mj_name2id(m, mj.mjtObj.mjOBJ_JOINT, j) for j in self.joint_names]
        self._qadr = np.array([m.jnt_qposadr[j] for j in self._jnt])
        self._vadr = np.array([m.jnt_dofadr[j] for j in self._jnt])
        self._act = self._actuators(params)
        for key, size in (("q0", n), ("dq0", n), ("armature", n)):
            got = len(getattr(params, key))
            if got and got != size:
                raise ParameterError(f"plant.{key}", f"expected {size} values (one per "
                                     f"joint) or none, got {got}")
        if params.armature:
            m.dof_armature[self._vadr] = params.armature
        self._site = -1
        if params.tool_site:
            self._site = mj.mj_name2id(m, mj.mjtObj.mjOBJ_SITE, params.tool_site)
        self.truth_labels = TASK_COORDINATES if self._site >= 0 else ()
        self._sensor = -1
        if params.force_sensor:
            self._sensor = mj.mj_name2id(m, mj.mjtObj.mjOBJ_SENSOR, params.force_sensor)
            if self._sensor < 0 or m.sensor_type[self._sensor] != mj.mjtSensor.mjSENS_FORCE:
                raise ParameterError("plant.force_sensor", f"'{params.force_sensor}' is not "
                                     f"a force sensor of the model")
        self.wrench_sensor = self._sensor >= 0
        self.output_labels = ("contact_force",) if self.wrench_sensor else ()
        self._state = (mj.mjtState.mjSTATE_QPOS | mj.mjtState.mjSTATE_QVEL
                       | mj.mjtState.mjSTATE_ACT | mj.mjtState.mjSTATE_WARMSTART)
        #: the model as loaded, never written after this; a step size's copy of it
        #: (:meth:`_stepped`, opt.timestep set once) is what ``mj_step`` runs
        self._by_step: dict[float, object] = {}

    @property
    def _mj(self):
        """The mujoco module (not held: a plant is copied, deep, by the in-process loop's
        warm-up; a module cannot be)."""
        return _mujoco()

    # -- building ----------------------------------------------------------------------------
    def _edit(self, spec_, params: MujocoPlantParams, urdf: bool) -> None:
        """A URDF gets a torque motor per named joint and a site at the tool link."""
        joints = {j.name for j in spec_.joints}
        for name in params.joint_names:
            if name not in joints:
                raise ParameterError("plant.joint_names", f"{name} is not a joint of "
                                     f"'{params.model}' (its joints: {', '.join(sorted(joints))})")
        mj = self._mj
        if urdf and not params.actuators:
            for name in params.joint_names:
                spec_.add_actuator(name=f"{name}_motor", target=name,
                                   trntype=mj.mjtTrn.mjTRN_JOINT)
        if urdf and params.tool_site and params.tool_site not in {s.name for s in spec_.sites}:
            body = next((b for b in spec_.bodies if b.name == params.tool_site), None)
            if body is None:
                raise ParameterError("plant.tool_site", f"no site or link "
                                     f"'{params.tool_site}' in '{params.model}'")
            body.add_site(name=params.tool_site)
        elif params.tool_site and params.tool_site not in {s.name for s in spec_.sites}:
            raise ParameterError("plant.tool_site", f"no site '{params.tool_site}' in "
                                 f"'{params.model}'")

    def _actuators(self, params: MujocoPlantParams) -> np.ndarray:
        """The actuator index of each named joint: named, or the motor on that joint; each a
        torque motor (gain 1, no bias, no dynamics) on its joint."""
        mj, m = self._mj, self.mj_model
        if params.actuators and len(params.actuators) != self.n:
            raise ParameterError("plant.actuators", f"expected {self.n} names (one per "
                                 f"joint), got {len(params.actuators)}")
        out = []
        for i, (joint, jid) in enumerate(zip(self.joint_names, self._jnt, strict=True)):
            if params.actuators:
                a = mj.mj_name2id(m, mj.mjtObj.mjOBJ_ACTUATOR, params.actuators[i])
                if a < 0:
                    raise ParameterError("plant.actuators", f"no actuator "
                                         f"'{params.actuators[i]}' in '{params.model}'")
            else:
                found = [a for a in range(m.nu) if m.actuator_trntype[a] ==
                         mj.mjtTrn.mjTRN_JOINT and m.actuator_trnid[a, 0] == jid]
                if not found:
                    raise ParameterError("plant.actuators", f"no actuator drives joint "
                                         f"{joint} in '{params.model}': name one")
                a = found[0]
            name = mj.mj_id2name(m, mj.mjtObj.mjOBJ_ACTUATOR, a)
            motor = (m.actuator_trntype[a] == mj.mjtTrn.mjTRN_JOINT
                     and m.actuator_trnid[a, 0] == jid
                     and m.actuator_dyntype[a] == mj.mjtDyn.mjDYN_NONE
                     and m.actuator_gaintype[a] == mj.mjtGain.mjGAIN_FIXED
                     and m.actuator_biastype[a] == mj.mjtBias.mjBIAS_NONE
                     and m.actuator_gainprm[a, 0] == 1.0 and m.actuator_gear[a, 0] == 1.0)
            if not motor:
                raise ParameterError("plant.actuators", f"actuator '{name}' is not a torque "
                                     f"motor on joint {joint} (a <motor> of gear 1 is: the "
                                     f"command is the joint's effort)")
            out.append(a)
        return np.array(out)

    # -- state -------------------------------------------------------------------------------
    def make_work(self, nx: int | None = None) -> MujocoWork:
        """One caller's MuJoCo data (a run's, or a fresh one per call outside a run)."""
        return MujocoWork(np.zeros(0), np.zeros((0, 0)), self._mj.MjData(self.mj_model))

    def _stepped(self, step_s: float):
        """The model with ``opt.timestep`` = step_s [s]: a copy made once per step size (the
        loaded model stays as it was, whoever else integrates or draws with it)."""
        model = self._by_step.get(step_s)
        if model is None:
            model = self._by_step[step_s] = copy.copy(self.mj_model)
            model.opt.timestep = step_s
        return model

    def _set(self, data, t: float, x: np.ndarray) -> None:
        self._mj.mj_setState(self.mj_model, data, np.asarray(x, float), self._state)
        data.time = t

    def initial_state(self) -> np.ndarray:
        mj, m = self._mj, self.mj_model
        data = mj.MjData(m)
        if self.params.q0:
            data.qpos[self._qadr] = self.params.q0
        if self.params.dq0:
            data.qvel[self._vadr] = self.params.dq0
        x = np.empty(mj.mj_stateSize(m, self._state))
        mj.mj_getState(m, data, x, self._state)
        return x

    def measure(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m = self.mj_model
        return x[self._qadr].copy(), x[m.nq + self._vadr].copy()

    def integrate(self, t: float, x: np.ndarray, u: np.ndarray, period_s: float,
                  substeps: int, work: MujocoWork | None = None) -> np.ndarray:
        """x(t + period_s): ``substeps`` calls of ``mj_step`` at period_s / substeps, the
        command held on the named joints' motors."""
        mj, m = self._mj, self._stepped(period_s / substeps)
        work = work or self.make_work()
        work.forwarded = None
        data = work.data
        self._set(data, t, x)
        data.ctrl[:] = 0.0
        data.ctrl[self._act] = u
        before = checks.bad_count(data, self._bad)
        for _ in range(substeps):
            mj.mj_step(m, data)
        if checks.bad_count(data, self._bad) > before:    # (MuJoCo reset or zeroed: the run
            raise FloatingPointError(f"MuJoCo: {checks.bad_step()}")    # must not go on)
        out = np.empty(x.size)
        mj.mj_getState(m, data, out, self._state)
        return out

    def effort_limit(self) -> np.ndarray:
        """Where the model limits them, the joints' actuator force ranges (a URDF's <limit
        effort>) and the motors' control ranges, the tighter of the two."""
        m = self.mj_model
        lim = np.full(self.n, np.inf)
        for i, (a, j) in enumerate(zip(self._act, self._jnt, strict=True)):
            if m.jnt_actfrclimited[j]:
                lim[i] = np.abs(m.jnt_actfrcrange[j]).max()
            if m.actuator_ctrllimited[a]:
                lim[i] = min(lim[i], np.abs(m.actuator_ctrlrange[a]).max())
        return lim

    # -- what the sensors and the truth read --------------------------------------------------
    def _forward(self, x: np.ndarray, work: MujocoWork | None):
        """The data with everything MuJoCo computes at state x (one ``mj_forward`` per state:
        the wrench, the outputs and the ground truth of a sample share it; nothing in these
        models depends on the time)."""
        work = work if work is not None else self.make_work()
        if work.forwarded is None or not np.array_equal(work.forwarded, x):
            self._set(work.data, 0.0, x)
            self._mj.mj_forward(self.mj_model, work.data)
            work.forwarded = np.array(x, float)
        return work.data

    def wrench(self, t: float, x: np.ndarray, work=None) -> np.ndarray:
        """What the tool exerts on its environment [N] (world frame): the force sensor's
        reading turned from its site's frame into the world's (MuJoCo's force sensor on the
        probe's own body reads the force that body passes to the arm: the probe pressed down
        onto a table reads -z, as the other plants' wrench; ``test_mujoco_plant.py``)."""
        out = np.zeros(6)
        if self._sensor >= 0:
            m = self.mj_model
            data = self._forward(x, work)
            adr = m.sensor_adr[self._sensor]
            R = data.site_xmat[m.sensor_objid[self._sensor]].reshape(3, 3)
            out[:3] = R @ data.sensordata[adr:adr + 3]
        return out

    def outputs(self, t: float, x: np.ndarray, work=None) -> np.ndarray:
        """[|F|]: the contact force's magnitude [N] (with a force sensor)."""
        if not self.output_labels:
            return np.zeros(0)
        return np.array([float(np.linalg.norm(self.wrench(t, x, work)[:3]))])

    def ground_truth(self, x: np.ndarray, work=None):
        q, dq = self.measure(x)
        if self._site < 0:
            return self.joint_names, q, dq
        mj, m = self._mj, self.mj_model
        data = self._forward(x, work)
        phi = rpy_zyx(data.site_xmat[self._site].reshape(3, 3))
        vel = np.empty(6)            # [ω, v] of the site, world frame
        mj.mj_objectVelocity(m, data, mj.mjtObj.mjOBJ_SITE, self._site, vel, 0)
        dphi = euler_rate_matrix_inverse(phi) @ vel[:3]
        return (self.joint_names + TASK_COORDINATES,
                np.concatenate([q, data.site_xpos[self._site], phi]),
                np.concatenate([dq, vel[3:], dphi]))

    # -- drawing ----------------------------------------------------------------------------
    def _posed(self, q: np.ndarray):
        data = self.make_work().data
        data.qpos[:] = self.mj_model.qpos0
        data.qpos[self._qadr] = q
        self._mj.mj_kinematics(self.mj_model, data)
        return data

    def skeleton(self, q: np.ndarray) -> Skeleton:
        """The world origin, the named joints' anchors and the tool site (or the last)."""
        data = self._posed(q)
        points = [np.zeros(3), *data.xanchor[self._jnt]]
        if self._site >= 0:
            points.append(data.site_xpos[self._site].copy())
        return Skeleton(np.array(points), tuple(range(1, self.n + 1)))

    def link_frames(self, q: np.ndarray):
        """Every body's frame (name, R, origin), world frame."""
        data, m = self._posed(q), self.mj_model
        return [(m.body(b).name, data.xmat[b].reshape(3, 3).copy(), data.xpos[b].copy())
                for b in range(1, m.nbody)]

    def scenery(self) -> tuple[Box, ...]:
        """The world's fixed boxes (a table), as drawn obstacles."""
        mj, m = self._mj, self.mj_model
        return tuple(Box(tuple(m.geom_pos[g]), tuple(2.0 * m.geom_size[g]))
                     for g in range(m.ngeom)
                     if m.geom_bodyid[g] == 0 and m.geom_type[g] == mj.mjtGeom.mjGEOM_BOX)
