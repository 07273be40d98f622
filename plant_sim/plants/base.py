"""What every simulated plant provides to the simulator and the plant node."""
from __future__ import annotations

from typing import ClassVar

import numpy as np

from robotctl_ros.registry import Registry


class Plant:
    """A continuous-time plant ẋ = f(t, x, u) with what its sensors measure.

    Subclasses set ``Params`` (a schema), ``input_kind`` ("effort" [N·m / N] or "voltage" [V]),
    and implement :meth:`derivative`, :meth:`initial_state`, :meth:`measure`.
    """

    Params: ClassVar[type]
    kind: ClassVar[str]
    input_kind: ClassVar[str] = "effort"
    wrench_frame: ClassVar[str] = "tool0"  # frame of the wrench topic's force

    def __init__(self, params):
        self.params = params
        self.joint_names: tuple[str, ...] = tuple(params.joint_names)
        self.n = len(self.joint_names)

    def initial_state(self) -> np.ndarray:
        raise NotImplementedError

    def derivative(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def measure(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """What the joint sensors give: positions and velocities, each (n,)."""
        raise NotImplementedError

    def ground_truth(self, x: np.ndarray) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
        """The full true state as (names, positions, velocities), for evaluation only."""
        q, dq = self.measure(x)
        return self.joint_names, q, dq

    def wrench(self, t: float, x: np.ndarray) -> np.ndarray:
        """External force and torque at the end effector, (fx, fy, fz, tx, ty, tz) [N, N·m]."""
        return np.zeros(6)


PLANTS: Registry[Plant] = Registry("plant")
