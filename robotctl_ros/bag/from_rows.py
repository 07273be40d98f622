"""A compiled run's bag, written from its record rows
(:meth:`robotctl_ros.compiled.CompiledLoop.run_rows`): the contract messages the per-sample
runner writes (same topics, stamps, bytes and order per sample), encoded in bulk, with the
robot_markers frames between the samples they belong to.
"""
from __future__ import annotations

import numpy as np

from robotctl_ros.bag import cdr
from robotctl_ros.bag.contract import NODE_ONLY_TOPICS, bag_topic
from robotctl_ros.bag.offline import OfflineBag
from robotctl_ros.bag.sample import plant_topics
from robotctl_ros.bag.writer import BagWriter
from robotctl_ros.visual.markers import RobotScene


def write_rows(bag: BagWriter, compiled, rec: np.ndarray) -> None:
    """Write the rows ``rec`` of the compiled loop ``compiled`` (a
    :class:`~robotctl_ros.compiled.CompiledLoop`: its scenario, plant, control loop, observer
    and record columns) to ``bag``."""
    plant, loop, c = compiled.plant, compiled.loop, compiled.columns
    sink = OfflineBag(bag, f"commands/{plant.input_kind}",
                      [t for t in compiled.scenario.topics(parts=compiled.parts)
                       if t not in NODE_ONLY_TOPICS],
                      loop.joint_names)
    n = len(rec)
    stamps = np.arange(n, dtype=np.int64) * compiled.period_ns
    js = cdr.joint_state_block
    blocks = {
        "joint_states": lambda: js(stamps, plant.joint_names, rec[:, c["q"]],
                                   rec[:, c["dq"]] if plant.velocity_sensors else None,
                                   rec[:, c["effort"]]),
        "wrench": lambda: cdr.wrench_stamped_block(stamps, rec[:, c["wrench"]],
                                                   plant.wrench_frame),
        "ground_truth/joint_states": lambda: js(stamps, compiled.truth_names,
                                                *compiled.truth(rec), rec[:, c["u_applied"]]),
        "plant/outputs": lambda: js(stamps, plant.output_labels, rec[:, c["outputs"]]),
        "/clock": lambda: cdr.clock_block(stamps)}
    # the plant's messages of each sample as the per-sample writers send them
    # (bag.sample.plant_topics: one definition of which, in which order)
    messages = [(bag_topic(t), blocks[t]()) for t in plant_topics(plant)]
    if compiled.observer is not None:
        messages.append(("/observer/joint_states", js(
            stamps, compiled.observer.joint_names, rec[:, c["q"]], rec[:, c["dq_est"]],
            rec[:, c["effort"]])))
    messages += [
        (sink.command_topic, cdr.float64_multi_array_block(rec[:, c["u"]],
                                                            sink.command_label)),
        ("/reference", js(stamps, loop.reference_names, rec[:, c["qd"]], rec[:, c["dqd"]])),
        ("/controller/state", js(stamps, loop.signal_labels, rec[:, c["signals"]])),
    ]
    scene = RobotScene(plant, compiled.sim_params.markers, compiled.period_ns)
    frames = range(0, n, scene.every) if scene.enabled else range(0)
    start = 0
    for k in frames:
        bag.write_rows(stamps[start:k + 1], [(t, m[start:k + 1]) for t, m in messages])
        start = k + 1
        x = rec[k, c["x"]]
        sink.markers(int(stamps[k]), scene.frame(int(stamps[k]), x[:plant.n],
                                                 rec[k, c["wrench"]],
                                                 (loop.reference_names, rec[k, c["qd"]])))
    bag.write_rows(stamps[start:], [(t, m[start:]) for t, m in messages])
