"""The topic contract as message types, and the QoS its publishers offer."""
from __future__ import annotations

import yaml
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)

#: topic -> ROS 2 message type of every contract topic (relative names as published)
CONTRACT_TOPICS: dict[str, str] = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "joint_states": "sensor_msgs/msg/JointState",
    "ground_truth/joint_states": "sensor_msgs/msg/JointState",
    "wrench": "geometry_msgs/msg/WrenchStamped",
    "commands/effort": "std_msgs/msg/Float64MultiArray",
    "commands/voltage": "std_msgs/msg/Float64MultiArray",
    # the in-process loop's applied commands, as telemetry: on their own topics, so that no
    # driver can take them for commands
    "telemetry/commands/effort": "std_msgs/msg/Float64MultiArray",
    "telemetry/commands/voltage": "std_msgs/msg/Float64MultiArray",
    "reference": "sensor_msgs/msg/JointState",
    "controller/state": "sensor_msgs/msg/JointState",
    "plant/outputs": "sensor_msgs/msg/JointState",
    "observer/joint_states": "sensor_msgs/msg/JointState",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
    "robot_markers": "visualization_msgs/msg/MarkerArray",
    # values changed while running, stamped with the sample they took effect at; and rclpy's
    # own announcements of every declaration and accepted set (no sample index)
    "parameter_changes": "rcl_interfaces/msg/ParameterEvent",
    # the trajectories a ``trajectory`` reference took, each stamped with the time it starts
    "controller/trajectory": "trajectory_msgs/msg/JointTrajectory",
    "/parameter_events": "rcl_interfaces/msg/ParameterEvent",
}

#: the topics of every sample (and the frames drawn from them): what a node may hand to the
#: recorder's ring (:mod:`robotctl_ros.bag.handoff`) rather than publish for it
PER_SAMPLE_TOPICS = frozenset({
    "/clock", "joint_states", "ground_truth/joint_states", "wrench", "commands/effort",
    "commands/voltage", "reference", "controller/state", "plant/outputs",
    "observer/joint_states", "robot_markers"})

#: the controller's record of the trajectories it took (docs/trajectories.md)
TRAJECTORY_TOPIC = "controller/trajectory"

#: topics only running nodes publish: an offline run writes neither
NODE_ONLY_TOPICS = ("/diagnostics", "/parameter_events")

#: topics a controller node's ``joint_states`` subscription may be remapped to: the measured
#: state, the simulator's full true state, or the observer's estimate
CONTROLLER_INPUTS = ("joint_states", "ground_truth/joint_states", "observer/joint_states")

#: the profile every contract publisher offers: reliable, volatile, keep last 100
CONTRACT_QOS = Qos(QosHistory.KEEP_LAST, 100, QosReliability.RELIABLE, QosDurability.VOLATILE,
                   QosTime(0, 0), QosTime(0, 0), QosLiveliness.AUTOMATIC, QosTime(0, 0), False)


def bag_topic(name: str) -> str:
    """The absolute name a relative topic has in a bag recorded in the root namespace."""
    return name if name.startswith("/") else "/" + name


def _qos_time(duration) -> QosTime:
    sec, nsec = divmod(duration.nanoseconds, 1_000_000_000)
    return QosTime(sec, nsec)


def to_bag_qos(p) -> Qos:
    """An rclpy QoSProfile (duck-typed: no rclpy import here) -> the rosbags Qos stored as
    offered_qos_profiles. The policy enums share rmw's numbering."""
    return Qos(QosHistory(int(p.history)), p.depth, QosReliability(int(p.reliability)),
               QosDurability(int(p.durability)), _qos_time(p.deadline), _qos_time(p.lifespan),
               QosLiveliness(int(p.liveliness)), _qos_time(p.liveliness_lease_duration),
               p.avoid_ros_namespace_conventions)


def qos_from_dict(d: dict) -> Qos:
    """The Qos of a manifest's offered profile (:func:`robotctl_ros.nodes.outlets`'s dict of
    rosbag2's offered_qos_profiles fields)."""
    return Qos(QosHistory(d["history"]), d["depth"], QosReliability(d["reliability"]),
               QosDurability(d["durability"]), QosTime(*d["deadline"]), QosTime(*d["lifespan"]),
               QosLiveliness(d["liveliness"]), QosTime(*d["liveliness_lease_duration"]),
               d["avoid_ros_namespace_conventions"])


_TIMES = ("deadline", "lifespan", "liveliness_lease_duration")
_POLICIES = {"history": QosHistory, "reliability": QosReliability,
             "durability": QosDurability, "liveliness": QosLiveliness}


def dump_qos(profiles: list[Qos]) -> str:
    """rosbag2's ``offered_qos_profiles`` string (bag version 8: the policies as rmw's
    numbers, the durations as sec / nsec), "" for none."""
    if not profiles:
        return ""
    return yaml.safe_dump([{
        "history": q.history.value, "depth": q.depth, "reliability": q.reliability.value,
        "durability": q.durability.value, "liveliness": q.liveliness.value,
        "avoid_ros_namespace_conventions": bool(q.avoid_ros_namespace_conventions),
        **{name: {"sec": t.sec, "nsec": t.nsec} for name, t in zip(
            _TIMES, (q.deadline, q.lifespan, q.liveliness_lease_duration), strict=True)}}
        for q in profiles], default_flow_style=None).rstrip("\n")


def parse_qos(text: str) -> list[Qos]:
    """The profiles of an ``offered_qos_profiles`` string (:func:`dump_qos`'s, or rosbag2's
    version 9 with the policies by name)."""
    def policy(name: str, value):
        kind = _POLICIES[name]
        return kind(value) if isinstance(value, int) else kind[str(value).upper()]
    return [Qos(policy("history", d["history"]), d["depth"],
                policy("reliability", d["reliability"]), policy("durability", d["durability"]),
                QosTime(**d["deadline"]), QosTime(**d["lifespan"]),
                policy("liveliness", d["liveliness"]), QosTime(**d["liveliness_lease_duration"]),
                d["avoid_ros_namespace_conventions"])
            for d in (yaml.safe_load(text) or [])]
