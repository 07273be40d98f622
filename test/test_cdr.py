"""The fast CDR encoders produce exactly rosbags' bytes."""
from __future__ import annotations

import numpy as np
import pytest

from robotctl_ros.bag import cdr
from robotctl_ros.bag.writer import TYPESTORE

RNG = np.random.default_rng(11)
T = TYPESTORE.types
_TIME, _HEADER = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
_CLOCK, _JS = T["rosgraph_msgs/msg/Clock"], T["sensor_msgs/msg/JointState"]
_WRENCH, _W = T["geometry_msgs/msg/WrenchStamped"], T["geometry_msgs/msg/Wrench"]
_V3, _F64 = T["geometry_msgs/msg/Vector3"], T["std_msgs/msg/Float64MultiArray"]
_LAYOUT = T["std_msgs/msg/MultiArrayLayout"]


def _header(t_ns, frame_id=""):
    sec, nsec = divmod(t_ns, 1_000_000_000)
    return _HEADER(stamp=_TIME(sec=sec, nanosec=nsec), frame_id=frame_id)


def _joint_state(t_ns, names, position, velocity, effort, frame_id=""):
    return _JS(header=_header(t_ns, frame_id), name=list(names), position=position,
               velocity=velocity, effort=effort)


def ref(msg) -> bytes:
    return bytes(TYPESTORE.serialize_cdr(msg, msg.__msgtype__))


@pytest.mark.parametrize("t_ns", [0, 999_999_999, 1_234_567_891_011, 7_000_000])
def test_clock(t_ns):
    sec, nsec = divmod(t_ns, 1_000_000_000)
    assert cdr.clock(t_ns) == ref(_CLOCK(clock=_TIME(sec=sec, nanosec=nsec)))


@pytest.mark.parametrize("names, frame", [(("joint1", "joint2", "joint3"), ""),
                                          (("s.joint1", "K.joint1", "W_norm", "a"), "base"),
                                          ((), "x"), (("hub",), "odd_len")])
@pytest.mark.parametrize("with_velocity, with_effort", [(True, True), (True, False),
                                                       (False, False)])
def test_joint_state(names, frame, with_velocity, with_effort):
    n = len(names)
    pos = RNG.normal(size=n)
    vel = RNG.normal(size=n) if with_velocity else np.zeros(0)
    eff = RNG.normal(size=n) if with_effort else np.zeros(0)
    t_ns = int(RNG.integers(0, 10**12))
    assert cdr.joint_state(t_ns, names, pos, vel, eff, frame) == \
        ref(_joint_state(t_ns, names, pos, vel, eff, frame))


@pytest.mark.parametrize("frame", ["", "tool0", "abc"])
def test_wrench(frame):
    w = RNG.normal(size=6)
    msg = _WRENCH(header=_header(5_000_001, frame), wrench=_W(
        force=_V3(x=w[0], y=w[1], z=w[2]), torque=_V3(x=w[3], y=w[4], z=w[5])))
    assert cdr.wrench_stamped(5_000_001, w, frame) == ref(msg)


@pytest.mark.parametrize("n", [0, 1, 3, 6])
def test_float64_multi_array(n):
    data = RNG.normal(size=n)
    assert cdr.float64_multi_array(data) == ref(_F64(layout=_LAYOUT(dim=[], data_offset=0),
                                                    data=data))


@pytest.mark.parametrize("names", [("j1",), ("joint1", "joint2", "joint3"),
                                   ("shoulder_pan_joint", "elbow_joint", "w1", "w2", "w3")])
def test_a_labelled_command_names_its_joints_in_its_one_dimension(names):
    data = RNG.normal(size=len(names))
    label = cdr.joint_label(names)
    dim = T["std_msgs/msg/MultiArrayDimension"](label=label, size=len(names), stride=len(names))
    expected = ref(_F64(layout=_LAYOUT(dim=[dim], data_offset=0), data=data))
    assert cdr.float64_multi_array(data, label) == expected
    assert cdr.float64_multi_array_layout(len(names), label).encode(0, data) == expected
    assert bytes(cdr.float64_multi_array_block(data[None], label)[0]) == expected
