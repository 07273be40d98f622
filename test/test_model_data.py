"""Model and data apart (Pinocchio's split): a loaded model never changes, its algorithms write
into a data object the caller owns; the plant-engine contract; one exception base."""
from __future__ import annotations

import ast
import copy

import numpy as np
import pytest

from conftest import CONFIG, REPO, scenarios
from plant_sim.plants import PLANTS
from plant_sim.plants.base import PlantEngine, PlantWork
from robotctl_ros.errors import RobotctlError, UsageError
from robotctl_ros.scenario import load_scenario


def arrays(obj) -> dict[str, bytes]:
    return {k: v.tobytes() for k, v in vars(obj).items() if isinstance(v, np.ndarray)}


def test_a_urdf_model_is_not_written_by_its_algorithms():
    model = load_scenario(CONFIG / "panda_computed_torque.yaml").plant()[1].model
    before = copy.deepcopy(arrays(model))
    q, dq = np.linspace(-0.5, 0.5, model.n), np.linspace(0.1, 0.7, model.n)
    ours, theirs = model.create_data(), model.create_data()
    M = model.mass_matrix(q, ours)
    for data in (ours, theirs, None):       # any caller's data, or a fresh one
        np.testing.assert_array_equal(model.mass_matrix(q, data), M)
        model.bias(q, dq, data), model.pose(q, data), model.frame_poses(q, data)
    assert arrays(model) == before
    assert ours.work is not theirs.work


def test_the_mujoco_model_keeps_its_step_whoever_integrates():
    pytest.importorskip("mujoco")
    plant = load_scenario(CONFIG / "panda_mujoco_table.yaml").plant()[1]
    step = plant.mj_model.opt.timestep
    x = plant.initial_state()
    u = np.zeros(plant.n)
    a, b = plant.make_work(), plant.make_work()
    assert isinstance(a, PlantWork) and a.data is not b.data
    coarse = plant.integrate(0.0, x, u, 0.002, 1, a)
    fine = plant.integrate(0.0, x, u, 0.002, 4, b)
    assert plant.mj_model.opt.timestep == step          # (the loaded model untouched)
    np.testing.assert_array_equal(plant.integrate(0.0, x, u, 0.002, 1, b), coarse)
    assert not np.array_equal(coarse, fine)


@pytest.mark.parametrize("path", scenarios())
def test_every_shipped_plant_fulfils_the_engine_contract(path):
    plant = load_scenario(path).plant()[1]
    assert isinstance(plant, PlantEngine), type(plant).__name__
    assert isinstance(plant.make_work(), PlantWork)


def test_every_registered_plant_class_is_a_plant_engine():
    for kind in PLANTS.names():
        cls = PLANTS.get(kind)
        missing = [m for m in ("initial_state", "make_work", "integrate", "measure",
                               "measured_effort", "effort_limit", "check_step", "outputs",
                               "ground_truth", "wrench", "skeleton", "scenery", "link_frames")
                   if not callable(getattr(cls, m, None))]
        assert not missing, (kind, missing)


def raised_classes():
    """Every exception class the package and the simulator define."""
    for root in ("robotctl_ros", "plant_sim"):
        for path in sorted((REPO / root).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.ClassDef) and any(
                        getattr(b, "id", "").endswith(("Error", "Exception", "Exceeded",
                                                       "Diverged", "Failed", "Timeout",
                                                       "Interrupted"))
                        for b in node.bases):
                    yield path, node.name


def test_every_exception_the_package_raises_has_the_one_base():
    import importlib
    classes = list(raised_classes())
    assert len(classes) >= 15
    for path, name in classes:
        module = ".".join(path.relative_to(REPO).with_suffix("").parts)
        cls = getattr(importlib.import_module(module), name)
        assert issubclass(cls, RobotctlError), f"{module}.{name}"
    from robotctl_ros.bag.writer import BagError
    from robotctl_ros.params import ParameterError
    assert issubclass(ParameterError, UsageError) and issubclass(BagError, UsageError)
