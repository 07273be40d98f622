"""A scenario: one ROS 2 params file holding every node's parameters plus the run settings.

Node names in the file: ``plant_sim`` (the plant node), ``controller`` (the controller node),
optionally ``observer``, ``recorder`` and ``control_loop`` (the in-process loop), and
``robotctl`` (run settings read only by the ``robotctl`` CLI; no ROS node has that name). The
same file is what ``ros2 run ... --ros-args --params-file`` takes.
``robotctl.controller_input`` says which topic the controller's
``joint_states`` is remapped to; ``robotctl run`` applies the remap, by hand it is
``--ros-args -r joint_states:=observer/joint_states``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from plant_sim.plants import Plant
from plant_sim.simulator import PlantDiverged, Simulator, SimulatorParams, parse_plant_node
from robotctl_ros.bag.contract import CONTRACT_TOPICS, CONTROLLER_INPUTS, TRAJECTORY_TOPIC
from robotctl_ros.bag.recording import RecorderParams
from robotctl_ros.control.base import ControlLawError
from robotctl_ros.control.limits import LimitExceeded
from robotctl_ros.control.loop import ControlLoop, parse_controller_node
from robotctl_ros.hardware.loop_params import LoopNodeParams
from robotctl_ros.kernels.bind import interpreting
from robotctl_ros.observers import Observer, parse_observer_node
from robotctl_ros.paramfile import RclDumper, load_params_file
from robotctl_ros.params import ParameterError, build, describe, reject_unknown, spec
from robotctl_ros.retune import EVENTS, ScheduledChange, schedule_flat, split_schedule
from robotctl_ros.sampling import n_samples

PLANT_NODE = "plant_sim"
CONTROLLER_NODE = "controller"
RUN_NODE = "robotctl"
RECORDER_NODE = "recorder"
OBSERVER_NODE = "observer"
LOOP_NODE = "control_loop"      # the in-process control loop (robotctl run --mode
#                                 realtime-inprocess): its telemetry rate, overload guard
#: parameters every rclpy node declares itself; a params file may set them for any node
ROS_BUILTIN = ("use_sim_time", "start_type_description_service")


@dataclass(frozen=True)
class RunParams:
    """Run settings of the ``robotctl`` pseudo-node."""

    duration_s: float = spec(10.0, "simulated time of a run", unit="s", low=0.0, strict_low=True)
    reach_band: tuple[float, ...] = spec((0.02,), "|e| band for reach_time_s, one value or one "
                                         "per joint", unit="rad or m", low=0.0, strict_low=True,
                                         min_size=1)
    window_start_s: float = spec(3.0, "start of the steady-state window of the window metrics",
                                 unit="s", low=0.0)
    controller_input: str = spec("joint_states", "topic the controller's joint_states is "
                                 "remapped to: measured state, the simulator's true state, or "
                                 "the observer's estimate", choices=CONTROLLER_INPUTS)
    max_samples: int = spec(10_000_000, "the most samples one run may take (duration / period); "
                            "raise it for longer runs", low=1)


@dataclass(frozen=True)
class RunParts:
    """What one run of a scenario is made of, built once for it (:meth:`Scenario.build`): the
    simulator's parameters and the plant (the run's model: its parameters never change), the
    control loop (law, reference, limits, with the run's state) and the observer (or None).
    The offline loops, the compiled loop and its bag take these rather than building their
    own."""

    sim: SimulatorParams
    plant: Plant
    loop: ControlLoop
    observer: Observer | None

    def __iter__(self):
        """``sim, plant, loop, observer = parts``."""
        return iter((self.sim, self.plant, self.loop, self.observer))


@dataclass(frozen=True)
class Scenario:
    """A validated scenario file. :meth:`plant`, :meth:`controller` and :meth:`observer` build
    fresh instances, :meth:`build` all of one run's at once. ``events``: its scheduled changes
    (``robotctl.events``), (node, change) in time order."""

    path: Path
    nodes: dict[str, dict[str, Any]]
    run: RunParams
    events: tuple[tuple[str, ScheduledChange], ...] = ()

    def node_events(self, node: str) -> list[ScheduledChange]:
        return [e for n, e in self.events if n == node]

    def changed(self, upto: list[tuple[str, ScheduledChange]]) -> Scenario:
        """The scenario with these changes applied and no events left: what runs from the
        sample the last of them takes effect at (the offline loops swap it in there)."""
        nodes = {n: _without_events(flat) for n, flat in self.nodes.items()}
        for node, change in upto:
            nodes[node].update(change.values)
        return validate(self.path, nodes)

    def plant(self) -> tuple[SimulatorParams, Plant]:
        return parse_plant_node(self.nodes[PLANT_NODE], PLANT_NODE, ROS_BUILTIN)

    def controller(self) -> ControlLoop:
        return parse_controller_node(self.nodes[CONTROLLER_NODE], CONTROLLER_NODE,
                                     ignore=ROS_BUILTIN)

    def observer(self) -> Observer | None:
        if OBSERVER_NODE not in self.nodes:
            return None
        return parse_observer_node(self.nodes[OBSERVER_NODE], OBSERVER_NODE, ROS_BUILTIN)[1]

    def build(self) -> RunParts:
        """The parts of one run, each built once."""
        sim, plant = self.plant()
        return RunParts(sim, plant, self.controller(), self.observer())

    def samples(self, duration_s: float | None = None) -> int:
        """Samples of a run of ``duration_s`` (default: the scenario's), or a ParameterError
        naming the duration or the cap."""
        sim = build(SimulatorParams, self.nodes[PLANT_NODE])   # (the period; no plant built)
        duration = self.run.duration_s if duration_s is None else duration_s
        if not (math.isfinite(duration) and duration > 0):
            raise ParameterError("--duration", f"must be a finite number of seconds > 0, got "
                                 f"{duration}")
        n = n_samples(duration, sim.period_s,
                      "--duration" if duration_s is not None else f"{RUN_NODE}.duration_s")
        if n > self.run.max_samples:
            raise ParameterError(f"{RUN_NODE}.max_samples", f"{duration} s at "
                                 f"{sim.period_s} s is {n} samples > {self.run.max_samples}: "
                                 f"shorten the run or raise {RUN_NODE}.max_samples")
        late = [e for _, e in self.events if e.t_s >= duration]
        if late:
            raise ParameterError(f"{RUN_NODE}.{EVENTS}{late[0].name}.t_s", f"{late[0].t_s} s "
                                 f"is at or past the run's end ({duration} s): it would never "
                                 f"apply (lengthen the run or drop the event)")
        return n

    def controller_remaps(self) -> list[str]:
        """The controller node's remapping arguments (``-r joint_states:=...``; none when it
        reads joint_states): the one place both the processes and the in-process run wire it."""
        target = self.run.controller_input
        return [] if target == "joint_states" else ["-r", f"joint_states:={target}"]

    def topics(self, mode: str = "lockstep", parts: RunParts | None = None) -> list[str]:
        """The contract topics this scenario's nodes publish in ``mode`` (what the recorder
        records): realtime on wall-clock stamps has no /clock; the in-process loop
        (``inprocess``) publishes its commands as telemetry and no /clock. ``parts``: the
        run's, if built already."""
        sim, plant = (parts.sim, parts.plant) if parts is not None else self.plant()
        kinds = {"effort", "voltage"}
        skip = {f"commands/{k}" for k in kinds} | {f"telemetry/commands/{k}" for k in kinds}
        skip.discard(f"{'telemetry/' if mode == 'inprocess' else ''}commands/"
                     f"{plant.input_kind}")
        if mode == "inprocess" or (mode == "realtime" and not sim.telemetry.sim_clock):
            skip.add("/clock")
        if mode != "lockstep" and not sim.telemetry.wrench_every:
            skip.add("wrench")
        if mode != "lockstep" and not sim.telemetry.truth_every:
            skip |= {"ground_truth/joint_states", "plant/outputs"}
        if not sim.markers.rate_hz:
            skip.add("robot_markers")
        if not plant.output_labels:
            skip.add("plant/outputs")
        if OBSERVER_NODE not in self.nodes:
            skip.add("observer/joint_states")
        if self.nodes.get(CONTROLLER_NODE, {}).get("reference.kind") != "trajectory":
            skip.add(TRAJECTORY_TOPIC)
        return [t for t in CONTRACT_TOPICS if t not in skip]

    def write_params_file(self, path: str | Path) -> Path:
        """The scenario's node parameters (overrides included) as a ROS 2 params file, the
        form ``--params-file`` takes; returns the path."""
        doc: dict[str, Any] = {}
        for node, flat in self.nodes.items():
            if node == RUN_NODE:      # (its events are written to their nodes' sections)
                flat = _without_events(flat)
            tree: dict[str, Any] = {}
            # a node's scheduled changes in its own section (robotctl's copy is for the CLI)
            for key, value in {**flat, **schedule_flat(self.node_events(node))}.items():
                *parents, leaf = key.split(".")
                branch = tree
                for part in parents:
                    branch = branch.setdefault(part, {})
                branch[leaf] = list(value) if isinstance(value, tuple) else value
            doc[node] = {"ros__parameters": tree}
        path = Path(path)
        path.write_text(yaml.dump(doc, Dumper=RclDumper, sort_keys=False))
        return path


def load_scenario(path: str | Path) -> Scenario:
    """Load and fully validate a scenario; every error names the offending dotted key."""
    path = Path(path)
    return validate(path, load_params_file(path))


def with_overrides(scenario: Scenario, node: str, values: dict[str, Any]) -> Scenario:
    """A validated copy of ``scenario`` with ``values`` (dotted keys) set on ``node``."""
    nodes = {**scenario.nodes, node: {**scenario.nodes.get(node, {}), **values}}
    return validate(scenario.path, nodes)


def with_values(scenario: Scenario, values: dict[str, Any]) -> Scenario:
    """A validated copy of ``scenario`` with ``values`` keyed ``node.dotted.key`` (e.g.
    ``plant_sim.plant.model.m``, as ``robotctl sweep --vary`` names them)."""
    nodes = dict(scenario.nodes)
    for key, value in values.items():
        node, _, rest = key.partition(".")
        if not rest:
            raise ParameterError(key, "expected node.key (e.g. plant_sim.plant.model.m)")
        nodes[node] = {**nodes.get(node, {}), rest: value}
    return validate(scenario.path, nodes)


def validate(path: Path, nodes: dict[str, dict[str, Any]]) -> Scenario:
    """Check every node section and their consistency; the :class:`Scenario` if all is well.
    (The checks' families run interpreted: the first sample's check compiles no per-sample
    step, only the kernels any run calls.)"""
    with interpreting():
        return _validated(path, nodes)


def _validated(path: Path, nodes: dict[str, dict[str, Any]]) -> Scenario:
    for required in (PLANT_NODE, CONTROLLER_NODE):
        if required not in nodes:
            raise ParameterError(required, f"{path}: missing node section '{required}'")
    known = (PLANT_NODE, CONTROLLER_NODE, OBSERVER_NODE, RECORDER_NODE, RUN_NODE, LOOP_NODE)
    extra = sorted(set(nodes) - set(known))
    if extra:
        raise ParameterError(extra[0], f"{path}: unknown node section (expected one of "
                             f"{', '.join(known)})")
    run_flat = _without_events(nodes.get(RUN_NODE, {}))
    used: set[str] = set()
    try:
        run = build(RunParams, run_flat, "", used)
        reject_unknown(run_flat, used, "", ROS_BUILTIN)
    except ParameterError as err:
        raise err.under(RUN_NODE + ".") from None
    # sections whose file or output is given per run
    for node, schema, per_run in ((RECORDER_NODE, RecorderParams, "output"),
                                  (LOOP_NODE, LoopNodeParams, "scenario")):
        if node not in nodes:
            continue
        flat = {per_run: "-", **nodes[node]}
        used = set()
        try:
            build(schema, flat, "", used)
            reject_unknown(flat, used, "", ROS_BUILTIN)
        except ParameterError as err:
            raise err.under(node + ".") from None
    scenario = Scenario(path, nodes, run)
    sim, plant = scenario.plant()
    scenario.samples()          # robotctl.duration_s: a whole number of periods, under the cap
    loop = scenario.controller()
    if loop.params.period_s != sim.period_s:
        raise ParameterError(f"{CONTROLLER_NODE}.period_s", f"{loop.params.period_s} differs "
                             f"from {PLANT_NODE}.period_s = {sim.period_s}")
    if loop.joint_names != plant.joint_names:
        raise ParameterError(f"{CONTROLLER_NODE}.joint_names", f"{list(loop.joint_names)} "
                             f"differ from the plant's {list(plant.joint_names)}: commands are "
                             f"in the plant's joint order")
    _check_wiring(scenario, sim, plant, loop)
    _check_telemetry(sim, loop, run)
    events = _events(scenario, nodes.get(RUN_NODE, {}), sim.period_s)
    if events:
        scenario = Scenario(path, nodes, run, events)
        scenario.samples()      # (no event at or past the run's end)
    if loop.law.output != plant.input_kind:
        raise ParameterError(f"{CONTROLLER_NODE}.law.kind", f"'{loop.law.kind}' commands "
                             f"{loop.law.output}, the plant takes {plant.input_kind}")
    if "wrench" in loop.law.reads and not plant.wrench_sensor:
        raise ParameterError(f"{CONTROLLER_NODE}.law.kind", f"'{loop.law.kind}' reads the "
                             f"wrench; plant '{plant.kind}' measures no external force")
    if len(run.reach_band) not in (1, len(loop.joint_names)):
        raise ParameterError(f"{RUN_NODE}.reach_band", f"give 1 or {len(loop.joint_names)} "
                             f"values, got {len(run.reach_band)}")
    return scenario


def largest_value(params) -> tuple[str, float]:
    """The parameter (dotted name) of a validated schema instance with the largest magnitude."""
    best = ("", 0.0)
    for info in describe(params):
        values = info.default if isinstance(info.default, tuple) else (info.default,)
        for v in values:
            if isinstance(v, float) and abs(v) > abs(best[1]):
                best = (f"law.{info.name}", v)
    return best


def _without_events(flat: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in flat.items() if not k.startswith(EVENTS)}


def _events(scenario: Scenario, run_flat: dict[str, Any], period_s: float
            ) -> tuple[tuple[str, ScheduledChange], ...]:
    """``robotctl.events.<name>.{node, t_s, set.<key>}``, each checked: a live key of a node
    the scenario has, at a sample time, and the scenario valid with it (cumulatively)."""
    per_node: dict[str, dict[str, Any]] = {}
    for key, value in run_flat.items():
        if not key.startswith(EVENTS):
            continue
        name = key[len(EVENTS):].partition(".")[0]
        node = run_flat.get(f"{EVENTS}{name}.node")
        hosts = [n for n in (PLANT_NODE, CONTROLLER_NODE, OBSERVER_NODE) if n in scenario.nodes]
        if node not in hosts:
            raise ParameterError(f"{RUN_NODE}.{EVENTS}{name}.node", f"the node the change is "
                                 f"for, one of {', '.join(hosts)} (got {node!r})")
        if not key.endswith(".node"):
            per_node.setdefault(node, {})[key] = value
    found: list[tuple[str, ScheduledChange]] = []
    for node in (PLANT_NODE, CONTROLLER_NODE, OBSERVER_NODE):   # a node section's own
        if node in scenario.nodes:
            found += [(node, e) for e in split_schedule(scenario.nodes[node], node)[1]]
    names = [e.name for _, e in found]
    for node, flat in per_node.items():
        try:
            found += [(node, e) for e in split_schedule(flat, node)[1]]
        except ParameterError as err:
            raise err.under(f"{RUN_NODE}.") from None
    names += [e.name for _, e in found[len(names):]]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ParameterError(f"{RUN_NODE}.{EVENTS}{repeated[0]}", "two events of this name (in "
                             "robotctl.events and a node's own events)")
    found.sort(key=lambda ne: (ne[1].t_s, ne[1].name))
    for i, (_, change) in enumerate(found):
        where = f"{RUN_NODE}.{EVENTS}{change.name}"
        try:
            change.sample(period_s)
            scenario.changed(found[:i + 1])
        except ParameterError as err:
            raise ParameterError(f"{where}.set" if "t_s" not in err.key else f"{where}.t_s",
                                 str(err)) from None
    return tuple(found)


def _check_telemetry(sim: SimulatorParams, loop: ControlLoop, run: RunParams) -> None:
    """In realtime the controller's inputs are published every sample."""
    t = sim.telemetry
    if "wrench" in loop.law.reads and t.wrench_every != 1:
        raise ParameterError(f"{PLANT_NODE}.telemetry.wrench_every", f"{t.wrench_every}, but "
                             f"law '{loop.law.kind}' reads the wrench every sample: set 1")
    if run.controller_input == "ground_truth/joint_states" and t.truth_every != 1:
        raise ParameterError(f"{PLANT_NODE}.telemetry.truth_every", f"{t.truth_every}, but "
                             f"the controller reads ground_truth/joint_states every sample: "
                             f"set 1")


def _check_wiring(scenario: Scenario, sim: SimulatorParams, plant: Plant,
                  loop: ControlLoop) -> None:
    """The controller's input topic exists and carries what the law needs; the observer reads
    joints the plant publishes; a barrier law's bound holds at t = 0."""
    source = scenario.run.controller_input
    key = f"{RUN_NODE}.controller_input"
    observer = scenario.observer()
    if source == "observer/joint_states" and observer is None:
        raise ParameterError(key, f"'{source}' needs an '{OBSERVER_NODE}' node section")
    x0 = plant.initial_state()
    truth = plant.ground_truth(x0)[0]
    untracked = [c for c in loop.reference_names if c not in truth]
    if untracked:
        raise ParameterError(f"{CONTROLLER_NODE}.reference.kind", f"'{loop.reference.kind}' "
                             f"gives {untracked}, which plant '{plant.kind}' does not report "
                             f"(its ground truth has {list(truth)})")
    if source == "joint_states" and plant.measure(x0)[1] is None:
        raise ParameterError(key, f"plant '{plant.kind}' measures no velocities, so "
                             f"joint_states has none: read 'observer/joint_states' (or "
                             f"'ground_truth/joint_states' for true rates)")
    if observer is not None:
        missing = [j for j in observer.joint_names if j not in plant.joint_names]
        if missing:
            raise ParameterError(f"{OBSERVER_NODE}.joint_names", f"{missing} not published "
                                 f"by the plant (it has {list(plant.joint_names)})")
        unseen = [j for j in loop.joint_names if j not in observer.joint_names]
        if source == "observer/joint_states" and unseen:
            raise ParameterError(f"{OBSERVER_NODE}.joint_names", f"the controller reads "
                                 f"{unseen} from the observer, which does not estimate them")
    q0, dq0 = plant.measure(x0)
    try:
        loop.law.check_start(q0, loop.reference.sample(0.0))
    except ParameterError as err:
        raise err.under(f"{CONTROLLER_NODE}.") from None
    _check_first_command(sim, loop, plant, x0, q0, dq0)


def _check_first_command(sim_params: SimulatorParams, loop: ControlLoop, plant: Plant, x0, q0,
                         dq0) -> None:
    """The controller's first sample from the plant's start: a start beyond the soft limits, a
    command cut to ``limits.effort`` (gains the actuators cannot follow at the initial error),
    a command no float can hold (values so large the law's arithmetic overflows), or one that
    throws the plant out of the finite range within its first period, is an error naming what
    made the run meaningless, not a diverged plant later."""
    dq = dq0 if dq0 is not None else np.zeros_like(q0)
    effort = plant.measured_effort(x0, np.zeros(plant.n))
    try:
        with np.errstate(all="ignore"):
            out = loop.step(0.0, q0, dq, effort, plant.wrench(0.0, x0))
        u = out.u
    except LimitExceeded as err:
        raise ParameterError(f"{CONTROLLER_NODE}.limits", f"the plant starts beyond them: "
                             f"{err}") from None
    except (ControlLawError, ArithmeticError, ValueError):
        return          # (a law undefined at the start says so itself: check_start)
    finally:
        loop.reset()
    limit = np.array(loop.params.limits.effort or np.inf)
    if loop.params.limits.limits_command and out.signals[-1] > 0 and \
            (np.abs(u) >= limit).any():        # (cut to the effort limit, not the rate's)
        name, value = largest_value(loop.law.params)
        raise ParameterError(f"{CONTROLLER_NODE}.{name}", f"the first command, at the "
                             f"initial error, is cut to limits.effort "
                             f"{list(loop.params.limits.effort)}: {np.round(u, 6).tolist()} "
                             f"(the law's largest value: {name} = {value:g}); lower the gains, "
                             f"set approach_s, or check limits.effort holds the arm")
    problem = None
    if not np.isfinite(u).all():
        problem = "is not finite"
    else:
        try:
            Simulator(plant, sim_params).advance(np.asarray(u))
        except PlantDiverged:
            problem = "throws the plant out of its finite range within one period"
        except ArithmeticError as err:     # (a singular mass matrix: values, not the law)
            raise ParameterError(f"{PLANT_NODE}.plant.model", f"the plant cannot be integrated "
                                 f"from its start ({type(err).__name__}: {err}): a singular "
                                 f"mass matrix? check its masses and lengths") from None
    if problem is not None:
        name, value = largest_value(loop.law.params)
        raise ParameterError(f"{CONTROLLER_NODE}.law", f"the first command from the plant's "
                             f"start {np.asarray(u).tolist()} {problem}: a value too large "
                             f"for the law (the largest: {name} = {value:g})")
