"""Managed (lifecycle) base of the nodes that act on each sample: the controller and the observer.

The ros2_control convention, on the standard ``lifecycle_msgs`` services (``<node>/change_state``,
``get_state``, ...; so ``ros2 lifecycle set /controller activate`` works):

- unconfigured -> **configure**: the topics are created from the validated parameters (design
  work was done when the parameters were validated, before any sample);
- inactive -> **activate**: the node acts from the next sample on, with a fresh state; the time
  origin is set by the first sample it answers;
- active -> **deactivate**: it stops acting (the controller sends its safe command once), its
  state is kept for inspection;
- **cleanup** destroys the topics; **shutdown** ends (the safe command first if it was active).

``autostart`` (a parameter) configures and activates at start, which is what ``ros2 run`` and
``robotctl run`` want; a hardware bring-up sets it false and steps through the transitions.
A transition that fails is logged with its reason and leaves the node where it was.
"""
from __future__ import annotations

from collections.abc import Callable

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_policy_name_from_kind

from robotctl_ros.errors import RobotctlError
from robotctl_ros.nodes.handover import Handover, publisher
from robotctl_ros.nodes.outlets import telemetry_publisher
from robotctl_ros.qos import TopicQos

SUCCESS, FAILURE = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE


def qos_profile(p: TopicQos) -> QoSProfile:
    return QoSProfile(depth=p.depth, reliability=ReliabilityPolicy.RELIABLE
                      if p.reliability == "reliable" else ReliabilityPolicy.BEST_EFFORT)


class ManagedNode(LifecycleNode):
    """Subclasses implement :meth:`configure`, :meth:`activate`, :meth:`deactivate` and
    :meth:`cleanup` (plain methods; exceptions become a failed transition with the reason
    logged) and call :meth:`start` at the end of their ``__init__``."""

    def __init__(self, handover: Handover | None = None, **node_kwargs):
        """``handover``: the in-process graph this node publishes into
        (:mod:`robotctl_ros.nodes.handover`), if it has one."""
        super().__init__(**node_kwargs)
        self.handover = handover
        if handover is not None:
            handover.join(self)
        self.lifecycle_state = "unconfigured"
        self.qos_mismatches = 0
        self.last_qos_mismatch = ""

    @property
    def active(self) -> bool:
        """Whether the node acts on samples (the lifecycle state 'active')."""
        return self.lifecycle_state == "active"

    # -- what subclasses provide ------------------------------------------------------------
    def configure(self) -> None:
        raise NotImplementedError

    def activate(self) -> None:
        raise NotImplementedError

    def deactivate(self) -> None:
        raise NotImplementedError

    def cleanup(self) -> None:
        raise NotImplementedError

    # -- start ------------------------------------------------------------------------------
    def start(self, autostart: bool) -> None:
        if not autostart:
            self.get_logger().info("autostart is false: waiting for the lifecycle transitions "
                                   "configure, activate (lifecycle_msgs/srv/ChangeState on "
                                   f"{self.get_fully_qualified_name()}/change_state)")
            return
        if self.trigger_configure() == SUCCESS:
            self.trigger_activate()

    # -- the lifecycle callbacks ------------------------------------------------------------
    def _transition(self, name: str, action: Callable[[], None], to: str,
                    ) -> TransitionCallbackReturn:
        try:
            action()
        except RobotctlError as err:        # (a ParameterError, a ControlLawError, ...)
            self.get_logger().error(f"{name} failed: {err}")
            return FAILURE
        self.lifecycle_state = to
        self.get_logger().info(f"{name}: now {to}")
        return SUCCESS

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        return self._transition("configure", self.configure, "inactive")

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        return self._transition("activate", self.activate, "active")

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        return self._transition("deactivate", self.deactivate, "inactive")

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        return self._transition("cleanup", self.cleanup, "unconfigured")

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        def go():
            if self.active:
                self.deactivate()
            if state.label != "unconfigured":
                self.cleanup()
        return self._transition("shutdown", go, "finalized")

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.lifecycle_state = "unconfigured"
        self.get_logger().error(f"lifecycle error while '{state.label}': node reset to "
                                f"unconfigured")
        return SUCCESS

    def on_exit(self) -> None:
        """Before the process ends (SIGINT, SIGTERM): the shutdown transition, so an active
        controller sends its safe command."""
        if self.lifecycle_state != "finalized":
            self.trigger_shutdown()

    # -- QoS ----------------------------------------------------------------------------------
    def _mismatch(self, topic: str, key: str, info, side: str) -> None:
        policy = qos_policy_name_from_kind(info.last_policy_kind)
        self.qos_mismatches += 1
        self.last_qos_mismatch = (f"{topic}: a {side} with incompatible QoS ({policy}) was "
                                  f"discovered and cannot be matched; set '{key}' to agree "
                                  f"with it (best_effort subscriptions match every publisher)")
        self.get_logger().error(self.last_qos_mismatch)

    def subscribe(self, msg_type, topic: str, callback, qos: TopicQos, key: str,
                  raw: bool = False):
        """A subscription with profile ``qos`` (``raw``: the callback takes the serialized
        bytes); an incompatible publisher is an error naming the parameter ``key`` to
        change."""
        events = SubscriptionEventCallbacks(
            incompatible_qos=lambda info: self._mismatch(topic, key, info, "publisher"))
        return self.create_subscription(msg_type, topic, callback, qos_profile(qos),
                                        event_callbacks=events, raw=raw)

    def advertise(self, msg_type, topic: str, qos: TopicQos, key: str,
                  telemetry: bool = False):
        """A publisher with profile ``qos`` (``telemetry``: one that publishes on DDS only
        while a subscription is matched, :mod:`robotctl_ros.nodes.outlets`); an incompatible
        subscription is an error naming the parameter ``key``."""
        events = PublisherEventCallbacks(
            incompatible_qos=lambda info: self._mismatch(topic, key, info, "subscription"))
        make = telemetry_publisher if telemetry else publisher
        return make(self, self.handover, msg_type, topic, qos_profile(qos), events)

    def destroy_publisher(self, pub) -> bool:
        return super().destroy_publisher(getattr(pub, "publisher", pub))
