"""The plant node's lockstep mode: one command per outstanding sample
(:class:`plant_sim.protocol.LockstepPairing`), each answering it and publishing the next; the
outstanding sample re-sent (the same bytes) where its command is late, and the run started
once a controller is there (``autostart``). The realtime mode is
:class:`robotctl_ros.nodes.plant_realtime.RealtimeMode`.
"""
from __future__ import annotations

import numpy as np
from rclpy.clock import Clock, ClockType

from plant_sim.protocol import LockstepPairing
from robotctl_ros.nodes.diagnostics import now_ns

RESEND_S = 0.25     # the outstanding sample is published again after this long unanswered


class LockstepMode:
    """The lockstep side of one plant node (``node``: its simulator, publishing, commands)."""

    def __init__(self, node):
        self.node = node
        self.pairing = LockstepPairing(round(RESEND_S * 1e9))
        #: what a re-send publishes again beside joint_states (the controller's inputs)
        self.inputs: list = []
        steady = Clock(clock_type=ClockType.STEADY_TIME)  # the plant: the sim-time source
        node.create_timer(RESEND_S / 5, self.watch, clock=steady)

    def connected(self) -> bool:
        """A command publisher and a joint_states reader (controller or observer) exist."""
        node = self.node
        return node.count_publishers(node.commands.topic_name) > 0 and \
            node.pub_state.get_subscription_count() > 0

    def watch(self) -> None:
        """The commanders checked; the run started once connected (``autostart``); the
        outstanding sample re-sent where its command is late."""
        node = self.node
        node.commands.check_publishers()
        if not node.started:
            if node.params.autostart and self.connected():
                node.start()
        elif self.pairing.resend_due(now_ns()):
            node.pub_state.publish(node.last_state)     # the same sample, the same bytes
            for pub, data in self.inputs:
                pub.publish(data)
            self.pairing.sent(now_ns())

    def command(self, u: np.ndarray, start: int) -> None:
        """The command answers the outstanding sample; the next one is published."""
        node = self.node
        if not self.pairing.answer():
            if node.throttle.due("unsolicited"):
                node.get_logger().warning(f"{node.commands.topic}: command with no "
                                          f"outstanding sample refused")
            return
        latency = start - node.sent_at_ns  # sample k published -> its command back
        if node.last_sample():
            node.last_period(u)
        elif not node.publish_sample(u):
            return
        node.diagnostics.stats.sample(start, now_ns(), latency)
