"""The offline closed-loop runner: the same plant, integrator, observer and ControlLoop objects as
the ROS nodes, stepped in a plain loop (no ROS)."""
from __future__ import annotations

from collections.abc import Callable

from plant_sim.faults import REALTIME_ONLY
from plant_sim.simulator import Simulator, check_command
from robotctl_ros.bag.contract import NODE_ONLY_TOPICS
from robotctl_ros.bag.from_rows import write_rows
from robotctl_ros.bag.offline import OfflineBag
from robotctl_ros.bag.writer import BagWriter
from robotctl_ros.compiled import CompiledLoop, unsupported
from robotctl_ros.kernels.loop import LoopStatus
from robotctl_ros.params import ParameterError
from robotctl_ros.record import RecordBuilder, RunRecord
from robotctl_ros.retune import Schedule
from robotctl_ros.sampling import seconds
from robotctl_ros.scenario import RunParts, Scenario
from robotctl_ros.visual.markers import RobotScene

#: samples between two flushes of the offline bag (a few hundred kB of messages)
FLUSH_EVERY = 256


class RunTimeout(RuntimeError):
    """A lockstep run did not complete within its wall-clock deadline."""


class RunFailed(RuntimeError):
    """A lockstep run stopped on an error (the plant's state diverged)."""


def simulate(scenario: Scenario, duration_s: float | None = None,
             progress: Callable[[int, int], None] | None = None,
             bag: BagWriter | None = None, per_sample: bool = False) -> RunRecord:
    """Run the scenario offline for ``duration_s`` (default: the scenario's) and record it.

    Per sample k, in the order the nodes react to each other: the plant measures x_k; the
    observer (if any) updates its estimate from the positions and the torque applied since
    k-1; the controller steps at t_k on its input topic (``robotctl.controller_input``); the
    command is checked exactly as the plant node checks it; the plant integrates to x_{k+1}.
    With ``bag``, every sample's contract messages are also written to it, as the nodes would
    publish them.

    Where the scenario's plant, law and reference have kernels (:mod:`robotctl_ros.compiled`),
    the whole loop runs as one compiled call (bit-identical) and the bag is written afterwards
    from its arrays; ``per_sample=True`` forces the loop below.
    """
    parts = scenario.build()
    if not per_sample and unsupported(scenario, parts) is None:
        return simulate_compiled(scenario, duration_s, progress, bag, parts)
    sim_params, plant, loop, observer = parts
    law = loop.law
    source = scenario.run.controller_input
    for key in REALTIME_ONLY:
        if getattr(sim_params.faults, key):
            raise ParameterError(f"plant_sim.faults.{key}", "an offline run has no messages to "
                                 "drop, delay or lose: run it with robotctl run --mode realtime")
    sim = Simulator(plant, sim_params)
    n = scenario.samples(duration_s)
    topic = f"commands/{plant.input_kind}"
    if observer is not None:  # (the controller's joints are the plant's, in order)
        obs_idx = [plant.joint_names.index(j) for j in observer.joint_names]
        est_idx = [observer.joint_names.index(j) for j in loop.joint_names]
    truth_names = plant.ground_truth(sim.x)[0]  # has the reference's coordinates (validated)
    tracked = [truth_names.index(c) for c in loop.reference_names]
    rec = RecordBuilder(loop.reference_names, sim_params.period_s, loop.signal_labels, n,
                        plant.output_labels, observer is not None, plant.joint_names)
    # (no /diagnostics nor /parameter_events offline: they are the running nodes' own)
    offline_topics = [t for t in scenario.topics(parts=parts) if t not in NODE_ONLY_TOPICS]
    sink = OfflineBag(bag, topic, offline_topics, loop.joint_names) if bag is not None else None
    scene = RobotScene(plant, sim_params.markers, sim.period_ns) if sink is not None else None
    every = max(1, n // 20)
    dq_est = None
    schedule = Schedule([e for _, e in scenario.events], sim_params.period_s)
    applied: list = []
    for k in range(n):
        t = seconds(sim.t_ns)
        due = schedule.due(k)
        if due:         # scheduled changes: swapped in before anything of sample k
            applied += [(node, e) for node, e in scenario.events if e in due]
            variant = scenario.changed(applied)
            sim.adopt(variant.plant()[1])
            plant = sim.plant
            loop.adopt(variant.controller())
            if observer is not None:
                observer.adopt(variant.observer())
            if sink is not None:
                for node, e in scenario.events:
                    if e in due:
                        sink.parameter_change(sim.t_ns, node, e.values)
        q, dq = sim.measure()
        if sink is not None:
            sink.plant_sample(sim.t_ns, plant, sim.x, sim.u_applied, q, dq, sim.work)
        _, q_true, dq_true = plant.ground_truth(sim.x, sim.work)
        effort = (plant.measured_effort(sim.x, sim.u_applied)
                  if observer is not None or "effort" in law.reads else None)
        if observer is not None:
            x_hat = observer.step(sim.t_ns, q[obs_idx], effort[obs_idx[0]])
            dq_obs = x_hat[observer.n:]
            dq_est = dq_obs[est_idx]
            if sink is not None:
                sink.observer_sample(sim.t_ns, observer.joint_names, q[obs_idx], dq_obs,
                                     effort[obs_idx])
        if source == "ground_truth/joint_states":
            q, dq = q_true[:plant.n], dq_true[:plant.n]
        elif source == "observer/joint_states":
            dq = dq_est
        wrench = plant.wrench(t, sim.x, sim.work) if "wrench" in law.reads else None
        out = loop.step(t, q, dq, effort, wrench)
        u = check_command(out.u, plant.joint_names, topic, plant.actuated)
        if sink is not None:
            sink.controller_sample(sim.t_ns, loop.reference_names, loop.signal_labels, out)
            if scene.due(k):
                sink.markers(sim.t_ns, scene.frame(sim.t_ns, sim.x[:plant.n],
                                                   plant.wrench(t, sim.x, sim.work),
                                                   (loop.reference_names, out.desired.q)))
        rec.add(t, q_true[tracked], dq_true[tracked], u, out.desired.q, out.desired.dq,
                out.signals, plant.outputs(t, sim.x, sim.work), dq_est)
        sim.advance(u)
        if bag is not None and (k + 1) % FLUSH_EVERY == 0:
            bag.flush()         # bounded chunks on disk: a killed run leaves a recoverable bag
        if progress is not None and (k + 1) % every == 0:
            progress(k + 1, n)
    return rec.build()


def simulate_compiled(scenario: Scenario, duration_s: float | None = None,
                      progress: Callable[[int, int], None] | None = None,
                      bag: BagWriter | None = None, parts: RunParts | None = None
                      ) -> RunRecord:
    """:func:`simulate` as one compiled call; the bag (if any) written from the record rows.
    A failed run writes the samples it completed and raises as the per-sample loop does.
    ``parts``: the scenario's, if built already."""
    loop = CompiledLoop(scenario, parts)
    n = scenario.samples(duration_s)
    rec, done, status = loop.run_rows(n)
    if bag is not None:
        write_rows(bag, loop, rec[:done + (status == LoopStatus.DIVERGED)])
    loop.check(rec, done, status)
    if progress is not None:
        progress(n, n)
    return loop.record(rec)
