"""A toy arm standing in for hardware in the example driver: a simulated plant integrated over
the wall-clock time that really passes between reads (RK4 steps of at most 1 ms, the command
held), with its brakes on until the first command: the state stands still and its time does not
run before that, as a real arm waits for its controller. A command acts from the moment it
arrives, as on a physical actuator: the loop's delay (state measured to command applied) acts
on the arm. Replace this class by your arm's I/O."""
from __future__ import annotations

import math

import numpy as np

from plant_sim.plants import PLANTS, Plant
from robotctl_ros.hardware.interface import HardwareError, HardwareInterface
from robotctl_ros.paramfile import load_params_file
from robotctl_ros.params import ParameterError

MAX_STEP_NS = 1_000_000
MAX_GAP_NS = 10_000_000_000    # the longest time integrated at once (10 s)


class ToyArm(HardwareInterface):
    def __init__(self, plant: Plant):
        self.plant = plant
        self.joint_names = plant.joint_names
        self.command_kind = plant.input_kind
        self.x = plant.initial_state()
        self.u = np.zeros(plant.n)
        self._t0_ns: int | None = None     # brakes released at the first write
        self._t_ns = 0                     # plant time of x [ns since release]
        self._work = plant.make_work(self.x.size)        # the plant kernels' scratch
        plant.integrate(0.0, self.x, self.u, 1e-9, 1, self._work)   # kernels loaded now

    @classmethod
    def from_scenario(cls, path: str) -> ToyArm:
        """The plant of a scenario file's ``plant_sim.plant`` section."""
        flat = load_params_file(path).get("plant_sim", {})
        section = {k: v for k, v in flat.items() if k.startswith("plant.")}
        if not section:
            raise ParameterError("toy_scenario", f"{path} has no plant_sim.plant section")
        plant_cls, params = PLANTS.build_section(section, "plant", set())
        return cls(plant_cls(params))

    def _advance(self, t_ns: int) -> None:
        if self._t0_ns is None:
            return
        target = t_ns - self._t0_ns
        dt = target - self._t_ns
        if dt <= 0:
            return
        if dt > MAX_GAP_NS:
            raise HardwareError(f"toy arm: {dt * 1e-9:.3g} s since its last read or write "
                                f"(at most {MAX_GAP_NS * 1e-9:g} s are integrated): stamps from "
                                f"two clocks?")
        steps = math.ceil(dt / MAX_STEP_NS)
        self.x = self.plant.integrate(self._t_ns * 1e-9, self.x, self.u, dt * 1e-9, steps,
                                      self._work)
        self._t_ns = target

    def read(self, t_ns):
        self._advance(t_ns)
        q, dq = self.plant.measure(self.x)
        return q, dq, self.plant.measured_effort(self.x, self.u)

    def write(self, u, t_ns):
        if self._t0_ns is None:
            self._t0_ns = t_ns
        self._advance(t_ns)
        self.u = np.array(u, dtype=float)
