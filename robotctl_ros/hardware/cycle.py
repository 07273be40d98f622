"""One sample of the in-process control loop, ros2_control's read → update → write (pure: no
ROS): the hardware's sensors at deadline k, the observer's estimate where the scenario has one,
the reference and the law at t_k = k·T, the command checked as a plant checks it, written to
the hardware. The offline runner takes the same steps in the same order
(:func:`robotctl_ros.runner.simulate`), so on the simulated arm the two agree bit for bit."""
from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from plant_sim.simulator import check_command
from robotctl_ros.control.base import ControlLawError
from robotctl_ros.control.loop import ControlLoop, ControlOutput
from robotctl_ros.hardware.interface import HardwareInterface
from robotctl_ros.hardware.simulated import SimulatedArm
from robotctl_ros.observers import Observer
from robotctl_ros.params import ParameterError
from robotctl_ros.reference import Desired
from robotctl_ros.reference.joint_trajectory import TrajectoryRefused
from robotctl_ros.sampling import seconds


@dataclass
class CycleSample:
    """What one sample read, estimated and commanded (the telemetry of sample k)."""

    q: np.ndarray               # measured positions [rad, m]
    dq: np.ndarray | None       # measured rates (None: no rate sensors)
    effort: np.ndarray          # applied effort read back
    wrench: np.ndarray | None   # contact wrench (where the law reads it, or telemetry)
    dq_est: np.ndarray | None   # the observer's rate estimate (observer's joints)
    truth: tuple | None         # a simulator's (names, q, q̇, u applied) at the sample
    outputs: np.ndarray | None  # a simulator's further outputs (telemetry)
    out: ControlOutput          # command, reference sample, law signals
    u: np.ndarray               # the command written (checked)


class ControlCycle:
    def __init__(self, hw: HardwareInterface, loop: ControlLoop,
                 observer: Observer | None, controller_input: str,
                 period_ns: int):
        law = loop.law
        if tuple(hw.joint_names) != tuple(loop.joint_names):
            raise ParameterError("hardware", f"{type(hw).__name__} drives "
                                 f"{list(hw.joint_names)}, the law {list(loop.joint_names)} "
                                 f"(same joints, same order)")
        if hw.command_kind != law.output:
            raise ParameterError("hardware", f"{type(hw).__name__} takes {hw.command_kind}, "
                                 f"law '{law.kind}' commands {law.output}")
        if "wrench" in law.reads and not hw.wrench_sensor:
            raise ParameterError("hardware", f"law '{law.kind}' reads the contact wrench; "
                                 f"{type(hw).__name__} has no force/torque sensor")
        if controller_input == "ground_truth/joint_states" and not hw.has_truth:
            raise ParameterError("robotctl.controller_input", "the controller reads the true "
                                 f"state, which {type(hw).__name__} (not a simulator) does "
                                 f"not know")
        if controller_input == "observer/joint_states" and observer is None:
            raise ParameterError("robotctl.controller_input", "no observer section")
        self.hw = self.arm = hw
        self.loop, self.observer = loop, observer
        self.source = controller_input
        self.period_ns = period_ns
        self.topic = f"commands/{law.output}"
        if observer is not None:
            names = list(hw.joint_names)
            self.obs_idx = [names.index(j) for j in observer.joint_names]
            self._est_idx = [list(observer.joint_names).index(j) for j in loop.joint_names]

    def stop(self, stamp_ns: int) -> str:
        """Write the hardware's safe command; what was done, said."""
        return self.hw.write_safe_command(stamp_ns)

    def prepare(self, scenario) -> tuple:
        """What :meth:`adopt` swaps in for a scenario of changed values, built now (outside
        the loop's deadlines): its controller, its simulated plant, its observer."""
        simulated = isinstance(self.hw, SimulatedArm)
        return (scenario.controller(), scenario.plant()[1] if simulated else None,
                scenario.observer())

    def adopt(self, prepared: tuple) -> None:
        """Run on with changed values from the next sample (states kept)."""
        loop, plant, observer = prepared
        self.loop.adopt(loop)
        if plant is not None:
            self.hw.adopt(plant)
        if observer is not None:
            self.observer.adopt(observer)

    def warm_up(self) -> None:
        """One sample on copies of the law, the observer and (a simulator) the arm, so that
        every kernel is loaded before the deadlines start (the first call of each costs
        milliseconds); nothing of it is kept, nothing is written to a real arm."""
        loop, observer = copy.deepcopy(self.loop), copy.deepcopy(self.observer)
        if isinstance(self.hw, SimulatedArm):
            trial = ControlCycle(copy.deepcopy(self.hw), loop, observer, self.source,
                                 self.period_ns)
            try:
                trial.step(0, 0, telemetry=True)
            except (ControlLawError, ValueError, ArithmeticError):
                pass
            return
        z = np.zeros(len(self.hw.joint_names))
        if observer is not None:
            observer.step(0, z[self.obs_idx], 0.0)
        try:
            loop.step(0.0, z, z, z, np.zeros(6))
        except ControlLawError:
            pass

    def put_telemetry(self, ring, fields, k: int, flags: int, sample: CycleSample) -> None:
        """Sample k's telemetry row into ``ring`` (a
        :class:`~robotctl_ros.hardware.telemetry.TelemetryRing` of ``fields``' layout)."""
        ring.put(fields.row(k, flags, sample))

    def step(self, k: int, stamp_ns: int, telemetry: bool = False) -> CycleSample:
        """Sample k (deadline k, stamped ``stamp_ns``); with ``telemetry`` also what the
        hardware reports beyond the law's inputs (read before the write). Raises what stops
        the loop: a CommandError (a non-finite command), a ControlLawError, a PlantDiverged."""
        hw, loop, law = self.hw, self.loop, self.loop.law
        t_ns = k * self.period_ns
        t = seconds(t_ns)
        q, dq, effort = hw.read(stamp_ns)
        truth = hw.truth() if telemetry or self.source == "ground_truth/joint_states" else None
        outputs = hw.outputs() if telemetry else None
        dq_est = None
        if self.observer is not None:
            x_hat = self.observer.step(t_ns, q[self.obs_idx], effort[self.obs_idx[0]])
            dq_est = x_hat[self.observer.n:]
        q_in, dq_in = q, dq
        if self.source == "ground_truth/joint_states":
            q_in, dq_in = truth[1][:len(q)], truth[2][:len(q)]
        elif self.source == "observer/joint_states":
            dq_in = dq_est[self._est_idx]
        wrench = (hw.read_wrench(stamp_ns)
                  if "wrench" in law.reads or (telemetry and hw.wrench_sensor) else None)
        out = loop.step(t, q_in, dq_in, effort, wrench)
        u = check_command(out.u, hw.joint_names, self.topic, hw.actuated)
        hw.write(u, stamp_ns)
        if loop.trajectory is not None and loop.trajectory.due(k + 1):
            self._take_listed(t_ns + self.period_ns)
        return CycleSample(q, dq, effort, wrench, dq_est, truth, outputs, out, u)

    def _take_listed(self, t_next_ns: int) -> None:
        """The listed trajectories due at the next sample, taken behind this one (as the
        controller node takes them; a refusal stops the loop)."""
        refused = self.loop.trajectory.take(t_next_ns, 0).refused
        if refused:
            raise TrajectoryRefused("reference.send_files", refused[0])


class CompiledCycle:
    """:class:`ControlCycle` on the simulated arm as one compiled call per sample (the
    scenario's fused loop, :class:`robotctl_ros.compiled.Stepper`): the same sample the offline
    run computes, bit for bit, in a few microseconds."""

    def __init__(self, scenario, parts=None):
        """``parts``: the scenario's (:meth:`~robotctl_ros.scenario.Scenario.build`), if built
        already."""
        from plant_sim.simulator import Simulator
        from robotctl_ros.compiled import CompiledLoop, Stepper
        self.compiled = CompiledLoop(scenario, parts)
        #: the arm simulated, as a description (names, sensors, plant); its state lives in
        #: the stepper
        self.arm = SimulatedArm(Simulator(self.compiled.plant, self.compiled.sim_params))
        self.stepper = Stepper(self.compiled)
        self.loop = self.compiled.loop
        self.observer = self.compiled.observer
        self.obs_idx = list(range(self.compiled.plant.n))
        self.period_ns = self.compiled.period_ns
        self._index: np.ndarray | None = None

    def warm_up(self) -> None:
        """Load the compiled sample now (a throwaway stepper's sample 0)."""
        from robotctl_ros.compiled import Stepper
        Stepper(self.compiled).step(0)

    def stop(self, stamp_ns: int) -> str:
        return "the simulated arm stopped"

    def prepare(self, scenario):
        """The packed values of a scenario of changed values, built now (outside the loop's
        deadlines)."""
        return self.compiled.pack(0, scenario)

    def adopt(self, packed) -> None:
        """Run on with changed values from the next sample (states kept)."""
        self.stepper.adopt(packed)

    def put_telemetry(self, ring, fields, k: int, flags: int, sample=None) -> None:
        """Sample k's telemetry row, gathered from the record row in one go."""
        if self._index is None:
            self._index = self.telemetry_index(fields)
        ring.put_taken(k, flags, self.stepper.row, self._index)

    def telemetry_index(self, fields) -> np.ndarray:
        """The record row's columns that make a telemetry row after its k and flags (the
        :class:`~robotctl_ros.hardware.telemetry.TelemetryFields` order)."""
        c, plant = self.compiled.columns, self.compiled.plant
        blocks = {"q": ["q"], "dq": ["dq"] if fields.velocity else [], "effort": ["effort"],
                  "wrench": ["wrench"] if fields.wrench else [],
                  "truth_q": ["q_true", "truth_q"], "truth_dq": ["dq_true", "truth_dq"],
                  "u_applied": ["u_applied"], "outputs": ["outputs"] if plant.output_labels
                  else [], "dq_est": ["dq_est"] if fields.observer else [], "u": ["u"],
                  "qd": ["qd"], "dqd": ["dqd"], "signals": ["signals"]}
        index = [i for name, _ in fields.widths()[2:] for col in blocks[name]
                 for i in range(c[col].start, c[col].stop)]
        return np.array(index, dtype=np.intp)

    def step(self, k: int, stamp_ns: int, telemetry: bool = False) -> None:
        """Sample k, into the stepper's record row (:meth:`sample` reads it; ``telemetry``: the
        row holds it all, see :meth:`put_telemetry`)."""
        status = self.stepper.step(k)
        if status:
            raise self.stepper.error(status)

    def sample(self) -> CycleSample:
        """What the last sample read and commanded (views of a copy of the record row)."""
        row, c, plant = self.stepper.row.copy(), self.compiled.columns, self.compiled.plant
        names = self.compiled.truth_names
        truth = (names, np.concatenate([row[c["q_true"]], row[c["truth_q"]]]),
                 np.concatenate([row[c["dq_true"]], row[c["truth_dq"]]]), row[c["u_applied"]])
        desired = Desired(row[c["qd"]], row[c["dqd"]], None)
        return CycleSample(row[c["q"]], row[c["dq"]] if plant.velocity_sensors else None,
                           row[c["effort"]], row[c["wrench"]],
                           row[c["dq_est"]] if self.observer is not None else None, truth,
                           row[c["outputs"]] if plant.output_labels else None,
                           ControlOutput(row[c["u"]], desired, row[c["signals"]]), row[c["u"]])


def telemetry_every(rate_hz: float, period_ns: int) -> int:
    """Samples between two telemetry samples: the sample rate over ``rate_hz``, rounded, ≥ 1."""
    return max(1, round(1e9 / (period_ns * rate_hz)))
