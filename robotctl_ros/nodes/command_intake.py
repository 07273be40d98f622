"""The plant node's command intake: the command's bytes read by compiled code
(:func:`robotctl_ros.kernels.cdr.read_command`: the receiver's joints in order, finite, 0 on an
undriven coordinate), a refused one said in the words of
:func:`plant_sim.simulator.check_command`; the one-commander lock
(:class:`plant_sim.protocol.CommanderLock`) and, in realtime, one command per published state
with the watchdog (:class:`plant_sim.protocol.RealtimeCommands`)."""
from __future__ import annotations

import time

import numpy as np
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.serialization import deserialize_message
from std_msgs.msg import Float64MultiArray

from plant_sim.protocol import CommandCount, CommanderLock, RealtimeCommands, Watchdog
from plant_sim.simulator import CommandError, check_command, command_label
from robotctl_ros.bag import cdr
from robotctl_ros.kernels.cdr import ReadStatus, read_command
from robotctl_ros.nodes.conversions import QOS_DEPTH, command_publishers
from robotctl_ros.nodes.diagnostics import now_ns


class CommandIntake:
    """The commands of one plant node (``node``: its realtime mode, lockstep pairing, logger)."""

    def __init__(self, node, plant):
        self.node, self.plant = node, plant
        self.topic = f"commands/{plant.input_kind}"
        p = node.params
        self.commander = CommanderLock()
        self.count = CommandCount()           # realtime: one command per published state
        self.watchdog = Watchdog(p.command_timeout_s, p.safe_command)
        self.held = None                      # RealtimeCommands, once the faults exist
        self.rejected = 0
        self.last_rejection = ""
        self.publishers = 0
        self._label = np.frombuffer(cdr.joint_label(plant.joint_names).encode(), np.uint8)
        self._bound = node.sim.bound          # |u_i| taken (Simulator.bound)
        self._u = np.zeros(plant.n)
        self._one = np.zeros(1)
        self.subscription = node.create_subscription(
            Float64MultiArray, self.topic, self.on_command, QOS_DEPTH, raw=True,
            event_callbacks=SubscriptionEventCallbacks(
                matched=lambda _info: self.check_publishers()))

    @property
    def topic_name(self) -> str:
        """The command topic's resolved name."""
        return self.subscription.topic_name

    def realtime(self, faults) -> RealtimeCommands:
        """The realtime command intake (held command, watchdog), made once."""
        self.held = RealtimeCommands(self.plant.n, self.count, self.watchdog, faults,
                                     self.topic)
        return self.held

    def read(self, raw: bytes) -> np.ndarray | None:
        """The command of ``raw`` (a copy), or None after refusing it (counted, said)."""
        status = read_command(np.frombuffer(raw, np.uint8), self._label, self._bound,
                              self._u, self._one, self._one.view(np.uint8))
        if status == ReadStatus.OK:
            return self._u.copy()
        try:
            msg = deserialize_message(raw, Float64MultiArray)
            check_command(msg.data, self.plant.joint_names, self.topic, self.plant.actuated,
                          command_label(msg.layout), self._bound)
            problem = f"{self.topic}: command refused ({ReadStatus(status).name.lower()})"
        except CommandError as err:
            problem = str(err)
        except Exception as err:   # noqa: BLE001 - (what rclpy cannot decode)
            problem = f"{self.topic}: not a std_msgs/Float64MultiArray ({err})"
        self.rejected += 1
        self.last_rejection = problem
        if self.node.throttle.due("rejected"):
            self.node.get_logger().error(problem)
        return None

    def on_command(self, raw: bytes) -> None:
        start = now_ns()
        node = self.node
        if node.failure:    # stopped on an error: nothing more reaches the arm
            return
        u = self.read(raw)
        if u is None:
            return
        self.commander.command()
        if node.realtime is not None:
            node.realtime.command(u, start)
        else:
            node.lockstep.command(u, start)

    def check_publishers(self) -> int:
        """One commander, checked whenever a publisher is matched or unmatched (and in realtime
        every GUARD_S): a second publisher on the command topic stops the run (the safe
        command applied), said once naming its node."""
        publishers = command_publishers(self.node, self.topic_name)
        self.publishers = len(publishers)
        verdict = self.commander.update(publishers, time.monotonic(), self.watchdog.tripped)
        if verdict is not None:
            self.verdict(*verdict)
        return self.publishers

    def verdict(self, what: str, line: str) -> None:
        """A handover said; a second commander stops the run with the safe command."""
        node = self.node
        if what == "handover":
            node.get_logger().warning(f"{self.topic}: {line}")
        elif not node.done:
            if self.held is not None:
                self.held.apply_safe()
            u = self.held.u_hold.tolist() if self.held is not None else [0.0] * self.plant.n
            node.stop(f"{self.topic}: {line}; the safe command '{node.params.safe_command}' "
                      f"{u} applied and the run stopped at sample {node.sim.k} (commands "
                      f"carry no sender here: with two senders none can be trusted)")

    def status(self) -> dict[str, str]:
        return {"rejected": str(self.rejected), "flooded": str(self.count.flooded),
                "command_publishers": str(self.publishers),
                "watchdog_trips": str(self.watchdog.trips)}
