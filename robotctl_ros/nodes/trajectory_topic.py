"""The controller node's trajectory input, where its reference is a ``trajectory``: the
``~/joint_trajectory`` subscription (``trajectory_msgs/JointTrajectory``, the joint trajectory
controller's topic: raw bytes, decoded and checked by
:mod:`robotctl_ros.reference.joint_trajectory`), each trajectory taken behind the next sample
answered (:class:`robotctl_ros.control.trajectories.TrajectoryFollower`) and published as
taken on ``controller/trajectory`` (stamped with the time it starts: what the recorder
records). A refused trajectory is said in one line naming the field, and the motion goes on."""
from __future__ import annotations

from trajectory_msgs.msg import JointTrajectory

from robotctl_ros.bag.contract import TRAJECTORY_TOPIC
from robotctl_ros.kernels.steps import ORIGIN_NS
from robotctl_ros.reference.joint_trajectory import TrajectoryRefused, from_cdr

GOES_ON = "trajectory refused, the current motion goes on"


class TrajectoryTopic:
    """The subscription and the record of the trajectories of one controller node."""

    def __init__(self, node):
        self.node, self.follower = node, node.loop.trajectory
        qos = node.loop.params.qos.trajectory
        self.sub = node.subscribe(JointTrajectory, "~/joint_trajectory", self.on_message, qos,
                                  "qos.trajectory.reliability", raw=True)
        self.pub = node.advertise(JointTrajectory, TRAJECTORY_TOPIC, qos,
                                  "qos.trajectory.reliability")

    def on_message(self, raw: bytes) -> None:
        topic, log = self.sub.topic_name, self.node.get_logger()
        if not self.node.active:
            log.error(f"{topic}: the controller is not active (activate it first); {GOES_ON}")
            return
        try:
            self.follower.receive(from_cdr(raw))
        except TrajectoryRefused as err:
            log.error(f"{topic}: {err}; {GOES_ON}")

    def after(self, stamp_ns: int) -> None:
        """Behind the sample stamped ``stamp_ns``: the trajectories due taken, each published
        as taken and logged; the refused ones said."""
        step = self.node.loop.stepper
        origin = int(step.proto[ORIGIN_NS])
        t_next = stamp_ns - origin + step.period_ns
        if not self.follower.due(t_next // step.period_ns):
            return
        taken = self.follower.take(t_next, origin)
        log = self.node.get_logger()
        for msg in taken.taken:
            self.pub.publish(msg.to_cdr())
            t_c = (msg.stamp_ns - origin) * 1e-9
            log.info(f"{self.sub.topic_name}: trajectory of {list(msg.joint_names)}, "
                     f"{msg.positions.shape[0]} points, from t = {t_c:.6f} s")
        for why in taken.refused:
            log.error(f"{self.sub.topic_name}: {why}; {GOES_ON}")

    def status(self) -> dict[str, str]:
        f = self.follower
        return {"trajectories_received": str(f.received), "trajectories_refused": str(f.refused),
                "last_trajectory_refusal": f.last_refusal or "none"}

    def close(self) -> None:
        self.node.destroy_subscription(self.sub)
        self.node.destroy_publisher(self.pub)
