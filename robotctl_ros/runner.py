"""The offline closed-loop runner: the compiled loop, or the nodes' per-sample steps joined in a
plain loop (no ROS)."""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from plant_sim.faults import REALTIME_ONLY
from plant_sim.simulator import Simulator, check_command
from robotctl_ros.bag import cdr
from robotctl_ros.bag.contract import NODE_ONLY_TOPICS, TRAJECTORY_TOPIC, bag_topic
from robotctl_ros.bag.from_rows import write_rows
from robotctl_ros.bag.offline import OfflineBag
from robotctl_ros.bag.sample import plant_topics
from robotctl_ros.bag.writer import BagWriter
from robotctl_ros.compiled import CompiledLoop, unsupported
from robotctl_ros.control.base import ControlLawError
from robotctl_ros.control.limits import LimitExceeded, beyond_message
from robotctl_ros.errors import RobotctlError
from robotctl_ros.kernels.bind import interpreting
from robotctl_ros.kernels.cdr import ReadStatus, read_command
from robotctl_ros.kernels.loop import LoopStatus
from robotctl_ros.kernels.steps import (
    CLOCK,
    COMMAND,
    JOINT_STATES,
    OUTPUTS,
    REFERENCE,
    SIGNALS,
    TELEMETRY_EVERY,
    TRUTH,
    WRENCH,
    Answer,
)
from robotctl_ros.params import ParameterError
from robotctl_ros.record import RecordBuilder, RunRecord
from robotctl_ros.retune import Schedule
from robotctl_ros.sampling import seconds
from robotctl_ros.scenario import RunParts, Scenario
from robotctl_ros.visual.markers import RobotScene

#: samples between two flushes of the offline bag (a few hundred kB of messages)
FLUSH_EVERY = 256


class RunTimeout(RobotctlError, RuntimeError):
    """A lockstep run did not complete within its wall-clock deadline."""


class RunFailed(RobotctlError, RuntimeError):
    """A lockstep run stopped on an error (the plant's state diverged)."""


#: the longest run stepped per sample, interpreted, while its compiled loop compiles in the
#: background (:func:`simulate`'s ``meanwhile``): 150-250 µs a sample interpreted here
#: (SCARA, Panda, 1 kHz; the flexible link at 10 kHz 1.5 s a simulated second), against the
#: 6-15 s a closed loop takes to compile (docs/benchmarks.md, the inner loop)
INTERPRETED_SAMPLES = 20_000


def simulate(scenario: Scenario, duration_s: float | None = None,
             progress: Callable[[int, int], None] | None = None,
             bag: BagWriter | None = None, per_sample: bool = False,
             meanwhile: Callable[[], str] | None = None,
             say: Callable[[str], None] | None = None) -> RunRecord:
    """Run the scenario offline for ``duration_s`` (default: the scenario's) and record it.

    Where the scenario's plant, law and reference have kernels (:mod:`robotctl_ros.compiled`),
    the whole loop runs as one compiled call and the bag is written afterwards from its
    arrays; else (or ``per_sample=True``) sample by sample, the nodes' own steps joined
    without DDS (:class:`OfflineGraph`): the plant's tick, the observer's estimate, the
    controller's answer to the message it reads, the plant's reading of the command. Both give
    the same record bit for bit; with ``bag``, every sample's contract messages as the nodes
    publish them.

    ``meanwhile`` (given: the run does not wait for compiled families): where the compiled
    loop is not in the kernel cache and the run is at most :data:`INTERPRETED_SAMPLES` long,
    ``meanwhile()`` is called (it starts the loop's compile elsewhere, for the next run; it
    returns what it did) and this run steps per sample with its families interpreted
    (:func:`~robotctl_ros.kernels.bind.interpreting`: the same kernels, the same numbers); a
    run as short that has no compiled loop (events, listed trajectories) steps interpreted as
    well, rather than compile the nodes' families for it. ``say``: told which way the run
    goes.
    """
    say = say or (lambda _text: None)
    parts = scenario.build()
    why = None if per_sample else unsupported(scenario, parts)
    short = meanwhile is not None and scenario.samples(duration_s) <= INTERPRETED_SAMPLES
    if why is not None and short:        # (no compiled loop to start; no per-sample families
        say(f"the closed loop per sample, interpreted: {why}")  # compiled for one short run)
        with interpreting():
            return _per_sample(scenario, scenario.build(), duration_s, progress, bag)
    if per_sample or why is not None:
        say("the closed loop per sample" + (f": {why}" if why else ""))
        return _per_sample(scenario, parts, duration_s, progress, bag)
    loop = CompiledLoop(scenario, parts)
    if not short or loop.cached():
        say("the closed loop compiled")
        return simulate_compiled(scenario, duration_s, progress, bag, parts, loop)
    say(f"the closed loop per sample, interpreted (its compiled loop is not in the kernel "
        f"cache: {meanwhile()})")
    with interpreting():
        return _per_sample(scenario, scenario.build(), duration_s, progress, bag)


def _per_sample(scenario: Scenario, parts: RunParts, duration_s: float | None, progress,
                bag: BagWriter | None) -> RunRecord:
    sim_params = parts.sim
    for key in REALTIME_ONLY:
        if getattr(sim_params.faults, key):
            raise ParameterError(f"plant_sim.faults.{key}", "an offline run has no messages to "
                                 "drop, delay or lose: run it with robotctl run --mode realtime")
    return OfflineGraph(scenario, parts, bag).run(scenario.samples(duration_s), progress)


class OfflineGraph:
    """The lockstep graph's nodes as their steps, joined without DDS: per sample k, in the
    order the nodes react to each other, the plant's tick (the period ending at k with the
    command held, then sample k's messages), the observer's estimate from joint_states, the
    controller's answer to the message it reads (``robotctl.controller_input``), the plant's
    reading of the command; the messages written to the bag as published."""

    def __init__(self, scenario: Scenario, parts: RunParts, bag: BagWriter | None):
        sim_params, plant, loop, observer = parts
        self.scenario, self.parts = scenario, parts
        self.sim, self.loop, self.observer = Simulator(plant, sim_params), loop, observer
        self.step = loop.stepper
        self.step.proto[TELEMETRY_EVERY] = 1     # (offline: every sample's telemetry)
        self.source = scenario.run.controller_input
        self.topic = f"commands/{plant.input_kind}"
        self.u = np.zeros(plant.n)
        self.label = np.frombuffer(cdr.joint_label(plant.joint_names).encode(), np.uint8)
        #: |u_i| the offline wire takes: any on a driven coordinate, 0 on an undriven one (the
        #: plant node's bound on outside commands, Simulator.bound, is not the offline run's)
        self.undriven = np.where(plant.actuated, np.inf, 0.0)
        self._one = np.zeros(1)
        if observer is not None:  # (the controller's joints are the plant's, in order)
            self.obs_idx = [plant.joint_names.index(j) for j in observer.joint_names]
            self.est_idx = [observer.joint_names.index(j) for j in loop.joint_names]
        self.dq_est = None
        self.bag = bag
        offline = [t for t in scenario.topics(parts=parts) if t not in NODE_ONLY_TOPICS]
        self.sink = (OfflineBag(bag, self.topic, offline, loop.joint_names)
                     if bag is not None else None)
        self.scene = (RobotScene(plant, sim_params.markers, self.sim.period_ns)
                      if bag is not None else None)
        self.schedule = Schedule([e for _, e in scenario.events], sim_params.period_s)
        self.applied: list = []

    def run(self, n: int, progress) -> RunRecord:
        plant, loop = self.sim.plant, self.loop
        truth = plant.joint_names + plant.truth_labels   # has the reference's coordinates
        self.tracked = [truth.index(c) for c in loop.reference_names]
        rec = RecordBuilder(loop.reference_names, self.parts.sim.period_s, loop.signal_labels,
                            n, plant.output_labels, self.observer is not None,
                            plant.joint_names)
        every = max(1, n // 20)
        for k in range(n):
            self.sample(k, rec)
            if self.bag is not None and (k + 1) % FLUSH_EVERY == 0:
                self.bag.flush()     # bounded chunks on disk: a killed run leaves a bag
            if progress is not None and (k + 1) % every == 0:
                progress(k + 1, n)
        self.sim.advance(self.u)     # (the last command's period: a diverging plant says so)
        return rec.build()

    def sample(self, k: int, rec: RecordBuilder) -> None:
        sim = self.sim
        t_ns = k * sim.period_ns
        due = self.schedule.due(k)
        if due:                  # (the period before k on the values before k)
            if k:
                sim.advance(self.u)
            self._events(due, t_ns)
            sim.tick(t_ns, None)
        else:
            sim.tick(t_ns, self.u if k else None)
        outbox, s = sim.step.outbox, sim.step.s
        self._write(t_ns, [(bag_topic(t), outbox.view(m)) for t, m in self._plant_messages()])
        observed = self._observe(t_ns, s) if self.observer is not None else None
        raw = {"joint_states": outbox.view(JOINT_STATES), "observer/joint_states": observed,
               "ground_truth/joint_states": outbox.view(TRUTH)}[self.source]
        self.step.s["wrench"][:] = s["wrench"]     # (the wrench topic's, of the same stamp)
        self._answer(raw, t_ns)
        c = self.step.outbox
        self._write(t_ns, [(bag_topic(self.topic), c.view(COMMAND)),
                           ("/reference", c.view(REFERENCE)),
                           ("/controller/state", c.view(SIGNALS))])
        self._trajectories(k, t_ns)
        self._markers(k, t_ns)
        q_true = np.concatenate([s["q_true"], s["truth_q"]])
        dq_true = np.concatenate([s["dq_true"], s["truth_dq"]])
        u = self.step.s["u"]
        rec.add(seconds(t_ns), q_true[self.tracked], dq_true[self.tracked], u.copy(),
                self.step.s["qd"].copy(), self.step.s["dqd"].copy(),
                self.step.s["signals"].copy(), s["outputs"].copy(), self.dq_est)
        self._command(c.view(COMMAND), u)

    def _plant_messages(self):
        """(topic, outbox index) of the plant's messages of a sample, in the order the plant
        node publishes them (:func:`robotctl_ros.bag.sample.plant_topics`)."""
        index = {"joint_states": JOINT_STATES, "wrench": WRENCH,
                 "ground_truth/joint_states": TRUTH, "plant/outputs": OUTPUTS, "/clock": CLOCK}
        return [(t, index[t]) for t in plant_topics(self.sim.plant)]

    def _events(self, due: list, t_ns: int) -> None:
        """Scheduled changes due at sample time ``t_ns``: swapped in before anything of the
        sample is measured."""
        events = self.scenario.events
        self.applied += [(node, e) for node, e in events if e in due]
        variant = self.scenario.changed(self.applied)
        self.sim.adopt(variant.plant()[1])
        self.loop.adopt(variant.controller())
        if self.observer is not None:
            self.observer.adopt(variant.observer())
        if self.sink is not None:
            for node, e in events:
                if e in due:
                    self.sink.parameter_change(t_ns, node, e.values)

    def _trajectories(self, k: int, t_ns: int) -> None:
        """The listed trajectories due at the next sample, taken behind this one (as the
        controller node takes them), each recorded as taken."""
        follower = self.loop.trajectory
        if follower is None or not follower.due(k + 1):
            return
        taken = follower.take(t_ns + self.sim.period_ns, 0)
        if taken.refused:
            raise RunFailed(f"offline run: a listed trajectory refused at {t_ns * 1e-9:.6f} s: "
                            f"{taken.refused[0]}")
        self._write(t_ns, [(bag_topic(TRAJECTORY_TOPIC), msg.to_cdr()) for msg in taken.taken])

    def _observe(self, t_ns: int, s) -> np.ndarray:
        """The observer node's sample: its estimate and observer/joint_states."""
        obs, i = self.observer, self.obs_idx
        q, effort = s["q_meas"][i], s["effort"][i]
        x_hat = obs.step(t_ns, q, effort[0])
        dq_obs = x_hat[obs.n:]
        self.dq_est = dq_obs[self.est_idx]
        data = cdr.joint_state(t_ns, obs.joint_names, q, dq_obs, effort)
        self._write(t_ns, [("/observer/joint_states", data)])
        return np.frombuffer(data, np.uint8)

    def _answer(self, raw: np.ndarray, t_ns: int) -> None:
        """The controller's answer (its step on the message's bytes), or the error the node
        would refuse it with, raised."""
        step = self.step
        status = step.answer(raw, t_ns, 1)
        if status == Answer.NEW_NAMES:
            step.map_names(raw, cdr.joint_state_names(raw))
            status = step.answer(raw, t_ns, 1)
        if status == Answer.ANSWERED:
            return
        loop, s = self.loop, step.s
        if status == Answer.BEYOND_LIMITS:
            raise LimitExceeded(beyond_message(int(step.law_status[0]), s["q_meas"],
                                               s["dq_meas"], loop.pc, loop.joint_names))
        if status == Answer.LAW_REFUSED:
            raise ControlLawError(step.failure(status))
        if status == Answer.NON_FINITE_COMMAND:
            check_command(s["u"], self.sim.plant.joint_names, self.topic,
                          self.sim.plant.actuated)
        raise RunFailed(f"offline run: the controller refused sample {t_ns * 1e-9:.6f} s "
                        f"({Answer(status).name})")

    def _command(self, raw: np.ndarray, u: np.ndarray) -> None:
        """The plant's reading of the command (its joints, in order, finite)."""
        plant = self.sim.plant
        if read_command(raw, self.label, self.undriven, self.u, self._one,
                        self._one.view(np.uint8)) != ReadStatus.OK:
            self.u[:] = check_command(u, plant.joint_names, self.topic, plant.actuated)

    def _markers(self, k: int, t_ns: int) -> None:
        if self.sink is None or not self.scene.due(k):
            return
        sim, loop = self.sim, self.loop
        plant = sim.plant
        self.sink.markers(t_ns, self.scene.frame(t_ns, sim.x[:plant.n].copy(),
                                                 sim.step.s["wrench"].copy(),
                                                 (loop.reference_names,
                                                  self.step.s["qd"].copy())))

    def _write(self, t_ns: int, messages) -> None:
        if self.bag is not None:
            for topic, data in messages:
                self.bag.write(topic, t_ns, data)


def simulate_compiled(scenario: Scenario, duration_s: float | None = None,
                      progress: Callable[[int, int], None] | None = None,
                      bag: BagWriter | None = None, parts: RunParts | None = None,
                      loop: CompiledLoop | None = None) -> RunRecord:
    """:func:`simulate` as one compiled call; the bag (if any) written from the record rows.
    A failed run writes the samples it completed and raises as the per-sample loop does.
    ``parts``, ``loop``: the scenario's, if built already."""
    loop = loop or CompiledLoop(scenario, parts)
    n = scenario.samples(duration_s)
    rec, done, status = loop.run_rows(n)
    if bag is not None:
        write_rows(bag, loop, rec[:done + (status == LoopStatus.DIVERGED)])
    loop.check(rec, done, status)
    if progress is not None:
        progress(n, n)
    return loop.record(rec)
