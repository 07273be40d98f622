"""robot_markers: each arm drawn from its own kinematics (every link's end where forward
kinematics puts it, the flexible beams' tips where the plants' tip outputs put them), the
MarkerArray encoder byte-equal to rosbags', frames in bags from both runners, and a Foxglove
WebSocket client receiving a live run's channels and messages."""
from __future__ import annotations

import json
import re
import socket
import struct
import threading

import numpy as np
import pytest
from websockets.sync.client import connect

from conftest import CONFIG, REPO
from robotctl_ros.bag.reader import read_topics
from robotctl_ros.bag.writer import TYPESTORE, BagWriter
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario
from robotctl_ros.visual.markers import MSGTYPE, MarkerParams, RobotScene

RNG = np.random.default_rng(7)


def plant_of(name):
    return load_scenario(CONFIG / f"{name}.yaml").plant()[1]


def test_scara_links_end_where_its_kinematics_puts_them():
    plant = plant_of("scara_smc")
    l1, l2 = plant.model.p.l
    for q in RNG.uniform(-2, 2, (20, 3)):
        pts = plant.skeleton(q).points
        elbow = [l1 * np.cos(q[0]), l1 * np.sin(q[0]), 0.0]
        wrist = elbow + np.array([l2 * np.cos(q[0] + q[1]), l2 * np.sin(q[0] + q[1]), 0.0])
        np.testing.assert_allclose(pts, [[0, 0, 0], elbow, wrist, wrist + [0, 0, q[2]]],
                                   atol=1e-15)


def test_planar_end_effector_is_its_forward_kinematics():
    plant = plant_of("planar_ismc")
    for q in RNG.uniform(-2, 2, (20, 3)):
        sk = plant.skeleton(q)
        np.testing.assert_allclose(sk.points[-1, :2], plant.model.forward_kinematics(q)[:2],
                                   atol=1e-14)
        lengths = np.linalg.norm(np.diff(sk.points, axis=0), axis=1)
        np.testing.assert_allclose(lengths, plant.model.p.L, atol=1e-14)


def test_puma_points_are_its_frames_and_the_tool_its_fk():
    plant = plant_of("puma_fs_impedance")
    for q in RNG.uniform(-1.5, 1.5, (10, 6)):
        sk = plant.skeleton(q)
        np.testing.assert_allclose(sk.points[-1], plant.model.fk(q)[0], atol=1e-14)
        assert sk.points.shape == (7, 3) and sk.joints == (0, 1, 2, 3, 4, 5)
    (wall,) = plant.scenery()
    assert wall.center[0] == pytest.approx(plant.params.wall.x_e + 0.005)


@pytest.mark.parametrize("name", ["flexible_pd", "two_link_flexible_impedance"])
def test_flexible_arms_are_drawn_deflected_to_their_tips(name):
    """The beam's drawn tip is where the plant's outputs put it (flexible link: tip_x, tip_y;
    two-link arm: the end effector of its kinematics), with the modes excited."""
    plant = plant_of(name)
    for _ in range(10):
        x = plant.initial_state()
        x[:plant.n] += RNG.uniform(-0.05, 0.05, plant.n)
        q = x[:plant.n]
        tip = plant.skeleton(q).points[-1]
        if name == "flexible_pd":
            tip_x, tip_y = plant.outputs(0.0, x)[plant.output_labels.index("tip_x"):][:2]
            np.testing.assert_allclose(tip[:2], [tip_x, tip_y], atol=1e-12)
            rigid = plant.model.p.L * np.array([np.cos(q[0]), np.sin(q[0])])
            assert np.linalg.norm(tip[:2] - rigid) > 1e-4   # drawn deflected
        else:
            ee = plant.model.end_effector(q, np.zeros(plant.n))[0]
            np.testing.assert_allclose(tip[:2], ee, atol=1e-14)
        assert tip[2] == 0.0


def test_marker_array_encoder_matches_rosbags():
    plant = plant_of("puma_fs_impedance")
    scene = RobotScene(plant, MarkerParams(trail=5), 1_000_000)
    x = plant.initial_state()
    for k in range(8):
        data = scene.frame(k * 33_000_000, x[:6] + 0.01 * k, np.array([3.0, 0, 0, 0, 0, 0]),
                           (("x", "y", "z", "phi_x", "phi_y", "phi_z"),
                            [0.4, -0.2, 0.4 + k, 0, 0, 0]))
    msg = TYPESTORE.deserialize_cdr(data, MSGTYPE)
    assert bytes(TYPESTORE.serialize_cdr(msg, MSGTYPE)) == data
    by_ns = {m.ns: m for m in msg.markers}
    assert set(by_ns) == {"links", "joints", "force", "path", "reference_path", "scenery"}
    assert len(by_ns["path"].points) == len(by_ns["reference_path"].points) == 5   # the trail
    assert by_ns["reference_path"].points[-1].z == 7.4
    tail, head = by_ns["force"].points
    assert head.x - tail.x == pytest.approx(3.0 * plant.force_display_scale)
    assert msg.markers[0].header.frame_id == "base"


def test_a_joint_space_reference_is_drawn_through_the_arms_kinematics():
    plant = plant_of("planar_ismc")
    scene = RobotScene(plant, MarkerParams(), 1_000_000)
    q_d = np.array([0.3, 0.4, -0.2])
    np.testing.assert_allclose(scene.reference_point(plant.joint_names, q_d)[:2],
                               plant.model.forward_kinematics(q_d)[:2], atol=1e-14)
    assert scene.reference_point(("s.joint1",), [1.0]) is None


def test_offline_bag_has_a_frame_per_display_period(tmp_path):
    scen = load_scenario(CONFIG / "flexible_pd.yaml")       # 10 kHz: a frame every 333
    writer = BagWriter(tmp_path / "bag")
    simulate(scen, 0.2, bag=writer)
    writer.close()
    frames = read_topics(tmp_path / "bag")["/robot_markers"]
    assert len(frames) == len(range(0, 2000, 333))
    stamps = [f.markers[0].header.stamp.nanosec for f in frames]
    assert stamps == [k * 100_000 for k in range(0, 2000, 333)]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_a_foxglove_client_receives_a_live_runs_channels_and_messages(tmp_path):
    """`robotctl run --live`'s path: a lockstep run with the live view node; a Foxglove
    WebSocket client (subprotocol foxglove.sdk.v1) sees every contract topic advertised
    with its ROS 2 schema, subscribes, and receives CDR messages that decode."""
    from robotctl_ros.nodes.inprocess import run_lockstep
    port = free_port()
    scen = load_scenario(CONFIG / "scara_smc.yaml")
    errors: list[BaseException] = []

    def run():
        try:
            run_lockstep(scen, tmp_path / "bag", 4.0, timeout_s=60.0, live_port=port)
        except BaseException as err:   # reported by the test thread
            errors.append(err)
    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    try:
        ws = None
        for _ in range(100):              # the server comes up with the run's nodes
            try:
                ws = connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"],
                             open_timeout=1.0, close_timeout=0.5)
                break
            except OSError:
                thread.join(0.1)
        assert ws is not None, "live view never listened"
        with ws:
            channels: dict[str, dict] = {}
            while not {"/joint_states", "/robot_markers", "/commands/effort"} <= set(channels):
                msg = ws.recv(timeout=20.0)
                if isinstance(msg, str) and json.loads(msg)["op"] == "advertise":
                    channels.update({c["topic"]: c for c in json.loads(msg)["channels"]})
            js, mk = channels["/joint_states"], channels["/robot_markers"]
            assert js["encoding"] == "cdr" and js["schemaEncoding"] == "ros2msg"
            assert js["schemaName"] == "sensor_msgs/msg/JointState"
            assert "float64[] position" in js["schema"]
            ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                {"id": 1, "channelId": js["id"]}, {"id": 2, "channelId": mk["id"]}]}))
            got: dict[int, object] = {}
            while len(got) < 2:
                msg = ws.recv(timeout=20.0)
                if isinstance(msg, bytes) and msg[0] == 0x01:   # message data
                    sub, _log_time = struct.unpack_from("<IQ", msg, 1)
                    kind = {1: "sensor_msgs/msg/JointState", 2: MSGTYPE}[sub]
                    got[sub] = TYPESTORE.deserialize_cdr(msg[13:], kind)
            assert list(got[1].name) == ["joint1", "joint2", "joint3"]
            assert {m.ns for m in got[2].markers} >= {"links", "joints", "path"}
    finally:
        thread.join(90.0)
    assert not errors, errors
    assert not thread.is_alive()


def test_the_foxglove_layout_reads_only_contract_topics():
    layout = json.loads((REPO / "docs" / "foxglove" / "robotctl.json").read_text())
    from robotctl_ros.bag.contract import CONTRACT_TOPICS, bag_topic
    topics = {bag_topic(t) for t in CONTRACT_TOPICS}
    text = json.dumps(layout["configById"])
    used = {t for t in topics if f'"{t}' in text or f"{t}." in text}
    assert {"/robot_markers", "/joint_states", "/reference", "/diagnostics"} <= used
    scripts = {re.search(r'export const output = "([^"]+)"', node["sourceCode"]).group(1)
               for node in layout["userNodes"].values()}    # what the layout computes itself
    for panel in layout["configById"].values():
        for path in panel.get("paths", []):
            assert path["value"].split(".")[0] in topics | scripts, path
    for node in layout["userNodes"].values():
        inputs = re.search(r"export const inputs = \[([^\]]+)\]", node["sourceCode"]).group(1)
        assert set(json.loads(f"[{inputs}]")) <= topics
