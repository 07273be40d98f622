"""The topic contract as message types, and the QoS its publishers offer."""
from __future__ import annotations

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
    "reference": "sensor_msgs/msg/JointState",
    "controller/state": "sensor_msgs/msg/JointState",
}

#: the profile every contract publisher offers: reliable, volatile, keep last 100
CONTRACT_QOS = Qos(QosHistory.KEEP_LAST, 100, QosReliability.RELIABLE, QosDurability.VOLATILE,
                   QosTime(0, 0), QosTime(0, 0), QosLiveliness.AUTOMATIC, QosTime(0, 0), False)


def bag_topic(name: str) -> str:
    """The absolute name a relative topic has in a bag recorded in the root namespace."""
    return name if name.startswith("/") else "/" + name
