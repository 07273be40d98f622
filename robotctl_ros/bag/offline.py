"""The offline runner's bag: per sample, the same messages the plant and controller nodes
publish (same topics, types, stamps and values), CDR-encoded without rclpy (:mod:`.cdr`).
``test_bags.py`` checks that an offline bag and a lockstep ROS bag decode to the same values."""
from __future__ import annotations

import numpy as np

from robotctl_ros.bag import cdr, changes
from robotctl_ros.bag.contract import CONTRACT_QOS, CONTRACT_TOPICS, bag_topic
from robotctl_ros.bag.sample import plant_messages
from robotctl_ros.bag.writer import BagWriter


class OfflineBag:
    """Writes one sample's contract messages to a :class:`BagWriter` at the sample time."""

    def __init__(self, bag: BagWriter, command_topic: str, topics: list[str],
                 joint_names: tuple[str, ...]):
        """``joint_names``: the controller's joints, the order (and label) of its commands."""
        self.bag = bag
        self.command_topic = bag_topic(command_topic)
        self.command_label = cdr.joint_label(joint_names)
        self._out = cdr.Templates()
        for topic in topics:
            bag.add_topic(bag_topic(topic), CONTRACT_TOPICS[topic], [CONTRACT_QOS])

    def plant_sample(self, t_ns: int, plant, x: np.ndarray, u_applied: np.ndarray,
                     q: np.ndarray, dq: np.ndarray | None, work=None) -> None:
        """What the plant node publishes for sample k (:func:`.sample.plant_messages`;
        ``work``: the simulator's scratch of the plant's kernels)."""
        for topic, data in plant_messages(self._out, plant, t_ns, t_ns, x, u_applied, q, dq,
                                          work=work):
            self.bag.write(bag_topic(topic), t_ns, data)

    def parameter_change(self, t_ns: int, node: str, values: dict) -> None:
        """A scheduled change taking effect at sample time ``t_ns`` (as the node publishes
        it, :mod:`.changes`)."""
        self.bag.write(bag_topic(changes.TOPIC), t_ns, changes.encode(t_ns, f"/{node}", values))

    def markers(self, t_ns: int, frame: bytes) -> None:
        """A robot_markers frame (as the plant node)."""
        self.bag.write("/robot_markers", t_ns, frame)

    def observer_sample(self, t_ns: int, joint_names, q, dq_est, effort) -> None:
        """observer/joint_states of sample k (as the observer node)."""
        self.bag.write("/observer/joint_states", t_ns,
                       cdr.joint_state(t_ns, joint_names, q, dq_est, effort))

    def controller_sample(self, t_ns: int, reference_names, signal_labels, out) -> None:
        """Command, reference and controller/state answering sample k (as the controller)."""
        write = self.bag.write
        write(self.command_topic, t_ns, cdr.float64_multi_array(out.u, self.command_label))
        write("/reference", t_ns, cdr.joint_state(t_ns, reference_names, out.desired.q,
                                                  out.desired.dq))
        write("/controller/state", t_ns, cdr.joint_state(t_ns, signal_labels, out.signals))
