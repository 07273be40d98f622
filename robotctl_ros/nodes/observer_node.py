"""The observer node (``flexible_observer``): hub and modal rates from positions and torque.

Subscribes to ``joint_states`` (positions of ``joint_names`` and the applied effort, i.e. the
command held over the period that ended at the stamp); for each new stamp advances the pure
:class:`~robotctl_ros.observers.flexible_link.FlexibleLinkObserver` and publishes
``observer/joint_states``: the measured positions, the estimated rates x̂2 as velocity, the
applied effort, same stamp. A controller that needs rates has its ``joint_states`` remapped to
``observer/joint_states``. A re-sent stamp (lockstep discovery) is answered with the same
estimate; an earlier stamp is ignored; a message with missing or non-finite positions or effort,
or older than ``state_timeout_s``, is refused with an error naming the topic and nothing is
published for it (the estimate is not advanced).

A managed (lifecycle) node like the controller (:mod:`robotctl_ros.nodes.managed`): it
estimates only while active, and starts again from x̂0 when activated again.
"""
from __future__ import annotations

from functools import partial

import numpy as np
from sensor_msgs.msg import JointState

from robotctl_ros.bag import cdr
from robotctl_ros.nodes.conversions import StateError
from robotctl_ros.nodes.diagnostics import LoopDiagnostics, now_ns
from robotctl_ros.nodes.intake import Intake, IntakeNode
from robotctl_ros.nodes.ros_params import LiveParameters, declare_validated, override_values
from robotctl_ros.nodes.spin import run_node
from robotctl_ros.observers import parse_observer_node
from robotctl_ros.retune import is_live, split_schedule
from robotctl_ros.scenario import OBSERVER_NODE, ROS_BUILTIN


class ObserverNode(IntakeNode):
    def __init__(self, **node_kwargs):
        node_kwargs.setdefault("node_name", OBSERVER_NODE)
        super().__init__(**node_kwargs)
        flat, events = split_schedule(override_values(self), OBSERVER_NODE)
        self.settings, self.observer = parse_observer_node(flat, self.get_name(), ROS_BUILTIN)
        settings = self.settings
        declare_validated(self, settings)
        declare_validated(self, self.observer.params, live=partial(is_live, OBSERVER_NODE))
        # (the observer knows no period: its changes are timed in ns from its first sample)
        self.live = LiveParameters(
            self, OBSERVER_NODE, flat,
            lambda f: parse_observer_node(f, self.get_name(), ROS_BUILTIN)[1], 1e-9, events)
        self._origin_ns: int | None = None
        self.joint_names = self.observer.joint_names
        self.intake = Intake(self, self.joint_names, settings.state_timeout_s,
                             need_velocity=False)
        self._last_ns = -1
        self._out = cdr.Templates()
        self.pub = self._sub = None
        self.diagnostics = LoopDiagnostics(self, "estimate", self.observer.params.max_step_s,
                                           status=self.status)
        n = len(self.joint_names)      # (the estimate's kernel loaded now, not at a sample)
        self.observer.step(0, np.zeros(n), 0.0)
        self.observer.step(1, np.zeros(n), 0.0)
        self.observer.reset()
        self.get_logger().info(f"observing {list(self.joint_names)} on joint_states")
        self.start(settings.autostart)

    def configure(self) -> None:
        qos = self.settings.qos
        self.pub = self.advertise(JointState, "observer/joint_states", qos.estimate,
                                  "qos.estimate.reliability")
        self._sub = self.subscribe(JointState, "joint_states", self._on_state, qos.state,
                                   "qos.state.reliability")

    def activate(self) -> None:
        self.observer.reset()
        self._last_ns = -1
        self._origin_ns = None

    def deactivate(self) -> None:
        pass   # nothing to send: the estimate simply stops

    def cleanup(self) -> None:
        self.destroy_publisher(self.pub)
        self.destroy_subscription(self._sub)
        self.pub = self._sub = None

    def _on_state(self, msg: JointState) -> None:
        if not self.active:
            return
        start = now_ns()
        skipped = "estimate not advanced, nothing published"
        state = self.intake.read(msg, skipped)
        if state is None:
            return
        t_ns, q, _ = state
        try:
            u = self.intake.reader.effort(msg)
        except StateError as err:
            self.intake.refuse(f"{err}; {skipped}")
            return
        if t_ns < self._last_ns:
            return  # out of order: the estimate has moved past it
        if not self.intake.fresh(t_ns, skipped):
            return
        if self._origin_ns is None:
            self._origin_ns = t_ns
        for values, new in self.live.due(t_ns - self._origin_ns):
            self.observer.adopt(new)          # at this sample, before the estimate moves
            self.live.took_effect(t_ns, values)
        x_hat = self.observer.step(t_ns, q, u[0])
        self._last_ns = t_ns
        self.pub.publish(self._out.joint_state("estimate", self.joint_names, t_ns, q,
                                               x_hat[self.observer.n:], u))
        self.diagnostics.stats.sample(start, now_ns())


def main(args=None) -> None:
    run_node(ObserverNode, args)
