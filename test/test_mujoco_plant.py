"""MuJoCo as a plant (kind mujoco, the optional extra): the same arm as the compiled URDF plant
in free motion, a step's determinism, the table scene's contact and its wrench, the scene file
written by scripts/arms.py, and the bad inputs, each refused in one line."""
from __future__ import annotations

import sys

import numpy as np
import pytest

from conftest import CONFIG, REPO, assert_records_equal
from robotctl_ros.params import ParameterError
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario

mujoco = pytest.importorskip("mujoco")

from plant_sim.plants.mujoco import MujocoPlant, MujocoPlantParams  # noqa: E402
from plant_sim.plants.urdf import UrdfPlant, UrdfPlantParams  # noqa: E402
from robotctl_ros.models.urdf import UrdfModelParams  # noqa: E402

URDF = "package://robotctl_ros/arms/panda.urdf"
READY = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)
NAMES = tuple(f"panda_joint{j}" for j in range(1, 8))


def panda(**kw) -> MujocoPlant:
    return MujocoPlant(MujocoPlantParams(**{"model": URDF, "joint_names": NAMES,
                                            "armature": (0.1,) * 7, "q0": READY, **kw}))


def free_motion(plant, compiled, substeps: int, seconds: float = 2.0) -> float:
    """The largest |q| difference of the two plants over ``seconds`` at 1 kHz, each held by the
    URDF model's gravity compensation plus the same small torques."""
    x1, x2 = plant.initial_state(), compiled.initial_state()
    w1, w2 = plant.make_work(), compiled.make_work()
    worst = 0.0
    for k in range(round(seconds * 1000)):
        pert = 0.2 * np.sin(np.arange(1, 8) * k * 2e-3)
        g1 = compiled.model.gravity(plant.measure(x1)[0])
        g2 = compiled.model.gravity(x2[:7])
        x1 = plant.integrate(k * 1e-3, x1, g1 + pert, 1e-3, substeps, w1)
        x2 = compiled.integrate(k * 1e-3, x2, g2 + pert, 1e-3, substeps, w2)
        worst = max(worst, float(np.abs(plant.measure(x1)[0] - x2[:7]).max()))
    assert np.abs(x2[:7] - READY).max() > 0.3                      # (it moved)
    return worst


def test_free_motion_equals_the_compiled_urdf_plant():
    """The Panda's URDF in both engines: MuJoCo's RK4 is the same integrator (6e-15 rad apart
    over 2 s, measured); its implicitfast (semi-implicit Euler) is first order: 1.5e-3 rad at
    1 ms, 3.8e-4 at 0.25 ms."""
    compiled = UrdfPlant(UrdfPlantParams(model=UrdfModelParams(
        urdf=URDF, root_link="base_link", tip_link="tool0", armature=(0.1,) * 7), q0=READY))
    assert free_motion(panda(), compiled, 1) < 1e-10
    coarse = free_motion(panda(integrator="implicitfast"), compiled, 1)
    fine = free_motion(panda(integrator="implicitfast"), compiled, 4)
    assert 5e-4 < coarse < 5e-3 and 3.0 < coarse / fine < 5.0


def test_a_step_from_a_state_is_the_same_step_wherever_it_is_taken():
    """The warm start is part of the state: stepping a copy in another MjData gives the same
    bits (what makes a lockstep run the offline run)."""
    scen = load_scenario(CONFIG / "panda_mujoco_table.yaml")
    plant = scen.plant()[1]
    x, work = plant.initial_state(), plant.make_work()
    u = np.full(7, 0.3)
    for k in range(50):
        x = plant.integrate(k * 1e-3, x, u, 1e-3, 1, work)
    again = plant.integrate(0.05, x, u, 1e-3, 1, plant.make_work())
    assert np.array_equal(again, plant.integrate(0.05, x, u, 1e-3, 1, work))


def test_the_table_contact_reads_what_the_probe_exerts_and_the_run_is_the_same_per_sample():
    scen = load_scenario(CONFIG / "panda_mujoco_table.yaml")
    sim_params, plant = scen.plant()
    assert plant.wrench_sensor and plant.truth_labels[:3] == ("x", "y", "z")
    x = plant.initial_state()
    assert not plant.wrench(0.0, x)[:3].any()                      # free space at the start
    from robotctl_ros.models.urdf import UrdfModel
    model = UrdfModel(UrdfModelParams(urdf=URDF, root_link="base_link", tip_link="tool0"))
    dq = np.linalg.lstsq(model.jacobian(x[:7])[:3], [0.0, 0.0, -0.035], rcond=None)[0]
    pressed = x.copy()
    pressed[:7] += dq                                              # the probe 2.3 cm deep
    assert plant.wrench(0.0, pressed)[2] < -100.0                  # pushes down on the table
    rec = simulate(scen, 4.0)
    f = rec.outputs[:, 0]
    assert f[rec.t < 1.0].max() == 0.0 and 15.0 < f[-1] < 40.0
    assert np.abs(rec.q[-500:, 0] - rec.qd[-500:, 0]).max() < 1e-3   # x held (0.29 mm)
    assert_records_equal(rec, simulate(scen, 4.0, per_sample=True))


def test_the_scene_file_is_what_scripts_arms_writes():
    sys.path.insert(0, str(REPO / "scripts"))
    try:
        import arms
    finally:
        sys.path.remove(str(REPO / "scripts"))
    path = REPO / "robotctl_ros" / "arms" / "panda_table.xml"
    assert path.read_text() == arms.panda_table_scene(), "run python scripts/arms.py"


def test_the_scene_draws_its_bodies_frames_and_the_table():
    plant = load_scenario(CONFIG / "panda_mujoco_table.yaml").plant()[1]
    names = [name for name, _, _ in plant.link_frames(np.array(READY))]
    assert {"panda_link1", "panda_link7", "probe"} <= set(names)
    (table,) = plant.scenery()
    assert table.center[2] == pytest.approx(0.51) and table.size[2] == pytest.approx(0.04)


MOTORLESS = """<mujoco><worldbody><body name="b"><joint name="j" type="hinge"/>
<geom size="0.1" mass="1"/></body></worldbody>{actuator}</mujoco>"""


@pytest.mark.parametrize(("text", "kw", "key", "words"), [
    ("<mujoco><worldbody><body></mujoco>", {}, "plant.model", "MuJoCo cannot load"),
    (MOTORLESS.format(actuator=""), {"joint_names": ("k",)}, "plant.joint_names",
     "k is not a joint of"),
    (MOTORLESS.format(actuator=""), {}, "plant.actuators", "no actuator drives joint j"),
    (MOTORLESS.format(actuator='<actuator><motor name="m" joint="j"/></actuator>'),
     {"actuators": ("n",)}, "plant.actuators", "no actuator 'n'"),
    (MOTORLESS.format(actuator='<actuator><position name="p" joint="j" kp="10"/></actuator>'),
     {}, "plant.actuators", "actuator 'p' is not a torque motor on joint j"),
    (MOTORLESS.format(actuator='<actuator><motor name="m" joint="j"/></actuator>'),
     {"tool_site": "tip"}, "plant.tool_site", "no site 'tip'"),
    (MOTORLESS.format(actuator='<actuator><motor name="m" joint="j"/></actuator>'),
     {"force_sensor": "f"}, "plant.force_sensor", "'f' is not a force sensor"),
])
def test_bad_mujoco_models_are_refused_naming_the_key(tmp_path, text, kw, key, words):
    path = tmp_path / "m.xml"
    path.write_text(text)
    with pytest.raises(ParameterError) as err:
        MujocoPlant(MujocoPlantParams(**{"model": str(path), "joint_names": ("j",), **kw}))
    assert err.value.key == key and words in err.value.problem, str(err.value)
    assert "\n" not in str(err.value)


ARM = """<mujoco><worldbody><body name="a" pos="{pos}"><joint name="j" type="hinge" axis="{axis}"
damping="{damping}"/><inertial pos="0 0 0" mass="{mass}" diaginertia="{inertia}"/></body>
</worldbody><actuator><motor name="m" joint="j" gear="{gear}"/></actuator></mujoco>"""
GOOD = dict(pos="0 0 0", axis="0 0 1", damping="0.1", mass="1", inertia="0.1 0.1 0.1",
            gear="1")


@pytest.mark.parametrize(("edit", "words"), [
    ({"mass": "nan"}, "MuJoCo warns: XML contains a 'NaN'"),
    ({"mass": "-1"}, "mass and inertia of moving bodies must be larger than mjMINVAL; "
                     "Element name 'a'"),
    ({"inertia": "0.01 0.01 1"}, "inertia must satisfy A + B >= C"),
    ({"axis": "0 0 0"}, "axis too small in joint; Element name 'j'"),
    ({"pos": "0 inf 0"}, "body 'a' body_pos = [0.0, inf, 0.0]: not finite"),
    ({"damping": "-1"}, "joint 'j' dof_damping = [-1.0]: not finite or negative"),
    ({"damping": "inf"}, "joint 'j' dof_damping = [inf]: not finite or negative"),
    ({"gear": "inf"}, "actuator 'm' actuator_gear = [inf, 0.0, 0.0, 0.0, 0.0, 0.0]: not "
                      "finite"),
])
def test_physically_impossible_mujoco_models_are_refused_and_leave_no_log_file(
        tmp_path, monkeypatch, edit, words):
    """What MuJoCo compiles and what it refuses, each one line naming the element; MuJoCo's
    warnings to the log, no MUJOCO_LOG.TXT in the working directory."""
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "m.xml"
    path.write_text(ARM.format(**{**GOOD, **edit}))
    with pytest.raises(ParameterError) as err:
        MujocoPlant(MujocoPlantParams(model=str(path), joint_names=("j",)))
    assert err.value.key == "plant.model" and words in err.value.problem, str(err.value)
    assert "\n" not in str(err.value)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_a_step_mujoco_resets_stops_the_run_instead(tmp_path, monkeypatch, caplog):
    """A command MuJoCo finds huge: MuJoCo would zero it and go on (a bad acceleration: reset
    the state); the plant stops the run (PlantDiverged), MuJoCo's words in the message and the
    log, no log file."""
    from plant_sim.simulator import PlantDiverged, Simulator, SimulatorParams
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "m.xml"
    path.write_text(ARM.format(**GOOD))
    sim = Simulator(MujocoPlant(MujocoPlantParams(model=str(path), joint_names=("j",))),
                    SimulatorParams(period_s=0.001))
    sim.advance(np.array([1.0]))
    x = sim.x.copy()
    with pytest.raises(PlantDiverged, match="Nan, Inf or huge value in CTRL"):
        sim.advance(np.array([1e300]))
    np.testing.assert_array_equal(sim.x, x)                 # the bad step is not taken
    assert any("CTRL" in r.getMessage() for r in caplog.records)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_without_mujoco_the_plant_says_which_extra_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(ParameterError, match=r"pip install 'robotctl_ros\[mujoco\]'"):
        panda()


@pytest.mark.slow
def test_a_lockstep_ros_run_of_the_mujoco_plant_equals_the_offline_run(tmp_path):
    """The plant node hosts MuJoCo like any plant: the table contact (from 1.1 s) over topics
    in lockstep, bit for bit the offline run."""
    from test_lockstep_ros import assert_lockstep_equals_offline
    assert_lockstep_equals_offline(load_scenario(CONFIG / "panda_mujoco_table.yaml"), tmp_path,
                                   1.5, 1500)


@pytest.mark.wallclock
def test_the_inprocess_loop_runs_the_mujoco_plant_at_1_khz_as_offline(tmp_path):
    """MuJoCo in the in-process loop at 1 kHz (its Python cycle: the plant has no kernels): the
    recorded telemetry is the offline run at those samples."""
    from robotctl_ros.bag.reader import record_from_bag
    from robotctl_ros.launch import run_processes
    from robotctl_ros.rundir import INPROCESS
    from robotctl_ros.scenario import validate
    scen = load_scenario(CONFIG / "panda_mujoco_table.yaml")
    scen = validate(scen.path, {**scen.nodes, "control_loop": {
        "realtime.max_consecutive_misses": 0, "realtime.max_miss_share": 1.0}})
    run_processes(scen, tmp_path, 1.5, mode=INPROCESS)
    rec = record_from_bag(tmp_path / "bag")
    off = simulate(scen, 1.5)
    k = np.rint(rec.t / off.period_s).astype(int)
    assert len(k) > 10
    for field in ("q", "u", "qd", "signals"):
        assert np.array_equal(getattr(rec, field), getattr(off, field)[k]), field
