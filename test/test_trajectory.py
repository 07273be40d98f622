"""The ``trajectory`` reference without ROS: the joint trajectory controller's semantics on the
spline (interpolation by what the points carry, replacement from the start time, a subset of
joints, the last point held, the past dropped), the checks on arrival (each refusal naming the
field), the files, and a listed trajectory in an offline run."""
from __future__ import annotations

import numpy as np
import pytest
import yaml

from conftest import assert_records_equal
from robotctl_ros.params import ParameterError
from robotctl_ros.reference.joint_trajectory import (
    MAX_BYTES,
    TrajectoryRefused,
    check,
    from_cdr,
    load,
    make_message,
)
from robotctl_ros.reference.trajectory import Spline, follow
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario, with_overrides

NAMES = ("a", "b", "c")
INF = np.full(3, np.inf)


def msg(times, positions, velocities=None, accelerations=None, names=("a", "b", "c"),
        stamp_ns=0):
    m = len(times)
    return make_message(stamp_ns, list(names), times, positions, velocities or [[]] * m,
                        accelerations or [[]] * m)


def followed(message, spline=None, t_start=0.0, t_now=0.0, index=None):
    spline = spline or Spline.hold(np.zeros(3))
    index = np.arange(3) if index is None else np.array(index)
    return follow(spline, message, index, t_start, t_now)


def test_quintic_cubic_linear_by_what_the_points_carry():
    q1, q2 = [1.0, 2.0, 3.0], [2.0, 0.0, 1.0]
    quint = followed(msg([1.0, 2.0], [q1, q2], [[0.5] * 3, [0.0] * 3], [[0.1] * 3, [0.0] * 3]))[0]
    q, dq, ddq = quint.at(1.0)
    assert np.allclose(q, q1) and np.allclose(dq, 0.5) and np.allclose(ddq, 0.1)
    cub = followed(msg([1.0, 2.0], [q1, q2], [[0.5] * 3, [0.0] * 3]))[0]
    q, dq, _ = cub.at(1.0)
    assert np.allclose(q, q1) and np.allclose(dq, 0.5)
    assert np.allclose(cub.coef[1, :, 4:], 0.0)              # (a cubic: no 4th/5th power)
    lin = followed(msg([1.0, 2.0], [q1, q2]))[0]
    q, dq, ddq = lin.at(1.5)
    assert np.allclose(q, np.add(q1, q2) / 2) and np.allclose(dq, np.subtract(q2, q1))
    assert np.allclose(ddq, 0.0)
    for s in (quint, cub, lin):        # the last point held, at rest
        q, dq, ddq = s.at(5.0)
        assert np.allclose(q, q2) and not dq.any() and not ddq.any()


def test_a_trajectory_starts_from_the_current_desired_state():
    """The first segment runs from q_d, q̇_d, q̈_d at t_c (here the posture held) to the first
    point: continuous position, and velocity where the points carry velocities."""
    s = followed(msg([1.0], [[1.0, 1.0, 1.0]], [[0.0] * 3]), Spline.hold(np.full(3, 0.2)),
                 t_start=0.5, t_now=0.5)[0]
    q, dq, _ = s.at(0.5)
    assert np.allclose(q, 0.2) and np.allclose(dq, 0.0)
    assert np.allclose(s.at(1.5)[0], 1.0)


def test_before_its_start_the_current_motion_goes_on_and_then_it_replaces_the_rest():
    first = followed(msg([1.0, 3.0], [[1.0] * 3, [0.0] * 3], [[0.0] * 3] * 2))[0]
    second, _, t_c = followed(msg([1.0], [[-1.0] * 3], [[0.0] * 3]), first, t_start=2.0,
                              t_now=0.5)
    assert t_c == 2.0
    for t in (0.5, 1.0, 1.7, 2.0):                          # untouched until its start
        assert np.array_equal(second.at(t)[0], first.at(t)[0])
    for k in range(2):                                      # q and q̇ continuous at the splice
        assert np.allclose(second.at(2.0 - 1e-9)[k], second.at(2.0 + 1e-9)[k], atol=1e-6)
    assert np.allclose(second.at(3.0)[0], -1.0)             # the replacement, not the rest
    assert np.allclose(second.at(9.0)[0], -1.0)


def test_a_subset_of_joints_leaves_the_others_holding_their_desired_position():
    """The joints not named get q_d(t_c) with zero velocity at every point (as the joint
    trajectory controller fills a partial goal): reached from their motion at t_c without a
    jump, then held."""
    first = followed(msg([2.0], [[1.0, 1.0, 1.0]], [[0.0] * 3]))[0]
    q_before, dq_before, _ = first.at(1.0)
    part = msg([1.0], [[-0.5]], [[0.0]], names=("b",))
    s = followed(part, first, t_start=1.0, t_now=1.0, index=[1])[0]
    assert np.allclose(s.at(1.0)[1], dq_before)
    for t in (2.0, 4.0):
        q, dq, _ = s.at(t)
        assert np.allclose(q[[0, 2]], q_before[[0, 2]], atol=1e-12) and not dq.any()
    assert np.isclose(s.at(2.0)[0][1], -0.5)


def test_points_already_past_are_dropped_and_a_trajectory_wholly_past_is_refused():
    s, kept, t_c = followed(msg([1.0, 2.0, 3.0], [[1.0] * 3, [2.0] * 3, [3.0] * 3]),
                            t_start=0.0, t_now=1.5)
    assert kept.tolist() == [False, True, True] and t_c == 1.5
    assert np.allclose(s.at(2.0)[0], 2.0)
    with pytest.raises(TrajectoryRefused, match=r"^points: every point is in the past"):
        followed(msg([1.0], [[1.0] * 3]), t_start=0.0, t_now=1.5)


def test_an_empty_trajectory_holds_where_the_reference_is():
    first = followed(msg([2.0], [[1.0] * 3], [[0.0] * 3]))[0]
    s = followed(make_message(0, ["a"], [], [], [], []), first, t_start=1.0, t_now=1.0,
                 index=[0])[0]
    assert np.allclose(s.at(5.0)[0], first.at(1.0)[0])


def test_the_spline_packs_as_offsets_from_the_posture_for_the_kernel():
    from robotctl_ros.kernels.references import via_points_sample
    posture = np.array([0.3, -0.2, 0.1])
    s = followed(msg([1.0, 2.0], [[1.0, 2.0, 3.0], [0.0] * 3], [[0.4] * 3, [0.0] * 3]),
                 Spline.hold(posture), t_start=0.5, t_now=0.5)[0]
    p = s.pack(posture)
    out = np.empty((3, 3))
    for t in (0.0, 0.7, 1.0, 1.3, 2.0, 3.0):
        via_points_sample(t, p, out[0], out[1], out[2])
        q, dq, ddq = s.at(t)
        assert np.allclose(posture + out[0], q, atol=1e-12)
        assert np.allclose(out[1], dq) and np.allclose(out[2], ddq)


# -- the checks on arrival --------------------------------------------------------------------

BAD = [
    (dict(times=[1.0, 1.0]), r"^points\[1\]\.time_from_start: 1 s is not after"),
    (dict(times=[float("nan")]), r"^points\[0\]\.time_from_start"),
    (dict(positions=[[1.0, float("inf"), 0.0]]), r"^points\[0\]\.positions\[1\]: inf is not"),
    (dict(positions=[[1.0, 2.0]]), r"^points\[0\]\.positions: 2 values for 3 joints"),
    (dict(velocities=[[0.0, 0.0]]), r"^points\[0\]\.velocities: 2 values for 3 joints"),
    (dict(velocities=[[]], accelerations=[[0.0] * 3]), r"^points\[0\]\.accelerations: given "
     "without velocities"),
    (dict(names=[]), r"^joint_names: empty"),
]


@pytest.mark.parametrize("change, refusal", BAD, ids=[b[1][:30] for b in BAD])
def test_a_malformed_trajectory_is_refused_naming_the_field(change, refusal):
    fields = dict(times=[1.0], positions=[[0.0, 0.0, 0.0]], velocities=[[]],
                  accelerations=[[]], names=list(NAMES))
    fields.update(change)
    if "times" in change and len(change["times"]) == 2:
        fields.update(positions=[[0.0] * 3] * 2, velocities=[[]] * 2, accelerations=[[]] * 2)
    with pytest.raises(TrajectoryRefused, match=refusal):
        make_message(0, fields["names"], fields["times"], fields["positions"],
                     fields["velocities"], fields["accelerations"])


LIMITED = [
    (msg([1.0], [[0.0, 0.0]], names=("a", "x")), r"^joint_names\[1\]: 'x' is not one of"),
    (msg([1.0], [[0.0, 0.0]], names=("a", "a")), r"^joint_names\[1\]: 'a' is named twice"),
    (msg([1.0], [[0.0, 2.5, 0.0]]), r"^points\[0\]\.positions\[1\]: 2\.5 \(b\) is outside"),
    (msg([1.0, 2.0], [[0.0] * 3] * 2, [[0.0, 0.0, 9.0], [0.0] * 3]),
     r"^points\[0\]\.velocities\[2\]: 9 \(c\) is beyond the velocity limit ±3"),
    (msg([1.0], [[0.0] * 3], [[0.0, 0.1, 0.0]]), r"^points\[0\]\.velocities: .*the last "
     "point is held"),
]


@pytest.mark.parametrize("message, refusal", LIMITED, ids=[b[1][:30] for b in LIMITED])
def test_a_trajectory_beyond_the_controller_is_refused_naming_the_field(message, refusal):
    with pytest.raises(TrajectoryRefused, match=refusal):
        check(message, NAMES, np.full(3, -2.0), np.full(3, 2.0), np.full(3, 3.0))


def test_the_bytes_round_trip_and_what_is_not_a_trajectory_is_refused():
    m = msg([0.5, 1.0], [[0.1, 0.2, 0.3], [0.0] * 3], [[0.1] * 3, [0.0] * 3], stamp_ns=7)
    back = from_cdr(m.to_cdr())
    assert back.stamp_ns == 7 and back.joint_names == NAMES
    for f in ("time_from_start", "positions", "velocities"):
        assert np.array_equal(getattr(back, f), getattr(m, f))
    assert np.isnan(back.accelerations).all()
    with pytest.raises(TrajectoryRefused, match=r"^message: not a trajectory_msgs"):
        from_cdr(b"\x00\x01\x00\x00\xff\xff")
    with pytest.raises(TrajectoryRefused, match=rf"^message: .* more than {MAX_BYTES}"):
        from_cdr(bytes(MAX_BYTES + 1))


def test_yaml_and_csv_files_give_the_same_trajectory(tmp_path):
    doc = {"joint_names": list(NAMES), "points": [
        {"time_from_start": 1.0, "positions": [0.1, 0.2, 0.3], "velocities": [0.0] * 3},
        {"time_from_start": 2.5, "positions": [0.0, 0.0, 0.0], "velocities": [0.0] * 3}]}
    (tmp_path / "t.yaml").write_text(yaml.safe_dump(doc))
    (tmp_path / "t.csv").write_text(
        "time_from_start,a,b,c,a/velocity,b/velocity,c/velocity\n"
        "1.0,0.1,0.2,0.3,0,0,0\n2.5,0,0,0,0,0,0\n")
    a, b = load(tmp_path / "t.yaml"), load(tmp_path / "t.csv")
    for f in ("time_from_start", "positions", "velocities"):
        assert np.array_equal(getattr(a, f), getattr(b, f))


@pytest.mark.parametrize("name, text, refusal", [
    ("t.csv", "time_from_start,a,b,a/velocity\n1,0,0,0\n", r"b/velocity: missing"),
    ("t.csv", "time_from_start,a\n1,x\n", r"row 2, column 'a': not a number"),
    ("t.csv", "t,a\n1,0\n", r"header: the first row must be time_from_start"),
    ("t.yaml", "joint_names: [a]\npoints: [{time_from_start: 1, positions: [0], speed: 1}]",
     r"points\[0\]\.speed: unknown"),
    ("t.yaml", "joint_names: [a]\npoints: [{positions: [0]}]", r"points\[0\]: expected "
     "time_from_start and positions"),
    ("t.yaml", "joint_names: [a]\nstamp_s: -1\npoints: []", r"stamp_s: -1: a time >= 0"),
    ("t.yaml", "names: [a]\npoints: []", r"names: unknown"),
])
def test_a_bad_file_is_refused_naming_the_file_and_field(tmp_path, name, text, refusal):
    (tmp_path / name).write_text(text)
    with pytest.raises(TrajectoryRefused, match=rf"^{tmp_path / name}: .*{refusal}"):
        load(tmp_path / name)


# -- in a run -----------------------------------------------------------------------------------

def _panda(scenario_file, **values):
    return with_overrides(load_scenario(scenario_file("panda_trajectory_computed_torque")),
                          "controller", values)


@pytest.mark.compile_heavy
def test_a_listed_trajectory_takes_effect_at_its_sample_offline(scenario_file):
    """Sent at 0.5 s: its points relative to 0.5 s (the ready pose, where the arm starts, at
    1.0 s; the far point at 2.5 s); the posture held exactly until the motion begins."""
    rec = simulate(_panda(scenario_file), 3.0, per_sample=True)
    traj = load("robotctl_ros/trajectories/panda_reach.yaml")
    q0 = rec.qd[0]
    assert np.array_equal(q0, traj.positions[0])
    assert np.array_equal(rec.qd[:1001], np.tile(q0, (1001, 1)))
    assert not np.allclose(rec.qd[1100], q0)
    k_far = round(2.5 / 1e-3)
    assert np.allclose(rec.qd[k_far], traj.positions[2], atol=1e-12)
    assert np.abs(rec.q - rec.qd).max() < 1e-3                    # computed torque tracks it


@pytest.mark.parametrize("values, refusal", [
    ({"reference.send_at_s": [0.5, 1.0]}, r"reference\.send_files': 1 files for 2 times"),
    ({"reference.send_at_s": [0.0005]}, r"reference\.send_at_s\[0\]': 0\.0005 s is not a "
     r"sample time"),
    ({"reference.send_files": ["robotctl_ros/trajectories/ur5e_wave.csv"]},
     r"reference\.send_files\[0\]': .*joint_names\[0\]: 'shoulder_pan_joint' is not one of"),
    ({"reference.send_files": ["/nonexistent.yaml"]},
     r"reference\.send_files\[0\]': /nonexistent\.yaml: cannot read it"),
])
def test_a_listed_trajectory_the_controller_cannot_follow_is_refused_at_start(
        scenario_file, values, refusal):
    with pytest.raises(ParameterError, match=refusal):
        _panda(scenario_file, **values).build()


@pytest.mark.compile_heavy
def test_without_listed_trajectories_the_compiled_loop_runs_it(scenario_file):
    """Listed trajectories run per sample (the compiled loop says why it does not take them);
    without, the fused loop holds the posture as the per-sample steps do."""
    from robotctl_ros.compiled import unsupported
    scen = _panda(scenario_file)
    assert "listed trajectories" in unsupported(scen)
    none = _panda(scenario_file, **{"reference.send_at_s": [], "reference.send_files": []})
    assert unsupported(none) is None
    assert_records_equal(simulate(none, 0.05), simulate(none, 0.05, per_sample=True))
