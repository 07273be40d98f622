"""What a plant publishes for one sample, in order: the one definition the plant node and the
offline bag both use (so a new plant topic is one edit here, and the contract in
:mod:`.contract`). The messages are CDR bytes from :class:`~robotctl_ros.bag.cdr.Templates`;
topics are the contract's relative names (``/clock`` is absolute)."""
from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from robotctl_ros.bag import cdr


def plant_topics(plant, *, wrench: bool = True, truth: bool = True,
                 clock: bool = True) -> list[str]:
    """The topics of :func:`plant_messages` for ``plant``, in its order (the compiled loop's
    bulk encoder writes its blocks in this order)."""
    return (["joint_states"] + ["wrench"] * wrench
            + (["ground_truth/joint_states"] + ["plant/outputs"] * bool(plant.output_labels))
            * truth + ["/clock"] * clock)


def plant_messages(out: cdr.Templates, plant, t_ns: int, stamp_ns: int, x: np.ndarray,
                   u_applied: np.ndarray, q: np.ndarray, dq: np.ndarray | None, *,
                   wrench: bool = True, truth: bool = True, clock: bool = True,
                   work=None) -> Iterator[tuple[str, bytes]]:
    """Sample k at simulated time ``t_ns`` [ns], stamped ``stamp_ns``: the controller's inputs
    first (``joint_states``: the measured q, q̇ and the effort; ``wrench``), then the
    telemetry (``ground_truth/joint_states`` and ``plant/outputs``, then ``/clock`` of the
    simulated time). ``wrench``, ``truth``, ``clock``: whether this sample carries them (the
    realtime plant publishes them at their own rates, or not at all); ``work``: the
    simulator's scratch of the plant's kernels."""
    t = t_ns * 1e-9
    yield "joint_states", out.joint_state("state", plant.joint_names, stamp_ns, q, dq,
                                          plant.measured_effort(x, u_applied))
    if wrench:
        yield "wrench", out.wrench(stamp_ns, plant.wrench(t, x, work), plant.wrench_frame)
    if truth:
        names, q_true, dq_true = plant.ground_truth(x, work)
        yield "ground_truth/joint_states", out.joint_state("truth", names, stamp_ns, q_true,
                                                           dq_true, u_applied)
        if plant.output_labels:
            yield "plant/outputs", out.joint_state("outputs", plant.output_labels, stamp_ns,
                                                   plant.outputs(t, x, work))
    if clock:
        yield "/clock", cdr.clock(t_ns)
