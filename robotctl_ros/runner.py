"""The offline closed-loop runner: the same plant, integrator and ControlLoop objects as the ROS
nodes, stepped in a plain loop (no ROS)."""
from __future__ import annotations

from collections.abc import Callable

from plant_sim.simulator import Simulator, check_command, n_samples, seconds
from robotctl_ros.bag.offline import OfflineBag
from robotctl_ros.bag.writer import BagWriter
from robotctl_ros.record import RecordBuilder, RunRecord
from robotctl_ros.scenario import Scenario


def simulate(scenario: Scenario, duration_s: float | None = None,
             progress: Callable[[int, int], None] | None = None,
             bag: BagWriter | None = None) -> RunRecord:
    """Run the scenario offline for ``duration_s`` (default: the scenario's) and record it.

    Per sample k: measure x_k, step the controller at t_k, check the command exactly as the plant
    node does, record, integrate to x_{k+1}. With ``bag``, every sample's contract messages are
    also written to it, as the nodes would publish them.
    """
    sim_params, plant = scenario.plant()
    loop = scenario.controller()
    sim = Simulator(plant, sim_params)
    n = n_samples(duration_s or scenario.run.duration_s, sim_params.period_s)
    topic = f"commands/{plant.input_kind}"
    idx = [plant.joint_names.index(j) for j in loop.joint_names]
    rec = RecordBuilder(loop.joint_names, sim_params.period_s, loop.signal_labels, n)
    sink = OfflineBag(bag, topic) if bag is not None else None
    every = max(1, n // 20)
    for k in range(n):
        t = seconds(sim.t_ns)
        if sink is not None:
            sink.plant_sample(sim.t_ns, plant, sim.x, sim.u_applied)
        q, dq = plant.measure(sim.x)
        q, dq = q[idx], dq[idx]
        out = loop.step(t, q, dq)
        u = check_command(out.u, loop.joint_names, topic)
        if sink is not None:
            sink.controller_sample(sim.t_ns, loop.joint_names, loop.signal_labels, out)
        rec.add(t, q, dq, u, out.desired.q, out.desired.dq, out.signals)
        sim.advance(u)
        if progress is not None and (k + 1) % every == 0:
            progress(k + 1, n)
    return rec.build()
