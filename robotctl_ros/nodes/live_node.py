"""The live view node (``live_view``): every contract topic and ``robot_markers`` served over
the Foxglove WebSocket protocol (``foxglove-sdk``), so the Foxglove app shows a run live with
no ROS installed on the viewing side: open ``ws://HOST:PORT`` and load
``docs/foxglove/robotctl.json``.

Each topic is tapped raw once it has a publisher (:class:`~robotctl_ros.nodes.tap.TopicTap`)
and forwarded as it is: one Foxglove channel per topic, message encoding ``cdr``, schema the ROS 2
message definition (``ros2msg``), log time the node clock's reception time. Nothing is
deserialised, so the node adds no work per message beyond a copy.
"""
from __future__ import annotations

from rclpy.node import Node

from robotctl_ros.bag.writer import TYPESTORE
from robotctl_ros.nodes.ros_params import node_params
from robotctl_ros.nodes.spin import run_node
from robotctl_ros.nodes.tap import TopicTap
from robotctl_ros.params import ParameterError
from robotctl_ros.visual.live import LiveParams

try:
    import foxglove
except ImportError:   # optional: pip only, rosdep has no key for it
    foxglove = None

LIVE_NODE = "live_view"


class LiveViewNode(Node):
    def __init__(self, **node_kwargs):
        node_kwargs.setdefault("node_name", LIVE_NODE)
        super().__init__(**node_kwargs)
        self.params = node_params(self, LiveParams)
        if foxglove is None:
            raise ParameterError(self.get_name(), "the live view needs the foxglove-sdk Python "
                                 "package: pip install foxglove-sdk")
        self.context_fg = foxglove.Context()
        try:
            self.server = foxglove.start_server(name="robotctl_ros", host=self.params.host,
                                                port=self.params.port,
                                                context=self.context_fg)
        except Exception as err:   # the SDK raises its own error types (address in use, ...)
            raise RuntimeError(f"live_view: cannot serve on {self.params.host}:"
                               f"{self.params.port}: {err}") from None
        self.channels: dict[str, foxglove.Channel] = {}
        self.forwarded = 0
        self.tap = TopicTap(self, self.params.topics, 100, self._channel_for)
        self.get_logger().info(f"live view on ws://{self.params.host}:{self.server.port} "
                               f"(Foxglove: open connection, Foxglove WebSocket)")

    @property
    def port(self) -> int:
        return self.server.port

    def _channel_for(self, name: str, msgtype: str, _profiles: list):
        definition, _ = TYPESTORE.generate_msgdef(msgtype, ros_version=2)   # as in MCAP
        channel = self.channels[name] = foxglove.Channel(
            name, message_encoding="cdr", context=self.context_fg,
            schema=foxglove.Schema(name=msgtype, encoding="ros2msg", data=definition.encode()))
        log, clock = channel.log, self.get_clock()

        def forward(raw: bytes) -> None:
            log(raw, log_time=clock.now().nanoseconds)
            self.forwarded += 1
        return forward

    def destroy_node(self) -> None:
        self.server.stop()
        super().destroy_node()


def main(args=None) -> None:
    run_node(LiveViewNode, args)
