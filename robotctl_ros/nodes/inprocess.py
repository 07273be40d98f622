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


def _ros_args(scenario: Scenario, bag: Path, n: int, live_port: int | None) -> list[str]:
    """The nodes' ``--ros-args``: the scenario's params file (written beside the bag) and the
    run's own settings."""
    period_s = scenario.plant()[0].period_s
    params_file = scenario.write_params_file(bag.parent / "params.yaml")
    args = ["--ros-args", "--params-file", str(params_file),
            "-p", f"plant_sim:duration_s:={n * period_s!r}",
            "-p", "plant_sim:autostart:=false", "-p", "plant_sim:mode:=lockstep",
            "-p", f"recorder:output:={bag}",
            "-p", f"recorder:topics:={scenario.topics()!r}",
            "-p", f"live_view:topics:={scenario.topics()!r}"]
    return args + (["-p", f"live_view:port:={live_port}"] if live_port is not None else [])


class _LockstepRun:
    """The nodes of one lockstep run in one executor, spun until each phase is reached."""

    def __init__(self, scenario: Scenario, context, timeout_s: float, live_port: int | None):
        self.executor, self.handover, self.nodes = make_executor(context), Handover(), []
        self.timeout_s, self.deadline = timeout_s, time.monotonic() + timeout_s
        self.plant = self._add(PlantNode(context=context, handover=self.handover))
        remap = scenario.controller_remaps()
        self.controller = self._add(ControllerNode(
            context=context, handover=self.handover,
            cli_args=["--ros-args", *remap] if remap else None))
        if scenario.observer() is not None:
            self._add(ObserverNode(context=context, handover=self.handover))
        self.recorder = self._add(RecorderNode(context=context, handover=self.handover))
        if live_port is not None:
            from robotctl_ros.nodes.live_node import LiveViewNode  # (foxglove-sdk: optional)
            self._add(LiveViewNode(context=context))

    def _add(self, node):
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin_until(self, cond: Callable[[], bool], what: str) -> None:
        plant, controller = self.plant, self.controller
        while not cond():
            if plant.failure:
                raise RunFailed(f"lockstep run: {plant.failure}")
            if controller.limit_stop:
                raise RunFailed(f"lockstep run: the controller stopped: "
                                f"{controller.limit_stop}")
            if time.monotonic() > self.deadline:
                raise RunTimeout(
                    f"lockstep run: {what} not reached within {self.timeout_s:.1f} s (plant at "
                    f"sample {plant.sim.k}/{plant.n_total}; plant rejections: "
                    f"{plant.commands.rejected} {plant.commands.last_rejection!r}; controller "
                    f"rejections: {controller.rejected} {controller.last_rejection!r}; "
                    f"recorded {self.recorder.counts})")
            self.executor.spin_once(timeout_sec=0.05)

    def samples(self, n: int, progress: Callable[[int, int], None] | None) -> None:
        """Discovery, then the n samples (progress every twentieth)."""
        self.spin_until(lambda: self.recorder.connected() and matched(self.nodes), "discovery")
        self.handover.refresh()
        gc.freeze()      # (what exists now is never scanned again: no long collections)
        plant = self.plant
        plant.start()
        every = max(1, n // 20)
        while not plant.done:
            target = min(n, plant.sim.k + every)
            self.spin_until(lambda t=target: plant.sim.k >= t, f"sample {target}")
            if progress is not None:
                progress(plant.sim.k, n)

    def drain(self, n: int) -> None:
        """Until the recorder has every sample's messages, the markers' frames and each
        loop's final statistics."""
        controller, recorder = self.controller, self.recorder
        every = controller.loop.params.telemetry_every
        wanted = {controller.pub_command.topic_name: n,
                  controller.pub_reference.topic_name: -(-n // every),
                  controller.pub_signals.topic_name: -(-n // every)}
        self.spin_until(lambda: all(recorder.counts[t] >= c for t, c in wanted.items()),
                        "all samples recorded")
        markers = self.plant.markers
        if markers.enabled:
            if markers.frames.pending and markers.frames.sample % every:
                markers.flush()          # (its sample's reference is never published)
            frames = len(range(0, n, markers.scene.every))
            self.spin_until(lambda: recorder.counts.get("/robot_markers", 0) >= frames,
                            "all robot_markers frames recorded")
        before = recorder.counts["/diagnostics"]
        loops = [node for node in self.nodes if hasattr(node, "diagnostics")]
        for node in loops:  # each loop's final statistics, whatever the timer has sent
            node.diagnostics.publish()
        self.spin_until(lambda: recorder.counts["/diagnostics"] >= before + len(loops),
                        "final loop statistics recorded")
        recorder.close()

    def close(self) -> None:
        self.executor.shutdown()
        for node in self.nodes:
            node.destroy_node()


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
    n = scenario.samples(duration_s)
    timeout = timeout_s if timeout_s is not None else 30.0 + 2e-3 * n
    context = rclpy.Context()
    rclpy.init(context=context, args=_ros_args(scenario, Path(bag).resolve(), n, live_port))
    run = None
    try:
        run = _LockstepRun(scenario, context, timeout, live_port)
        run.samples(n, progress)
        run.drain(n)
        return Path(bag)
    finally:
        gc.unfreeze()
        if run is not None:
            run.close()
        rclpy.try_shutdown(context=context)
