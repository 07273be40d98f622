"""The in-process control loop node's settings (``control_loop``), on their own so that a
scenario can validate them without the loop's code (which imports the compiled core, which
imports the scenario)."""
from __future__ import annotations

from dataclasses import dataclass

from robotctl_ros.params import REQUIRED, spec
from robotctl_ros.realtime import RealtimeParams

#: the ``hardware`` of the in-process loop that is the scenario's simulated plant
SIMULATED = "simulated"


@dataclass(frozen=True)
class LoopNodeParams:
    scenario: str = spec(REQUIRED, "the scenario params file: its controller (and observer) "
                         "sections give the law, its plant_sim section the simulated arm")
    hardware: str = spec(SIMULATED, "simulated: the scenario's plant; or module:Class, a "
                         "HardwareInterface subclass built by Class.from_scenario(scenario)")
    duration_s: float = spec(0.0, "stop after this long (0: run until stopped)", unit="s",
                             low=0.0)
    telemetry_rate_hz: float = spec(200.0, "telemetry rate: every round(sample rate / this) "
                                    "samples (at most the sample rate)", unit="Hz", low=0.0,
                                    strict_low=True)
    wait_for_subscribers: int = spec(0, "start once joint_states, the commands, reference "
                                     "and controller/state each have this many subscribers "
                                     "(a recorder: 1), matched for 0.5 s", low=0)
    cpu: int = spec(-1, "pin the loop's process to this CPU and its telemetry process to the "
                    "others (-1: no pinning)", low=-1)
    realtime: RealtimeParams = spec(RealtimeParams, "OS real-time setup and the overload "
                                    "guard (spin_us unused: the loop busy-waits)")
