"""The in-process loop's hardware and cycle from its parameters: the scenario's simulated arm
(one compiled call per sample where the scenario has kernels) or a user's
:class:`~robotctl_ros.hardware.interface.HardwareInterface` subclass."""
from __future__ import annotations

import importlib

from robotctl_ros.compiled import unsupported
from robotctl_ros.hardware.cycle import CompiledCycle, ControlCycle
from robotctl_ros.hardware.interface import HardwareInterface
from robotctl_ros.hardware.loop_params import SIMULATED
from robotctl_ros.hardware.simulated import SimulatedArm
from robotctl_ros.params import ParameterError
from robotctl_ros.sampling import period_ns


def build_hardware(spec_: str, scenario: str) -> HardwareInterface:
    """``simulated`` or ``module:Class`` -> the hardware, or a ParameterError on ``hardware``."""
    if spec_ == SIMULATED:
        return SimulatedArm.from_scenario(scenario)
    module, _, name = spec_.partition(":")
    try:
        cls = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError, ValueError) as err:
        raise ParameterError("hardware", f"'{spec_}': cannot import it ({err}); expected "
                             f"'{SIMULATED}' or module:Class") from None
    if not (isinstance(cls, type) and issubclass(cls, HardwareInterface)):
        raise ParameterError("hardware", f"'{spec_}' is not a HardwareInterface subclass")
    return cls.from_scenario(scenario)


def build_cycle(hardware: str, path: str, scenario, parts) -> CompiledCycle | ControlCycle:
    """The per-sample cycle of the ``scenario`` loaded from ``path`` (its built ``parts``) on
    ``hardware``:
    compiled for the simulated arm where the scenario can be, else read -> update -> write
    around the hardware's Python calls."""
    if hardware == SIMULATED and unsupported(scenario, parts) is None:
        return CompiledCycle(scenario, parts)
    return ControlCycle(build_hardware(hardware, path), parts.loop,
                        parts.observer, scenario.run.controller_input,
                        period_ns(parts.loop.params.period_s))
