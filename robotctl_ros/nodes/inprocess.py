"""``robotctl run``: plant, (observer,) controller and recorder nodes spun in one process,
lockstep.

The nodes get exactly what ``ros2 run`` gives them (``--ros-args --params-file``: the scenario's
parameters, overrides included, written to ``params.yaml`` next to the bag; the controller its
``-r joint_states:=...`` remap), joined by a handover (:mod:`robotctl_ros.nodes.handover`:
the telemetry goes to the recorder in the publishing call, the control path over DDS); the
recorder writes the run's bag, which :func:`robotctl_ros.bag.reader.record_from_bag` reads
into the same :class:`~robotctl_ros.record.RunRecord` the offline runner produces, so the two
can be compared sample for sample.
"""
from __future__ import annotations

import gc
import time
from collections.abc import Callable
from pathlib import Path

import rclpy
from rclpy.node import Node

from robotctl_ros.nodes.controller_node import ControllerNode
from robotctl_ros.nodes.handover import Handover
from robotctl_ros.nodes.observer_node import ObserverNode
from robotctl_ros.nodes.plant_node import PlantNode
from robotctl_ros.nodes.recorder_node import RecorderNode
from robotctl_ros.nodes.spin import make_executor
from robotctl_ros.runner import RunFailed, RunTimeout
from robotctl_ros.scenario import Scenario


def matched(nodes: list[Node]) -> bool:
    """Every publisher of these nodes is matched to every subscription of these nodes on its
    topic (discovery is complete for the in-process graph)."""
    wanted: dict[str, int] = {}
    for node in nodes:
        for sub in node.subscriptions:
            wanted[sub.topic_name] = wanted.get(sub.topic_name, 0) + 1
    return all(pub.get_subscription_count() >= wanted.get(pub.topic_name, 0)
               for node in nodes for pub in node.publishers)


def run_lockstep(scenario: Scenario, bag: str | Path, duration_s: float | None = None,
                 timeout_s: float | None = None,
                 progress: Callable[[int, int], None] | None = None,
                 live_port: int | None = None) -> Path:
    """Run the scenario over ROS topics in lockstep into the bag ``bag``; its path (read it
    with :func:`robotctl_ros.bag.reader.record_from_bag`).

    Uses a private rclpy Context (domain from ROS_DOMAIN_ID). Raises :class:`RunTimeout` if
    discovery or the run exceed ``timeout_s`` of wall time (default: 30 s + 2 ms per sample).
    ``live_port``: also serve the run to Foxglove (the live view node) on that port.
    """
    sim_params, _ = scenario.plant()
    n = scenario.samples(duration_s)
    timeout = timeout_s if timeout_s is not None else 30.0 + 2e-3 * n
    params_file = scenario.write_params_file(Path(bag).resolve().parent / "params.yaml")
    args = ["--ros-args", "--params-file", str(params_file),
            "-p", f"plant_sim:duration_s:={n * sim_params.period_s!r}",
            "-p", "plant_sim:autostart:=false", "-p", "plant_sim:mode:=lockstep",
            "-p", f"recorder:output:={Path(bag).resolve()}",
            "-p", f"recorder:topics:={scenario.topics()!r}",
            "-p", f"live_view:topics:={scenario.topics()!r}"]
    if live_port is not None:
        args += ["-p", f"live_view:port:={live_port}"]
    context = rclpy.Context()
    rclpy.init(context=context, args=args)
    nodes: list[Node] = []
    executor = make_executor(context)
    handover = Handover()
    try:
        plant = PlantNode(context=context, handover=handover)
        remap = scenario.controller_remaps()
        controller = ControllerNode(context=context, handover=handover,
                                    cli_args=["--ros-args", *remap] if remap else None)
        nodes = [plant, controller]
        if scenario.observer() is not None:
            nodes.append(ObserverNode(context=context, handover=handover))
        recorder = RecorderNode(context=context, handover=handover)
        nodes.append(recorder)
        if live_port is not None:
            from robotctl_ros.nodes.live_node import LiveViewNode  # (foxglove-sdk: optional)
            nodes.append(LiveViewNode(context=context))
        for node in nodes:
            executor.add_node(node)
        deadline = time.monotonic() + timeout

        def spin_until(cond: Callable[[], bool], what: str) -> None:
            while not cond():
                if plant.failure:
                    raise RunFailed(f"lockstep run: {plant.failure}")
                if controller.limit_stop:
                    raise RunFailed(f"lockstep run: the controller stopped: "
                                    f"{controller.limit_stop}")
                if time.monotonic() > deadline:
                    raise RunTimeout(
                        f"lockstep run: {what} not reached within {timeout:.1f} s (plant at "
                        f"sample {plant.sim.k}/{n}; plant rejections: {plant.rejected} "
                        f"{plant.last_rejection!r}; controller rejections: "
                        f"{controller.rejected} {controller.last_rejection!r}; recorded "
                        f"{recorder.counts})")
                executor.spin_once(timeout_sec=0.05)

        spin_until(lambda: recorder.connected() and matched(nodes), "discovery")
        handover.refresh()
        gc.freeze()      # (what exists now is never scanned again: no long collections)
        plant.start()
        every = max(1, n // 20)
        while not plant.done:
            target = min(n, plant.sim.k + every)
            spin_until(lambda t=target: plant.sim.k >= t, f"sample {target}")
            if progress is not None:
                progress(plant.sim.k, n)
        every = controller.loop.params.telemetry_every
        wanted = {controller.pub_command.topic_name: n,
                  controller.pub_reference.topic_name: -(-n // every),
                  controller.pub_signals.topic_name: -(-n // every)}
        spin_until(lambda: all(recorder.counts[t] >= c for t, c in wanted.items()),
                   "all samples recorded")
        markers = plant.markers
        if markers.enabled:
            if markers.frames.pending and markers.frames.sample % every:
                markers.flush()          # (its sample's reference is never published)
            frames = len(range(0, n, markers.scene.every))
            spin_until(lambda: recorder.counts.get("/robot_markers", 0) >= frames,
                       "all robot_markers frames recorded")
        before = recorder.counts["/diagnostics"]
        loops = [node for node in nodes if hasattr(node, "diagnostics")]
        for node in loops:  # each loop's final statistics, whatever the timer has sent
            node.diagnostics.publish()
        spin_until(lambda: recorder.counts["/diagnostics"] >= before + len(loops),
                   "final loop statistics recorded")
        recorder.close()
        return Path(bag)
    finally:
        gc.unfreeze()
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
