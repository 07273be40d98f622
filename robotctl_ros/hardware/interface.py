"""What a hardware driver wraps: the arm's I/O in ros2_control's read()/write() shape (pure: no
ROS), and the driver's parameters.

A driver loop at ``rate_hz`` calls :meth:`HardwareInterface.read` on each tick and publishes the
result as ``joint_states`` stamped with the wall clock; each command that arrives is handed to
:meth:`HardwareInterface.write` at once and held (zero-order hold) until the next; without a
valid command for ``command_timeout_s`` the driver writes :meth:`HardwareInterface.safe_command`
(its watchdog: the controller process may die, the network may drop).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robotctl_ros.errors import RobotctlError
from robotctl_ros.params import REQUIRED, spec
from robotctl_ros.qos import InputQos, SensorQos
from robotctl_ros.realtime import RealtimeParams


class HardwareError(RobotctlError, RuntimeError):
    """The arm cannot be read or written (a lost connection, an impossible time step); the loop
    that drives it stops with the message, the safe command written where it still can be."""


class HardwareInterface:
    """One arm, as the in-process control loop and the example driver drive it: read one
    sample, write one command (the ``read()`` / ``write()`` shape of ros2_control's hardware
    interfaces, docs/hardware.md).

    Attributes
    ----------
    joint_names : tuple of str
        The names ``joint_states`` carries, in command order.
    command_kind : {"effort", "voltage"}
        N·m or N per joint; V per motor.
    actuated : tuple of bool or None
        Per joint whether an actuator drives it (None: all).
    velocity_sensors, wrench_sensor : bool
        Whether :meth:`read` gives rates, and :meth:`read_wrench` a measured wrench (in
        ``wrench_frame``).
    has_truth : bool
        Whether :meth:`truth` knows the true state (a simulator).

    Methods
    -------
    read(t_ns)
        (q, q̇ or None, effort) at t_ns [ns].
    write(u, t_ns)
        Apply u until the next write.
    safe_command()
        What to apply when the loop stops (zeros by default).

    Examples
    --------
    ::

        class MyArm(HardwareInterface):
            joint_names = ("shoulder", "elbow")

            def read(self, t_ns):
                return q, dq, effort

            def write(self, u, t_ns):
                ...
    """

    joint_names: tuple[str, ...]
    command_kind: str = "effort"
    #: per joint, whether an actuator drives it (None: all; a command for an undriven one
    #: must be 0)
    actuated: tuple[bool, ...] | None = None
    #: whether :meth:`read_wrench` measures the contact wrench (a force/torque sensor), and
    #: the frame it is given in
    wrench_sensor: bool = False
    wrench_frame: str = ""
    output_labels: tuple[str, ...] = ()
    #: whether :meth:`truth` knows the true state (a simulator)
    has_truth: bool = False
    #: whether :meth:`read` gives velocities (else None, and joint_states carries none)
    velocity_sensors: bool = True

    @classmethod
    def from_scenario(cls, path: str) -> HardwareInterface:
        """The arm for the scenario file ``path`` (the in-process loop's ``hardware``
        parameter builds it this way); by default ``cls()``: your class knows its arm."""
        return cls()

    def read(self, t_ns: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions [rad or m], velocities [rad/s or m/s] (None: no rate sensors, then
        ``joint_states`` has no velocity) and the applied effort (or motor currents [A]) at
        wall-clock time ``t_ns``, each (n,); :class:`HardwareError` if the arm cannot be read."""
        raise NotImplementedError

    def write(self, u: np.ndarray, t_ns: int) -> None:
        """Apply command ``u`` (n,), already checked: finite, one entry per joint, at
        ``t_ns``; held until the next write."""
        raise NotImplementedError

    def read_wrench(self, t_ns: int) -> np.ndarray:
        """The contact wrench (6,) [N, N·m] read with the last :meth:`read` (force first),
        for laws that read it; only where :attr:`wrench_sensor` is true."""
        raise NotImplementedError(f"{type(self).__name__} has no force/torque sensor")

    def truth(self) -> tuple[tuple[str, ...], np.ndarray, np.ndarray, np.ndarray] | None:
        """A simulator's true coordinates at the last read (names, positions, rates, and the
        input applied over the period that ended then), published as ground truth; None on
        an arm (only a simulator knows them)."""
        return None

    def outputs(self) -> np.ndarray | None:
        """A simulator's further outputs at the last read, labelled :attr:`output_labels`
        (``plant/outputs``); None on an arm."""
        return None

    def safe_command(self) -> np.ndarray:
        """What the watchdog writes: zero effort or voltage (a real arm: brakes on)."""
        return np.zeros(len(self.joint_names))

    def write_safe_command(self, t_ns: int) -> str:
        """Write :meth:`safe_command` at ``t_ns``; what was done, said (a write that fails,
        a :class:`HardwareError` or the arm's own error, is said, not raised: the caller is
        already stopping or holding the arm)."""
        u = self.safe_command()
        try:
            self.write(u, t_ns)
        except (ArithmeticError, ValueError, RuntimeError) as err:   # (HardwareError too)
            return f"the safe command {u.tolist()} could not be written ({err})"
        return f"the safe command {u.tolist()} written"


@dataclass(frozen=True)
class DriverQos:
    state: SensorQos = spec(SensorQos, "joint_states publisher (a driver's sensor stream)")
    command: InputQos = spec(InputQos, "commands/<effort|voltage> subscription")


@dataclass(frozen=True)
class DriverParams:
    rate_hz: float = spec(1000.0, "joint_states rate (absolute deadlines on the monotonic "
                          "clock)", unit="Hz", low=0.0, strict_low=True, high=100000.0)
    command_timeout_s: float = spec(0.1, "watchdog: after this long without a valid command "
                                    "the safe command is written", unit="s", low=0.0,
                                    strict_low=True)
    toy_scenario: str = spec(REQUIRED, "example driver only: the scenario whose plant_sim.plant "
                             "section is the toy arm standing in for the hardware")
    qos: DriverQos = spec(DriverQos, "QoS of the driver's topics")
    realtime: RealtimeParams = spec(RealtimeParams, "deadline loop and OS real-time setup")
