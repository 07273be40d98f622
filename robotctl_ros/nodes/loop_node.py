"""The in-process control loop node (``control_loop``): the hardware and the law in one
deadline loop, for rates topics cannot carry, the way ros2_control runs its controllers inside
the hardware's loop (docs/realtime.md, "The in-process loop").

Sample 0 runs once the readers are matched (``wait_for_subscribers``); then every deadline
t_k = t_1 + (k - 1)·T (CLOCK_MONOTONIC, busy-waiting; the node's own I/O serviced once a second
before a deadline) runs one sample of the cycle (:mod:`robotctl_ros.hardware.build`: the
simulated arm in one compiled call, or a user's HardwareInterface read -> update -> write).
Every round(f_s / ``telemetry_rate_hz``) samples a row of numbers goes into shared memory, and
the node's telemetry process (:mod:`robotctl_ros.nodes.telemetry_node`, on the other CPUs with
``cpu``) publishes the contract topics from it, stamped t_wall,0 + k·T, the applied command on
``telemetry/commands/...`` and the markers; ``/diagnostics`` (1 Hz) carries the loop
statistics, ``time_origin_ns`` and ``telemetry_lost``. A skipped deadline is counted; sustained
misses, a non-finite command, a law that cannot answer or a diverging plant write the
hardware's safe command and stop the node with the error (exit 1).
"""
from __future__ import annotations

import gc
import multiprocessing
import os
import time
from functools import partial

from rclpy.node import Node

from robotctl_ros.errors import RobotctlError
from robotctl_ros.hardware.build import build_cycle
from robotctl_ros.hardware.cycle import telemetry_every
from robotctl_ros.hardware.loop_params import LoopNodeParams
from robotctl_ros.hardware.simulated import SimulatedArm
from robotctl_ros.hardware.telemetry import (
    FRAME,
    LOST,
    READERS,
    TELEMETRY,
    TelemetryRing,
)
from robotctl_ros.nodes import telemetry_node
from robotctl_ros.nodes.diagnostics import LoopDiagnostics, now_ns, set_up_realtime
from robotctl_ros.nodes.ros_params import (
    LiveParameters,
    declare_section,
    declare_validated,
    node_params,
)
from robotctl_ros.nodes.spin import run_node
from robotctl_ros.params import ParameterError
from robotctl_ros.realtime import DeadlineLoop, OverloadGuard, Settling, split_cpus
from robotctl_ros.retune import is_live, prepared_events
from robotctl_ros.sampling import n_samples
from robotctl_ros.scenario import CONTROLLER_NODE, load_scenario, validate
from robotctl_ros.visual.markers import RobotScene

LOOP_NODE = "control_loop"
SETTLE_S = 0.5      # readers matched this long before the first sample (their discovery)
SERVICE_S = 1.0     # how often the node's own I/O (parameter services) is serviced
RING_SLOTS = 8192   # telemetry rows the telemetry process may lag behind
STOP_S = 10.0       # how long the telemetry process may take to publish the rest and exit


class ControlLoopNode(Node):
    #: run_node drives realtime_tick from the deadline loop
    deadline_driven = True

    def __init__(self, **node_kwargs):
        node_kwargs.setdefault("node_name", LOOP_NODE)
        super().__init__(**node_kwargs)
        p = self.params = node_params(self, LoopNodeParams)
        try:
            scenario = load_scenario(p.scenario)
            self.cycle = build_cycle(p.hardware, p.scenario, scenario, scenario.build())
            cpus = split_cpus(p.cpu)
            period_s = self.cycle.loop.params.period_s
            if p.telemetry_rate_hz * period_s > 1.0:
                raise ParameterError("telemetry_rate_hz", f"{p.telemetry_rate_hz} Hz is faster "
                                     f"than the sample rate {1 / period_s:g} Hz")
            self.n_total = n_samples(p.duration_s, period_s) if p.duration_s else 0
        except ParameterError as err:
            raise err.under(self.get_name() + ".") from None
        self.hw, loop, self.period_ns = self.cycle.arm, self.cycle.loop, self.cycle.period_ns
        self.every = telemetry_every(p.telemetry_rate_hz, self.period_ns)
        self.deadline = DeadlineLoop(self.period_ns, self.period_ns // 2)
        self.guard = OverloadGuard(f"{self.get_name()}: control loop", self.period_ns,
                                   p.realtime)
        self.done = self.started = False
        self.failure = ""
        self.k = -1
        self._epoch_ns = 0
        self._skipped_before = 0
        self._settling = Settling(SETTLE_S)
        self._next_service = 0.0
        self._next_diagnostics = 0.0
        self.scene = None
        if isinstance(self.hw, SimulatedArm):
            scene = RobotScene(self.hw.plant, scenario.plant()[0].markers, self.period_ns)
            self.scene = scene if scene.enabled else None
        self._start_telemetry(p.scenario if isinstance(self.hw, SimulatedArm) else "",
                              cpus[1])
        self.cycle.warm_up()
        self._set_up_changes(scenario)
        self.diagnostics = LoopDiagnostics(self, "control", loop.params.period_s,
                                           status=self.status)
        if cpus[0]:
            os.sched_setaffinity(0, cpus[0])
        set_up_realtime(self, p.realtime)
        self.get_logger().info(
            f"in-process loop: {type(self.hw).__name__} {list(self.hw.joint_names)}, law "
            f"'{loop.law.kind}', {1e9 / self.period_ns:.0f} Hz, telemetry every "
            f"{self.every} samples ({1e9 / (self.period_ns * self.every):g} Hz)"
            + (f", loop on CPU {p.cpu}" if cpus[0] else ""))

    def _set_up_changes(self, scenario) -> None:
        """Values that change while the loop runs (:mod:`robotctl_ros.retune`): the law's,
        the reference's and the limits' by ``ros2 param set`` on this node (declared under
        their controller names, validated by the scenario's own checks), and the scenario's
        scheduled changes; each prepared outside the deadlines, swapped in at a sample."""
        self.scenario = scenario
        base = scenario.changed([])             # (its values, events taken out)
        self._base = base
        loop = self.cycle.loop
        live = partial(is_live, CONTROLLER_NODE)
        declare_section(self, "law", loop.law.kind, loop.law.params, live)
        declare_section(self, "reference", loop.reference.kind, loop.reference.params, live)
        declare_validated(self, loop.params.limits, "limits.", live)
        self.live = LiveParameters(self, CONTROLLER_NODE, base.nodes[CONTROLLER_NODE],
                                   self._prepared, loop.params.period_s)
        self._plant_changes: dict = {}
        self.scheduled = prepared_events(scenario, self.cycle.prepare, loop.params.period_s)

    def _prepared(self, controller_flat: dict):
        """A change of the controller's values, validated with the scenario's checks and
        prepared for the cycle (a ParameterError says why not)."""
        nodes = {**self._base.nodes, CONTROLLER_NODE: controller_flat}
        return self.cycle.prepare(validate(self.scenario.path, nodes))

    def _start_telemetry(self, scenario: str, cpus: tuple[int, ...]) -> None:
        """The shared-memory ring and the telemetry process that publishes it."""
        spec = telemetry_node.spec_of(self.cycle, f"{self.get_name()}_telemetry",
                                      self.get_namespace(),
                                      scenario if self.scene is not None else "", cpus)
        self.fields = spec.fields
        self.ring = TelemetryRing.create(self.fields.width, RING_SLOTS, self.period_ns,
                                         multiprocessing.get_context("spawn").Lock())
        self.telemetry = telemetry_node.start(spec, self.ring)

    def status(self) -> dict[str, str]:
        return {"time_origin_ns": str(self._epoch_ns) if self.started else "none",
                "telemetry_lost": str(int(self.ring.header[LOST])),
                "failure": self.failure or "none"}

    # -- the loop ---------------------------------------------------------------------------
    def answered(self) -> bool:
        """False once per SERVICE_S: the deadline loop then services the node's I/O for the
        time left before the next deadline minus half a period; else busy-waits."""
        now = time.monotonic()
        if now < self._next_service:
            return True
        self._next_service = now + SERVICE_S
        return False

    def _readers_settled(self) -> bool:
        wanted = self.params.wait_for_subscribers
        if not self.telemetry.is_alive():
            self._stop(f"{self.get_name()}: its telemetry process exited (code "
                       f"{self.telemetry.exitcode}) before the run started")
            return False
        return not wanted or self._settling.update(self.ring.header[READERS] >= wanted)

    def realtime_tick(self, lateness_ns: int | None = None) -> None:
        start = now_ns()
        if self.done:
            return
        if not self.started:
            if self._readers_settled():
                self._start()
            return
        why = self.guard.update(lateness_ns) if lateness_ns is not None else ""
        if why:
            self._stop(why)
            return
        k = self.k + 1
        if self.n_total and k >= self.n_total:
            self.done = True
            return
        self.k = k
        self._sample(k)
        stats = self.diagnostics.stats
        stats.sample(start, now_ns(), None, lateness_ns)
        stats.deadlines_skipped = self.deadline.skipped - self._skipped_before
        now = time.monotonic()
        if now >= self._next_diagnostics:
            self._next_diagnostics = now + 1.0
            self.diagnostics.publish()

    def _start(self) -> None:
        """Sample 0, then the deadlines start: t_k = now + (k - 1)·T for k ≥ 1."""
        self.started = True
        self._epoch_ns = time.time_ns()
        self.ring.start(self._epoch_ns)
        self.k = 0
        self._sample(0)
        gc.freeze()          # what exists now is never collected: short gen-2 pauses
        self.deadline.restart()
        self._skipped_before = self.deadline.skipped

    def _sample(self, k: int) -> None:
        """Run sample k; its telemetry row into the ring."""
        flags = (TELEMETRY if k % self.every == 0 else 0) | (
            FRAME if self.scene is not None and self.scene.due(k) else 0)
        stamp = self._epoch_ns + k * self.period_ns
        changes = self.live.due(k)
        while self.scheduled and self.scheduled[0][0] <= k:
            changes.append(self.scheduled.pop(0)[1:])
        for values, prepared in changes:       # at this sample boundary
            self.cycle.adopt(prepared)
            self.live.took_effect(stamp, values)
        try:
            sample = self.cycle.step(k, self._epoch_ns + k * self.period_ns, bool(flags))
        except RobotctlError as err:     # (a command, the law, the plant, the hardware)
            self._stop(str(err))
            return
        if flags:
            self.cycle.put_telemetry(self.ring, self.fields, k, flags, sample)

    def _stop(self, why: str) -> None:
        """Write the safe command, stop with the error (the process exits 1)."""
        applied = self.cycle.stop(self._epoch_ns + (self.k + 1) * self.period_ns)
        self.failure = f"{why}; {applied}; the run stopped at sample {self.k}"
        self.done = True
        self.get_logger().error(self.failure)

    def destroy_node(self) -> None:
        """The telemetry process publishes what is left and exits, then the node goes."""
        self.ring.close()
        self.telemetry.join(STOP_S)
        if self.telemetry.is_alive():
            self.telemetry.kill()
            self.get_logger().error(f"telemetry process did not finish within {STOP_S} s; "
                                    f"killed (the last telemetry may be missing)")
        lost = int(self.ring.header[LOST])
        if lost:
            self.get_logger().error(f"telemetry: {lost} rows lost (the telemetry process fell "
                                    f"more than {RING_SLOTS} rows behind)")
        self.ring.release()
        super().destroy_node()


def main(args=None) -> None:
    run_node(ControlLoopNode, args)
