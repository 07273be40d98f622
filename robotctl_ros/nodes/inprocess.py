"""``robotctl run``: plant and controller nodes spun in one process, lockstep, over real topics.

The nodes get exactly what ``ros2 run`` gives them (``--ros-args --params-file SCENARIO``); a
probe node subscribes to the contract topics and assembles the same :class:`RunRecord` the
offline runner produces, so the two can be compared sample for sample.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from plant_sim.node import PlantNode
from robotctl_ros.nodes.controller_node import ControllerNode
from robotctl_ros.nodes.conversions import QOS_DEPTH, JointStateReader
from robotctl_ros.nodes.spin import make_executor
from robotctl_ros.record import RecordBuilder, RunRecord
from robotctl_ros.runner import n_samples
from robotctl_ros.scenario import Scenario


class RunTimeout(RuntimeError):
    """A lockstep run did not complete within its wall-clock deadline."""


class ProbeNode(Node):
    """Subscribes to joint_states, the command, reference and controller/state; records them."""

    def __init__(self, joint_names, period_s, signal_labels, command_topic, capacity, context):
        super().__init__("robotctl_probe", context=context, start_parameter_services=False)
        self.rec = RecordBuilder(tuple(joint_names), period_s, tuple(signal_labels), capacity)
        self._reader = JointStateReader(joint_names, "joint_states")
        self.states: list[tuple[int, np.ndarray, np.ndarray]] = []
        self.commands: list[np.ndarray] = []
        self.references: list[tuple[np.ndarray, np.ndarray]] = []
        self.signals: list[np.ndarray] = []
        self.subs = [
            self.create_subscription(JointState, "joint_states", self._on_state, QOS_DEPTH),
            self.create_subscription(Float64MultiArray, command_topic,
                                     lambda m: self.commands.append(np.array(m.data)),
                                     QOS_DEPTH),
            self.create_subscription(JointState, "reference", self._on_reference, QOS_DEPTH),
            self.create_subscription(JointState, "controller/state",
                                     lambda m: self.signals.append(np.array(m.position)),
                                     QOS_DEPTH),
        ]

    def _on_state(self, msg):
        t_ns, q, dq = self._reader.read(msg)
        if not self.states or t_ns > self.states[-1][0]:  # ignore lockstep re-sends
            self.states.append((t_ns, q, dq))

    def _on_reference(self, msg):
        self.references.append((np.array(msg.position), np.array(msg.velocity)))

    def connected(self) -> bool:
        return all(self.count_publishers(s.topic_name) > 0 for s in self.subs)

    def complete(self, n: int) -> bool:
        return min(len(self.states), len(self.commands), len(self.references),
                   len(self.signals)) >= n

    def record(self, n: int) -> RunRecord:
        for k in range(n):
            t_ns, q, dq = self.states[k]
            qd, dqd = self.references[k]
            self.rec.add(t_ns * 1e-9, q, dq, self.commands[k], qd, dqd, self.signals[k])
        return self.rec.build()


def run_lockstep(scenario: Scenario, duration_s: float | None = None,
                 timeout_s: float | None = None,
                 progress: Callable[[int, int], None] | None = None) -> RunRecord:
    """Run the scenario over ROS topics in lockstep for ``duration_s`` and record it.

    Uses a private rclpy Context (domain from ROS_DOMAIN_ID). Raises :class:`RunTimeout` if
    discovery or the run exceed ``timeout_s`` of wall time (default: 30 s + 2 ms per sample).
    """
    duration = duration_s or scenario.run.duration_s
    sim_params, plant = scenario.plant()
    loop = scenario.controller()
    n = n_samples(duration, sim_params.period_s)
    timeout = timeout_s if timeout_s is not None else 30.0 + 2e-3 * n
    args = ["--ros-args", "--params-file", str(Path(scenario.path).resolve()),
            "-p", f"plant_sim:duration_s:={n * sim_params.period_s!r}",
            "-p", "plant_sim:autostart:=false", "-p", "plant_sim:mode:=lockstep"]
    context = rclpy.Context()
    rclpy.init(context=context, args=args)
    nodes: list[Node] = []
    executor = make_executor(context)
    try:
        plant_node = PlantNode(context=context)
        controller = ControllerNode(context=context)
        probe = ProbeNode(loop.joint_names, sim_params.period_s, loop.signal_labels,
                          controller.pub_command.topic_name, n, context)
        nodes = [plant_node, controller, probe]
        for node in nodes:
            executor.add_node(node)
        deadline = time.monotonic() + timeout

        def spin_until(cond: Callable[[], bool], what: str) -> None:
            while not cond():
                if time.monotonic() > deadline:
                    raise RunTimeout(
                        f"lockstep run: {what} not reached within {timeout:.1f} s (plant at "
                        f"sample {plant_node.sim.k}/{n}; plant rejections: "
                        f"{plant_node.rejected} {plant_node.last_rejection!r}; controller "
                        f"rejections: {controller.rejected} {controller.last_rejection!r})")
                executor.spin_once(timeout_sec=0.05)

        spin_until(lambda: probe.connected() and plant_node.controller_connected(2),
                   "discovery")
        plant_node.start()
        every = max(1, n // 20)
        while not plant_node.done:
            target = min(n, plant_node.sim.k + every)
            spin_until(lambda t=target: plant_node.sim.k >= t, f"sample {target}")
            if progress is not None:
                progress(plant_node.sim.k, n)
        spin_until(lambda: probe.complete(n), "all samples recorded")
        return probe.record(n)
    finally:
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
