"""Identification end to end on simulated arms whose plant URDF differs from the nominal one
(link masses and inertias scaled by 0.7-1.3, joint friction present): an excitation designed
for the nominal model, recorded offline; ``identify`` from the bag: noise-free the base
parameters are the plant's, with sensor noise within a few percent and the held-out torque
predicted within 5 %; computed torque with the identified model tracks the shipped via points
at least 5x better than with the nominal one. Bad input refused in one line."""
from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from conftest import CONFIG
from robotctl_ros.bag import cdr
from robotctl_ros.bag.contract import CONTRACT_QOS
from robotctl_ros.bag.writer import BagWriter
from robotctl_ros.cli import main
from robotctl_ros.identify.commands import excite, identify
from robotctl_ros.identify.data import DataError
from robotctl_ros.identify.regressor import ChainRegressor
from robotctl_ros.paramfile import resolve_path
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario, with_overrides

pytestmark = pytest.mark.compile_heavy

ARMS = {"panda": ("panda_computed_torque", "package://robotctl_ros/arms/panda.urdf"),
        "ur5e": ("ur5e_computed_torque", "package://robotctl_ros/arms/ur5e.urdf")}
#: ||β̂ - β|| / ||β|| noise-free, measured: Panda 7e-7, UR5e 1.9e-6 (docs/identification.md:
#: what remains is the sampled record's, the plant's exact-sign friction switching inside a
#: period)
NOISE_FREE = {"panda": 1e-6, "ur5e": 3e-6}
NOISE_RAD = 1e-4           # position noise σ [rad] of the noisy runs


def perturbed(text: str, seed: int) -> str:
    """Every link's mass and inertia scaled by one factor in [0.7, 1.3] (the centre of mass
    kept: still a body), each joint given viscous and Coulomb friction."""
    rng = np.random.default_rng(seed)
    robot = ET.fromstring(text)
    for link in robot.findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        f = rng.uniform(0.7, 1.3)
        mass = inertial.find("mass")
        mass.set("value", repr(float(mass.get("value")) * f))
        inertia = inertial.find("inertia")
        for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            inertia.set(key, repr(float(inertia.get(key)) * f))
    for joint in robot.findall("joint"):
        if joint.get("type") != "fixed":
            dyn = joint.find("dynamics")
            if dyn is None:
                dyn = ET.SubElement(joint, "dynamics")
            dyn.set("damping", repr(rng.uniform(0.2, 1.0)))
            dyn.set("friction", repr(rng.uniform(0.2, 1.0)))
    return ET.tostring(robot, encoding="unicode")


def _record(scenario, path, duration=None):
    bag = BagWriter(path)
    try:
        simulate(scenario, duration, bag=bag)
    finally:
        bag.close()
    return path


class Arm:
    """One arm's plant, its runs and their identifications (made once per module)."""

    def __init__(self, name: str, tmp):
        config, urdf = ARMS[name]
        self.name, self.urdf, self.tmp = name, urdf, tmp
        plant = tmp / "plant.urdf"
        plant.write_text(perturbed(resolve_path(urdf, "urdf").read_text(), seed=7))
        self.plant_urdf = plant
        self.via = with_overrides(load_scenario(CONFIG / f"{config}.yaml"), "plant_sim",
                                  {"plant.model.urdf": str(plant)})
        self.via.write_params_file(tmp / "via.yaml")
        self.via = load_scenario(tmp / "via.yaml")
        self.cond = excite(self.via, tmp / "excite.yaml", 10.0, 2, 5, 6.0, iterations=40)
        self.excitation = load_scenario(tmp / "excite.yaml")
        self.root, self.tip = (self.via.nodes["controller"][f"nominal.{k}"]
                               for k in ("root_link", "tip_link"))
        truth = self.via.plant()[1].model           # (the plant's URDF and armature)
        self.theta_true = ChainRegressor.of(truth).parameters(truth)

    def noisy(self, scenario, seed):
        return with_overrides(scenario, "plant_sim", {"faults.sensor_noise_std": [NOISE_RAD],
                                                      "faults.seed": seed})

    def identify(self, bag, out, **kw):
        return identify(bag, self.urdf, self.root, self.tip, out, **kw)

    def error(self, result) -> float:
        """||β̂ - β|| / ||β|| against the plant's base parameters."""
        beta = result.base.beta(self.theta_true)
        return float(np.linalg.norm(result.fit.beta - beta) / np.linalg.norm(beta))


@pytest.fixture(scope="module", params=list(ARMS))
def arm(request, tmp_path_factory):
    return Arm(request.param, tmp_path_factory.mktemp(request.param))


def test_noise_free_the_base_parameters_are_the_plants(arm):
    bag = _record(arm.excitation, arm.tmp / "clean")
    result = arm.identify(bag, arm.tmp / "clean_id", cutoff_hz=200.0)
    assert arm.error(result) < NOISE_FREE[arm.name], arm.error(result)


def test_with_noise_within_a_few_percent_and_the_held_out_torque_within_5_percent(arm):
    fit_bag = _record(arm.noisy(arm.excitation, 3), arm.tmp / "noisy")
    held = _record(arm.noisy(arm.via, 4), arm.tmp / "held")
    out = arm.tmp / "noisy_id"
    result = arm.identify(fit_bag, out, held_out=held, scenario=arm.via)
    assert arm.error(result) < 0.05, arm.error(result)
    numbers = json.loads((out / "identification.json").read_text())
    assert max(numbers["held_out"]["relative"]) <= 0.05, numbers["held_out"]
    assert max(numbers["held_out_identified_urdf"]["relative"]) <= 0.05
    # the identified model: a URDF the checks take, a nominal section, a scenario that runs
    ident = load_scenario(out / "scenario.yaml")
    model = ident.controller().model
    assert np.all(model.chain.mass > 0) and np.all(model.damping >= 0)
    nominal = simulate(arm.via)
    identified = simulate(ident)
    rms = [float(np.sqrt(np.mean((r.q - r.qd) ** 2))) for r in (nominal, identified)]
    assert rms[0] >= 5 * rms[1], rms


def test_the_nominal_model_includes_the_urdfs_joint_friction(arm):
    """Computed torque on the frictional plant, its nominal model the plant's own URDF: with
    the URDF's <dynamics> the error is the friction's smooth sign's alone; without, larger."""
    same = with_overrides(arm.via, "controller", {"nominal.urdf": str(arm.plant_urdf)})
    zero = [0.0] * len(same.controller().joint_names)
    blind = with_overrides(same, "controller", {"nominal.damping": zero,
                                                "nominal.friction": zero})
    rms = [float(np.sqrt(np.mean((r.q - r.qd) ** 2)))
           for r in (simulate(same, 2.0), simulate(blind, 2.0))]
    assert rms[1] > 20 * rms[0], rms
    model = same.controller().model
    dq = np.linspace(-1, 1, model.n)
    q = np.zeros(model.n)
    assert np.allclose(model.inverse_dynamics(q, dq, q) - blind.controller().model
                       .inverse_dynamics(q, dq, q), model.damping * dq + model.coulomb
                       * np.tanh(dq / 0.01))


def _joint_states_bag(path, names, n_samples, effort: bool, amplitude: float = 1.0):
    bag = BagWriter(path)
    bag.add_topic("/joint_states", "sensor_msgs/msg/JointState", [CONTRACT_QOS])
    for k in range(n_samples):
        q = np.full(len(names), amplitude * np.sin(k * 1e-3))
        bag.write("/joint_states", k * 1_000_000, cdr.joint_state(
            k * 1_000_000, names, q, q, q if effort else ()))
    bag.close()
    return path


def test_bad_input_is_refused_in_one_line(tmp_path, capsys):
    panda = [f"panda_joint{i}" for i in range(1, 8)]
    urdf = "package://robotctl_ros/arms/panda.urdf"
    args = ["--urdf", urdf, "--root", "base_link", "--tip", "tool0"]
    bag = _joint_states_bag(tmp_path / "no_effort", panda, 500, effort=False)
    assert main(["identify", str(bag), *args, "--out", str(tmp_path / "a")]) == 2
    assert "joint_states carry no effort and there are no joint commands" in \
        capsys.readouterr().err
    bag = _joint_states_bag(tmp_path / "ur5e", ["shoulder_pan_joint"], 500, effort=True)
    assert main(["identify", str(bag), *args, "--out", str(tmp_path / "b")]) == 2
    assert "joint_states has no ['panda_joint1'" in capsys.readouterr().err
    bag = _joint_states_bag(tmp_path / "short", panda, 300, effort=True)
    assert main(["identify", str(bag), *args, "--out", str(tmp_path / "c")]) == 2
    assert "too short for the filter's edges" in capsys.readouterr().err
    with pytest.raises(DataError, match=r"^0 rows \(of \d+ samples, 7 joints, moving\) for "
                       r"\d+ base parameters: record at least"):
        identify(_joint_states_bag(tmp_path / "still", panda, 4000, True, 1e-3), urdf,
                 "base_link", "tool0", tmp_path / "d")
    assert main(["excite", str(CONFIG / "scara_smc.yaml"), "--out", str(tmp_path / "e.yaml")]) \
        == 2
    assert "excitation design needs a nominal.kind: urdf" in capsys.readouterr().err
