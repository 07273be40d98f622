"""The example hardware driver node (``example_driver``): what a real arm's driver does on the
topic contract, around a :class:`~robotctl_ros.hardware.interface.HardwareInterface` (here the
toy arm; replace it by your arm's I/O, docs/hardware.md).

Every tick of a deadline loop at ``rate_hz`` it reads the arm and publishes ``joint_states``
(the joint names, positions, velocities and the applied effort) stamped with the **wall clock**
(system time, whatever ``use_sim_time`` says), with its own QoS (best effort by default, the
sensor-data convention). Each valid ``commands/<effort|voltage>`` (Float64MultiArray in the
arm's ``joint_names`` order; one labelled in another order is refused, naming both) is written
to the arm at once and held; an invalid one is refused, counted and logged.
Its watchdog writes the safe command after ``command_timeout_s`` without a valid command and
says so once; the next valid command releases it. One commander: a second publisher on the
command topic writes the safe command and stops the driver, naming it
(:class:`plant_sim.protocol.CommanderLock`). Sustained deadline misses
(:class:`~robotctl_ros.realtime.OverloadGuard`) write the safe command and stop the driver with
the error (exit 1). Loop statistics go to ``/diagnostics``.
"""
from __future__ import annotations

import time
from collections.abc import Callable

from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from plant_sim.protocol import CommanderLock, Watchdog
from plant_sim.simulator import CommandError, check_command, command_label
from robotctl_ros.bag import cdr
from robotctl_ros.hardware.interface import DriverParams, HardwareError, HardwareInterface
from robotctl_ros.hardware.toy_arm import ToyArm
from robotctl_ros.nodes.conversions import command_publishers
from robotctl_ros.nodes.diagnostics import LoopDiagnostics, now_ns, set_up_realtime
from robotctl_ros.nodes.managed import qos_profile
from robotctl_ros.nodes.ros_params import node_params
from robotctl_ros.nodes.spin import run_node
from robotctl_ros.nodes.throttle import Throttle
from robotctl_ros.params import ParameterError
from robotctl_ros.realtime import DeadlineLoop, OverloadGuard

DRIVER_NODE = "example_driver"
GUARD_S = 0.5   # how often the command topic's publishers are checked besides the matched events


class DriverNode(Node):
    #: run_node drives realtime_tick from the deadline loop
    deadline_driven = True
    done = False

    def __init__(self, hardware: Callable[[DriverParams], HardwareInterface] | None = None,
                 **node_kwargs):
        node_kwargs.setdefault("node_name", DRIVER_NODE)
        super().__init__(**node_kwargs)
        self.params = node_params(self, DriverParams)
        try:
            self.hw = (hardware or (lambda p: ToyArm.from_scenario(p.toy_scenario)))(
                self.params)
        except ParameterError as err:
            raise err.under(self.get_name() + ".") from None
        p, hw = self.params, self.hw
        self.wall = Clock(clock_type=ClockType.SYSTEM_TIME)
        self.deadline = DeadlineLoop(round(1e9 / p.rate_hz), round(p.realtime.spin_us * 1000))
        self.guard = OverloadGuard(f"{self.get_name()}: driver loop", self.deadline.period_ns,
                                   p.realtime)
        self.failure = ""
        self.command_topic = f"commands/{hw.command_kind}"
        self.pub_state = self.create_publisher(JointState, "joint_states",
                                               qos_profile(p.qos.state))
        self.commander = CommanderLock()
        self.create_subscription(Float64MultiArray, self.command_topic, self._on_command,
                                 qos_profile(p.qos.command),
                                 event_callbacks=SubscriptionEventCallbacks(
                                     matched=lambda _info: self._check_commanders()))
        self.create_timer(GUARD_S, self._check_commanders,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.diagnostics = LoopDiagnostics(self, "driver", 1.0 / p.rate_hz, status=lambda: {
            "rejected": str(self.rejected), "watchdog_trips": str(self.watchdog.trips)})
        self._out = cdr.Templates()
        self.states_out = self.commands_in = self.rejected = 0
        self.throttle = Throttle()      # (per-command log lines: once a second per kind)
        # the watchdog's timing (plant_sim.protocol); the safe command is the hardware's own
        self.watchdog = Watchdog(p.command_timeout_s)
        self._sent_ns = 0
        self._latency_ns: int | None = None
        set_up_realtime(self, p.realtime)
        self.get_logger().info(f"driving {list(hw.joint_names)} at {p.rate_hz:g} Hz: "
                               f"joint_states ({p.qos.state.reliability}), "
                               f"{self.command_topic} ({p.qos.command.reliability})")

    def answered(self) -> bool:
        """The command for the last published state has arrived (commands carry no stamp:
        matched by count), so the loop may stop servicing I/O until the next deadline."""
        return self.commands_in >= self.states_out

    def realtime_tick(self, lateness_ns: int | None = None) -> None:
        start = now_ns()
        t_ns = self.wall.now().nanoseconds
        why = self.guard.update(lateness_ns) if lateness_ns is not None else ""
        if why:       # sustained misses: the safe command, and the driver stops (exit 1)
            self._stop(f"{why}; {self.hw.write_safe_command(t_ns)}")
            return
        self._watchdog(t_ns)
        try:
            q, dq, effort = self.hw.read(t_ns)
        except HardwareError as err:     # the arm is gone: say so and stop (exit 1)
            self._stop(f"{self.get_name()}: {err}")
            return
        self.pub_state.publish(self._out.joint_state("state", self.hw.joint_names, t_ns, q, dq,
                                                     effort))
        self.states_out += 1
        self._sent_ns = now_ns()
        self.diagnostics.stats.sample(start, self._sent_ns, self._latency_ns, lateness_ns)
        self._latency_ns = None

    def _check_commanders(self) -> None:
        """One commander (:class:`plant_sim.protocol.CommanderLock`): a second publisher on
        the command topic writes the safe command and stops the driver, naming it once."""
        verdict = self.commander.update(command_publishers(self, self.command_topic),
                                        time.monotonic(), self.watchdog.tripped)
        if verdict is not None:
            self._commander_verdict(*verdict)

    def _commander_verdict(self, what: str, line: str) -> None:
        """A handover said; a second commander: the safe command written, the driver stops."""
        if what == "handover":
            self.get_logger().warning(f"{self.command_topic}: {line}")
        elif not self.done:
            t_ns = self.wall.now().nanoseconds
            self._stop(f"{self.command_topic}: {line}; {self.hw.write_safe_command(t_ns)}")

    def _stop(self, why: str) -> None:
        """Stop the driver with the error (logged; the process exits 1)."""
        self.failure = f"{why}; the driver stopped"
        self.done = True
        self.get_logger().error(self.failure)

    def _on_command(self, msg: Float64MultiArray) -> None:
        received = now_ns()
        if self.done:       # stopped: nothing more reaches the arm
            return
        try:
            u = check_command(msg.data, self.hw.joint_names, self.command_topic,
                              self.hw.actuated, command_label(msg.layout))
        except CommandError as err:
            self.rejected += 1
            if self.throttle.due("rejected"):
                self.get_logger().error(str(err))
            return
        t_ns = self.wall.now().nanoseconds
        try:
            self.hw.write(u, t_ns)
        except HardwareError as err:
            self._stop(f"{self.get_name()}: {err}")
            return
        self.commands_in += 1
        self.commander.command()
        self._latency_ns = received - self._sent_ns
        if self.watchdog.command(t_ns * 1e-9):
            self.get_logger().info(f"{self.command_topic}: commands resumed; watchdog released")

    def _watchdog(self, t_ns: int) -> None:
        silent_s = self.watchdog.check(t_ns * 1e-9)
        if silent_s is not None:
            self.get_logger().error(f"{self.command_topic}: no valid command for "
                                    f"{silent_s:.3f} s > command_timeout_s; "
                                    f"{self.hw.write_safe_command(t_ns)}")


def main(args=None) -> None:
    run_node(DriverNode, args)
