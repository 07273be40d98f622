"""The scenario's simulated plant as a hardware interface, for the in-process loop: read()
measures x_k (the simulator's sensors and faults), write(u) integrates one period with u held.
Its time is the loop's sample count (k·T; a deadline the loop skips delays it, and is counted
by the loop), so a run equals the offline run of the same scenario sample for sample."""
from __future__ import annotations

import numpy as np

from plant_sim.simulator import Simulator
from robotctl_ros.hardware.interface import HardwareInterface
from robotctl_ros.sampling import seconds


class SimulatedArm(HardwareInterface):
    wrench_sensor = True
    has_truth = True

    def __init__(self, sim: Simulator):
        self.sim = sim
        self.plant = sim.plant
        self.joint_names = self.plant.joint_names
        self.command_kind = self.plant.input_kind
        self.actuated = self.plant.actuated
        self.wrench_frame = self.plant.wrench_frame
        self.output_labels = self.plant.output_labels
        self.velocity_sensors = self.plant.velocity_sensors

    def adopt(self, plant) -> None:
        """The simulated arm's values changed (a step in the true plant), its state kept."""
        self.sim.adopt(plant)
        self.plant = plant

    @classmethod
    def from_scenario(cls, path: str) -> SimulatedArm:
        from robotctl_ros.scenario import load_scenario
        sim_params, plant = load_scenario(path).plant()
        return cls(Simulator(plant, sim_params))

    def read(self, t_ns: int):
        sim = self.sim
        q, dq = sim.measure()
        return q, dq, self.plant.measured_effort(sim.x, sim.u_applied)

    def read_wrench(self, t_ns: int) -> np.ndarray:
        return self.plant.wrench(seconds(self.sim.t_ns), self.sim.x, self.sim.work)

    def truth(self):
        names, q, dq = self.plant.ground_truth(self.sim.x, self.sim.work)
        return names, q, dq, self.sim.u_applied

    def outputs(self) -> np.ndarray | None:
        if not self.output_labels:
            return None
        return self.plant.outputs(seconds(self.sim.t_ns), self.sim.x, self.sim.work)

    def write(self, u: np.ndarray, t_ns: int) -> None:
        self.sim.advance(u)
