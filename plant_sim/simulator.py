"""The simulated world as a discrete-time system: plant + integrator + sample clock.

Time is kept as an integer sample index k and an integer period in nanoseconds, so the
sample time t_k = k·period_ns·1e-9 is bit-identical in the offline runner, in the plant node and
in a controller that reads it back from a message stamp.
"""
from __future__ import annotations

import contextlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from plant_sim.faults import FaultInjector, FaultParams
from plant_sim.plants import PLANTS, Plant
from plant_sim.plants.base import PlantWork
from plant_sim.step import PlantStep
from robotctl_ros.bag.cdr import JOINT_LABEL_SEPARATOR
from robotctl_ros.errors import RobotctlError
from robotctl_ros.kernels.loop import LoopStatus
from robotctl_ros.params import (
    MAX_PERIOD_S,
    MIN_PERIOD_S,
    ParameterError,
    build,
    numerically_sound,
    reject_unknown,
    spec,
)
from robotctl_ros.realtime import RealtimeParams
from robotctl_ros.retune import split_schedule
from robotctl_ros.sampling import n_samples, period_ns, seconds
from robotctl_ros.visual.markers import MarkerParams


@dataclass(frozen=True)
class PlantTelemetry:
    """What the plant publishes in realtime beside ``joint_states`` (which a hardware driver
    publishes too); lockstep publishes everything every sample, and /clock."""

    sim_clock: bool = spec(False, "realtime: publish /clock and stamp with the simulated time "
                           "(nodes on use_sim_time); false: stamp with the wall clock (each "
                           "sample's deadline, skipped ones counted), no /clock, as a "
                           "hardware driver")
    truth_every: int = spec(1, "realtime: ground_truth/joint_states and plant/outputs every "
                            "this many samples (1: every sample; 0: never)", low=0)
    wrench_every: int = spec(1, "realtime: wrench every this many samples (1: every sample; "
                             "0: never; a law that reads the wrench needs 1)", low=0)
    ring: str = spec("", "the shared-memory ring the recorder takes joint_states and the "
                     "telemetry from (robotctl run --mode realtime names it; empty: the "
                     "recorder subscribes)")


@dataclass(frozen=True)
class ActuatorLimits:
    """The simulated arm's actuators: what any amplifier or drive does to a command."""

    effort: tuple[float, ...] = spec((), "the actuators saturate |u_i| at this, per joint (or "
                                     "one for all; V for a voltage-driven plant), each "
                                     "saturated sample counted; empty: the plant's own "
                                     "(a URDF arm's <limit effort>), else none (a command "
                                     "too large for the plant then stops the run)",
                                     unit="N·m, N or V", low=0.0, strict_low=True)


@dataclass(frozen=True)
class SimulatorParams:
    """Plant-node parameters besides the ``plant`` section."""

    period_s: float = spec(0.001, "sample (control) period", unit="s", low=MIN_PERIOD_S,
                           high=MAX_PERIOD_S)
    substeps: int = spec(1, "RK4 steps per sample period", low=1, high=1000)
    mode: str = spec("lockstep", "lockstep: integrate only when the command for the current "
                     "sample has arrived; realtime: wall-clock timer, zero-order hold",
                     choices=("lockstep", "realtime"))
    duration_s: float = spec(0.0, "stop after this much simulated time (0: run until stopped)",
                             unit="s", low=0.0)
    autostart: bool = spec(True, "start as soon as a controller is connected (lockstep) or at "
                           "once (realtime); the in-process runner starts the plant itself")
    command_timeout_s: float = spec(0.1, "realtime watchdog: after this long without a valid "
                                    "command the plant applies safe_command (wall time)",
                                    unit="s", low=0.0, strict_low=True)
    safe_command: str = spec("zero", "what the watchdog applies: zero effort / zero voltage, or "
                             "hold the last valid command", choices=("zero", "hold"))
    wait_for_subscribers: int = spec(0, "realtime: start ticking only once the command topic has "
                                     "a publisher and joint_states and "
                                     "ground_truth/joint_states this many subscribers between "
                                     "them (process runs: controller/observer and recorder; 0: "
                                     "at once)", low=0)
    wait_for_first_command: bool = spec(False, "realtime: after sample 0, start the deadlines "
                                        "once its command has come (at most 2 s), so that "
                                        "the first period is integrated with it, as offline; "
                                        "the stamps then trail the wall clock by that wait "
                                        "(process runs: true)")
    realtime: RealtimeParams = spec(RealtimeParams, "deadline loop and OS real-time setup")
    telemetry: PlantTelemetry = spec(PlantTelemetry, "realtime: the clock, ground truth and "
                                     "wrench topics")
    faults: FaultParams = spec(FaultParams, "seeded fault injection (sensors, network, "
                               "actuators); none by default")
    markers: MarkerParams = spec(MarkerParams, "the arm drawn on robot_markers")
    limits: ActuatorLimits = spec(ActuatorLimits, "the actuators' limits")


def parse_plant_node(flat: Mapping[str, Any], node: str = "plant_sim",
                     ignore: tuple[str, ...] = ()) -> tuple[SimulatorParams, Plant]:
    """Validate a plant node's flat parameters into simulator settings and a plant instance."""
    used: set[str] = set()
    try:
        flat = split_schedule(flat, "plant_sim")[0]      # (the node's scheduled changes)
        sim = build(SimulatorParams, flat, "", used)
        cls, params = PLANTS.build_section(flat, "plant", used)
        reject_unknown(flat, used, "", ignore)
        period_ns(sim.period_s)
        with numerically_sound("plant"):
            plant = cls(params)
            plant.check_step(sim.period_s / sim.substeps, "substeps")
        actuator_limit(sim, FaultInjector(sim.faults, plant.n, sim.mode == "realtime"), plant)
        if sim.duration_s > 0:
            n_samples(sim.duration_s, sim.period_s)
    except ParameterError as err:
        raise err.under(node + ".") from None
    return sim, plant


def actuator_limit(params: SimulatorParams, faults: FaultInjector, plant: Plant) -> np.ndarray:
    """|u_i| the actuators pass, per joint (inf: none): ``limits.effort`` (default: the
    plant's own, :meth:`Plant.effort_limit`: a URDF's), and a fault's ``saturation`` where
    lower; a ParameterError for a wrong count."""
    n = faults.limit.size
    values = params.limits.effort or tuple(plant.effort_limit())
    if values and len(values) not in (1, n):
        raise ParameterError("limits.effort", f"give 1 or {n} values (one per joint), got "
                             f"{len(values)}")
    limit = np.broadcast_to(np.array(values or (np.inf,), float), (n,))
    return np.minimum(limit, faults.limit)


#: the joint acceleration [rad/s² or m/s²] no arm's actuator gives (100,000 g at 1 m; a light
#: flexible link's hub takes 1e4 under a barrier law's last commands): where the actuators do
#: not saturate, a command to the plant node that would accelerate a joint this much from the
#: initial state is refused (:func:`command_bound`)
ACCELERATION_BOUND = 1e6


def command_bound(plant: Plant, limit: np.ndarray, one_period: Callable[[np.ndarray],
                  np.ndarray], period_s: float) -> np.ndarray:
    """|u_i| the plant takes, per joint: inf where the actuators saturate (``limit`` finite:
    they clip instead), 0 on an undriven coordinate, else the command that would accelerate
    joint i by :data:`ACCELERATION_BOUND` from the initial state (from the model: the
    response of q_i over one period to a unit command, less the unforced one, is ½ a h²;
    ``one_period(u)``: the state after one period from the initial one with u held)."""
    u = np.zeros(plant.n)
    free = plant.measure(one_period(u))[0]
    bound = np.zeros(plant.n)
    for i in range(plant.n):
        if not plant.actuated[i]:
            continue
        u[:] = 0.0
        u[i] = 1.0
        gain = 2.0 * abs(plant.measure(one_period(u))[0][i] - free[i]) / period_s ** 2
        bound[i] = np.inf if np.isfinite(limit[i]) or not gain > 0.0 else \
            ACCELERATION_BOUND / gain           # (gain: rad/s² per N·m, N or V)
    return bound


class Simulator:
    """Holds the plant state x_k and advances it one sample period at a time: the plant's
    compiled step (:class:`plant_sim.step.PlantStep`), its measurements and the applied input
    through the fault injector's sensor faults and the actuators' saturation."""

    def __init__(self, plant: Plant, params: SimulatorParams):
        self.faults = FaultInjector(params.faults, plant.n, params.mode == "realtime")
        self.period_ns = period_ns(params.period_s)
        self.substeps = params.substeps
        self.limit = actuator_limit(params, self.faults, plant)
        self.saturates = bool(np.isfinite(self.limit).any())
        self.k = 0
        self._why = ""       # what an engine said when its step failed
        self.step = PlantStep(plant, self.period_ns, params.substeps, self.limit,
                              self.faults.noise_q,
                              self.faults.noise_dq if plant.velocity_sensors else
                              np.zeros(plant.n), self.faults.resolution, STATE_LIMIT)
        self._cols = plant.n * (bool(self.faults.noise_q.any())
                                + bool(plant.velocity_sensors and self.faults.noise_dq.any()))
        self._draws = np.zeros((1, self._cols))
        self._all = np.ones(5, np.bool_)
        self._measure = np.zeros(5, np.bool_)
        self.warm_up()
        #: |u_i| a command may hold (:func:`command_bound`): beyond it, refused
        self.bound = command_bound(plant, self.limit, self.one_period, params.period_s)

    def actuators(self) -> str:
        """The actuators' limits and the command bound, in words (the start-up line)."""
        limits = (f"{self.limit.tolist()} (saturated samples counted)" if self.saturates
                  else "none (limits.effort not set)")
        return (f"actuator limits: {limits}; commands refused beyond "
                f"{[float(f'{b:.4g}') for b in self.bound]} (inf: saturated instead, 0: "
                f"undriven)")

    @contextlib.contextmanager
    def _nothing_kept(self):
        """The step's states (and law status) as they were when the block is left."""
        keep = [a.copy() if isinstance(a, np.ndarray) else a for a in self.step.states]
        try:
            yield
        finally:
            self.step.law_status[:] = 0
            for a, b in zip(self.step.states, keep, strict=True):
                if isinstance(a, np.ndarray):
                    a[...] = b

    def one_period(self, u: np.ndarray) -> np.ndarray:
        """The state after one period from the current one with ``u`` held (the actuators'
        saturation included), by the run's own compiled step: nothing kept."""
        with self._nothing_kept():
            self.step.actuate(self.k, np.asarray(u, float))
            return self.step.s["x"].copy()

    def warm_up(self) -> None:
        """Load (or compile) the steps now (a tick and a period's integration, as a realtime
        plant makes them through a skipped deadline, on a copy of the state: nothing kept)."""
        with self._nothing_kept():
            self.step.tick(1, 0, np.zeros(self.plant.n), self._draws, self._all)
            self.step.actuate(1, np.zeros(self.plant.n))

    @property
    def plant(self) -> Plant:
        return self.step.plant

    @property
    def t_ns(self) -> int:
        return self.k * self.period_ns

    @property
    def x(self) -> np.ndarray:
        """The plant state x_k (a copy: the step advances its own in place)."""
        return self.step.s["x"].copy()

    @property
    def u_applied(self) -> np.ndarray:
        """The input held over the last period, after saturation (a copy)."""
        return self.step.s["u_applied"].copy()

    @property
    def saturated(self) -> int:
        """Samples whose command the actuators saturated."""
        return int(self.step.s["saturated"][0])

    @property
    def work(self):
        """The plant kernels' scratch of this run (:class:`~plant_sim.plants.base.PlantWork`
        over the step's, or an engine's own work object)."""
        s = self.step.s
        if not self.step.compiled:
            return s["plant_work"]
        return PlantWork(s["plant_work"], s["rk4_work"])

    def adopt(self, plant: Plant) -> None:
        """Integrate on with ``plant`` (values changed while running, the same kind: a step in
        the true plant), from the state reached; a state of another size is refused."""
        if plant.initial_state().size != self.x.size or plant.n != self.plant.n:
            raise ParameterError("plant", f"the new values change the plant's state size "
                                 f"({self.x.size} -> {plant.initial_state().size}): they "
                                 f"cannot change while it runs")
        self.step.adopt(plant)

    def draws(self) -> np.ndarray:
        """This sample's sensor-noise row, from the fault generator (in the simulator's order:
        position noise, then velocity noise, each only where set)."""
        if self._cols:
            self._draws[0] = self.faults.rng.standard_normal(self._cols)
        return self._draws

    def measure(self):
        """What the sensors publish at x_k: (q, q̇ or None), faults applied (copies)."""
        self.step.tick(self.k, self.t_ns, None, self.draws(), self._measure)
        s = self.step.s
        return (s["q_meas"].copy(),
                s["dq_meas"].copy() if self.plant.velocity_sensors else None)

    def tick(self, stamp_ns: int, u: np.ndarray | None, due: np.ndarray | None = None,
             log_ns: int = 0) -> None:
        """The plant node's sample: the period ending now with ``u`` held (None: sample 0, or
        an advance already made), then the new sample's messages stamped ``stamp_ns`` into
        the step's outbox (``due``: which, default all; :func:`robotctl_ros.kernels.steps.tick`)
        and the recorder's ring, if the step has one (logged at ``log_ns``). A state that
        diverges raises :class:`PlantDiverged` (x stays)."""
        k = self.k + (u is not None)
        status = self._run(lambda: self.step.tick(k, stamp_ns, u, self.draws(),
                                                  self._all if due is None else due, log_ns))
        self._diverged(status, u)
        self.k = k

    def advance(self, u: np.ndarray) -> None:
        """x_{k+1} from x_k with ``u`` held over [t_k, t_k+1] (after actuator saturation at
        :attr:`limit`, counted in :attr:`saturated`); ``u`` must already be checked. A state
        that leaves the finite numbers or grows past :data:`STATE_LIMIT` raises
        :class:`PlantDiverged` and is not taken: x stays x_k."""
        status = self._run(lambda: self.step.actuate(self.k, u))
        self._diverged(status, u)
        self.k += 1

    def _run(self, call) -> int:
        self._why = ""
        try:
            return call()
        except (ArithmeticError, ValueError) as err:  # an engine's overflow, math.cos(inf)
            self._why = f" ({err})"
            return LoopStatus.DIVERGED

    def _diverged(self, status: int, u) -> None:
        if status == LoopStatus.DIVERGED:
            raise PlantDiverged(
                f"plant '{self.plant.kind}': the state left the finite range (|x| > "
                f"{STATE_LIMIT:g} or not a number) integrating from t = "
                f"{seconds(self.t_ns):.6f} s with the command {np.asarray(u).tolist()}"
                f"{self._why}; the run stops (a command or gain too large, or a step too "
                f"coarse: substeps)")


#: the largest |state| a plant may reach [rad, m, rad/s, A, modal units]: far beyond any arm,
#: well inside the floats
STATE_LIMIT = 1e9


class PlantDiverged(RobotctlError, RuntimeError):
    """The plant's state left the finite numbers or grew past :data:`STATE_LIMIT`."""


class CommandError(RobotctlError, ValueError):
    """A command message is unusable: wrong length or non-finite values."""


def command_label(layout) -> str:
    """The joint label of a received Float64MultiArray's ``layout`` (its first dimension's,
    :func:`robotctl_ros.bag.cdr.joint_label`), or "" for an unlabelled command."""
    return layout.dim[0].label if layout.dim else ""


def check_command(data, joint_names: tuple[str, ...], topic: str,
                  actuated: tuple[bool, ...] | None = None, label: str = "",
                  bound: np.ndarray | None = None) -> np.ndarray:
    """The command as a float array, or :class:`CommandError` naming the topic and problem
    (labelled for other joints or in another order than ``joint_names``, wrong length,
    non-finite, non-zero on a coordinate ``actuated`` marks as undriven, beyond the plant's
    ``bound``: :func:`command_bound`). Values are in the
    receiver's ``joint_names`` order (ros2_control's forward-command convention); ``label``
    (the command's ``layout.dim[0].label``, comma-separated joint names) makes it checkable."""
    if label and tuple(label.split(JOINT_LABEL_SEPARATOR)) != tuple(joint_names):
        raise CommandError(f"{topic}: command labelled for the joints "
                           f"[{label.replace(JOINT_LABEL_SEPARATOR, ', ')}], this receiver "
                           f"takes [{', '.join(joint_names)}] in that order; command refused "
                           f"(set the controller's joint_names to the receiver's order)")
    u = np.asarray(data, dtype=float)
    if u.shape != (len(joint_names),):
        raise CommandError(f"{topic}: expected {len(joint_names)} values "
                           f"({', '.join(joint_names)}), got {u.size}")
    bad = ~np.isfinite(u)
    if bad.any():
        i = int(np.argmax(bad))
        raise CommandError(f"{topic}: non-finite value {u[i]} for {joint_names[i]} "
                           f"(index {i}); command rejected, state untouched")
    if actuated is not None:
        for i, (ok, value) in enumerate(zip(actuated, u, strict=True)):
            if not ok and value != 0.0:
                raise CommandError(f"{topic}: {value} for {joint_names[i]} (index {i}), which "
                                   f"no actuator drives (must be 0); command rejected, state "
                                   f"untouched")
    if bound is not None and (np.abs(u) > bound).any():
        i = int(np.argmax(np.abs(u) > bound))
        raise CommandError(f"{topic}: {u[i]:g} for {joint_names[i]} (index {i}) is beyond the "
                           f"plant's bound {bound[i]:.4g} (what would accelerate it by "
                           f"{ACCELERATION_BOUND:g}/s² from rest: no actuator gives it); "
                           f"command rejected, state untouched (limits.effort saturates "
                           f"instead)")
    return u
