"""The offline runner's bag: per sample, the same messages the plant and controller nodes
publish (same topics, types, stamps and values), built with rosbags types instead of rclpy.
``test_bags.py`` checks that an offline bag and a lockstep ROS bag decode to the same values."""
from __future__ import annotations

import numpy as np

from robotctl_ros.bag.contract import CONTRACT_QOS, CONTRACT_TOPICS, bag_topic
from robotctl_ros.bag.writer import TYPESTORE, BagWriter

T = TYPESTORE.types
_TIME = T["builtin_interfaces/msg/Time"]
_HEADER = T["std_msgs/msg/Header"]
_JS = T["sensor_msgs/msg/JointState"]
_CLOCK = T["rosgraph_msgs/msg/Clock"]
_WRENCH = T["geometry_msgs/msg/WrenchStamped"]
_W = T["geometry_msgs/msg/Wrench"]
_V3 = T["geometry_msgs/msg/Vector3"]
_F64 = T["std_msgs/msg/Float64MultiArray"]
_LAYOUT = T["std_msgs/msg/MultiArrayLayout"]
_EMPTY = np.zeros(0)


def _header(t_ns: int, frame_id: str = ""):
    sec, nsec = divmod(t_ns, 1_000_000_000)
    return _HEADER(stamp=_TIME(sec=sec, nanosec=nsec), frame_id=frame_id)


def _joint_state(t_ns, names, position, velocity=_EMPTY, effort=_EMPTY, frame_id=""):
    return _JS(header=_header(t_ns, frame_id), name=list(names),
               position=np.asarray(position, dtype=float),
               velocity=np.asarray(velocity, dtype=float),
               effort=np.asarray(effort, dtype=float))


class OfflineBag:
    """Writes one sample's contract messages to a :class:`BagWriter` at the sample time."""

    def __init__(self, bag: BagWriter, command_topic: str):
        self.bag = bag
        self.command_topic = bag_topic(command_topic)
        for topic, msgtype in CONTRACT_TOPICS.items():
            if topic.startswith("commands/") and bag_topic(topic) != self.command_topic:
                continue
            bag.add_topic(bag_topic(topic), msgtype, [CONTRACT_QOS])

    def _write(self, topic: str, t_ns: int, msg) -> None:
        self.bag.write(topic, t_ns, TYPESTORE.serialize_cdr(msg, msg.__msgtype__))

    def plant_sample(self, t_ns: int, plant, x: np.ndarray, u_applied: np.ndarray) -> None:
        """/clock, ground truth, wrench and joint_states of sample k (as the plant node)."""
        sec, nsec = divmod(t_ns, 1_000_000_000)
        self._write("/clock", t_ns, _CLOCK(clock=_TIME(sec=sec, nanosec=nsec)))
        names, q_true, dq_true = plant.ground_truth(x)
        self._write("/ground_truth/joint_states", t_ns,
                    _joint_state(t_ns, names, q_true, dq_true, u_applied))
        w = plant.wrench(t_ns * 1e-9, x)
        self._write("/wrench", t_ns, _WRENCH(header=_header(t_ns, plant.wrench_frame), wrench=_W(
            force=_V3(x=w[0], y=w[1], z=w[2]), torque=_V3(x=w[3], y=w[4], z=w[5]))))
        q, dq = plant.measure(x)
        self._write("/joint_states", t_ns, _joint_state(t_ns, plant.joint_names, q, dq,
                                                        u_applied))

    def controller_sample(self, t_ns: int, joint_names, signal_labels, out) -> None:
        """Command, reference and controller/state answering sample k (as the controller)."""
        self._write(self.command_topic, t_ns, _F64(layout=_LAYOUT(dim=[], data_offset=0),
                                                   data=np.asarray(out.u, dtype=float)))
        self._write("/reference", t_ns, _joint_state(t_ns, joint_names, out.desired.q,
                                                     out.desired.dq))
        self._write("/controller/state", t_ns, _joint_state(t_ns, signal_labels, out.signals))
