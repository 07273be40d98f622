"""Bags: a lockstep ROS bag and an offline bag decode to the same values with rosbags and with
mcap-ros2-support; metadata counts match the file; overwrite is refused; broken bags give
errors that say what is wrong; a bag cut after its last flush is recovered."""
from __future__ import annotations

import shutil

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.reader import read_ros2_messages

from robotctl_ros.bag.reader import read_topics, record_from_bag
from robotctl_ros.bag.recover import recover
from robotctl_ros.bag.writer import BagError, BagWriter
from robotctl_ros.cli import main
from robotctl_ros.nodes.inprocess import run_lockstep
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    from conftest import CONFIG
    scen = load_scenario(CONFIG / "scara_rbfnn_fsmc.yaml")
    base = tmp_path_factory.mktemp("bags")
    writer = BagWriter(base / "offline")
    simulate(scen, 0.5, bag=writer)
    writer.close()
    run_lockstep(scen, base / "ros", 0.5, timeout_s=60.0)
    return base / "offline", base / "ros"


def once(msgs: list) -> list:
    """The messages without lockstep re-sends: the plant publishes an outstanding sample again
    (the same stamp, the same bytes) when its command is late (a loaded machine), and the
    recorder records what was published."""
    out, last = [], None
    for m in msgs:
        stamp = getattr(getattr(m, "header", None), "stamp", None)
        key = None if stamp is None else (stamp.sec, stamp.nanosec)
        if key is None or key != last:
            out.append(m)
        last = key
    return out


def values(msg):
    """Every field of a decoded message as plain Python/numpy values, recursively."""
    if hasattr(msg, "__slots__") or hasattr(msg, "__dataclass_fields__"):
        names = getattr(msg, "__dataclass_fields__", None) or msg.__slots__
        return {n: values(getattr(msg, n)) for n in names if n != "__msgtype__"}
    if isinstance(msg, (list, tuple)):
        return [values(v) for v in msg]
    if isinstance(msg, np.ndarray):
        return msg.tolist()
    return msg


def test_ros_and_offline_bags_decode_to_the_same_values_with_rosbags(bags):
    offline, ros = (read_topics(b) for b in bags)
    ros = {t: once(m) for t, m in ros.items()}
    assert set(offline) == set(ros) - {"/diagnostics", "/parameter_events"} == {
        "/clock", "/joint_states", "/ground_truth/joint_states", "/wrench", "/commands/effort",
        "/reference", "/controller/state", "/robot_markers", "/parameter_changes"}
    # (loop statistics and rclpy's parameter events: only over ROS; nothing was set here, and
    # the nodes' declarations came before the recorder matched)
    for topic in offline:
        # 30 frames/s of sample time: every 33rd of the 500 samples; no value changed
        assert len(offline[topic]) == len(ros[topic]) == (
            16 if topic == "/robot_markers" else 0 if topic == "/parameter_changes" else 500), \
            topic
        for a, b in zip(offline[topic], ros[topic], strict=True):
            assert values(a) == values(b), topic


def mcap_messages(bag):
    (path,) = bag.glob("*.mcap")
    out: dict[str, list] = {}
    for m in read_ros2_messages(str(path)):
        out.setdefault(m.channel.topic, []).append(m.ros_msg)
    return out


def plain(msg):
    """A mcap_ros2 dynamic message as plain values (its fields are in __slots__)."""
    if hasattr(msg, "__slots__"):
        return {n: plain(getattr(msg, n)) for n in msg.__slots__}
    if isinstance(msg, (list, tuple)):
        return [plain(v) for v in msg]
    return msg


def test_mcap_ros2_support_decodes_the_same(bags):
    offline, ros = (mcap_messages(b) for b in bags)
    ros = {t: once(m) for t, m in ros.items()}
    via_rosbags = read_topics(bags[0])
    assert set(offline) == set(ros) - {"/diagnostics", "/parameter_events"} == {
        t for t, m in via_rosbags.items()
        if m}
    for topic in offline:
        assert [plain(m) for m in offline[topic]] == [plain(m) for m in ros[topic]], topic
    js = offline["/joint_states"][7]
    ref = via_rosbags["/joint_states"][7]
    assert list(js.position) == ref.position.tolist() and list(js.name) == ref.name
    assert js.header.stamp.nanosec == 7_000_000


def test_topics_a_reader_skips_are_left_out_and_the_rest_read_whole(bags):
    everything = read_topics(bags[1])
    some = read_topics(bags[1], skip=("/clock", "/wrench"))
    assert set(everything) - set(some) == {"/clock", "/wrench"}
    assert all(len(some[t]) == len(everything[t]) for t in some)
    assert len(everything["/clock"]) == 500


@pytest.mark.parametrize("which", [0, 1])
def test_metadata_counts_match_the_file(bags, which):
    bag = bags[which]
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    (path,) = bag.glob("*.mcap")
    counted: dict[str, int] = {}
    with path.open("rb") as f:
        for _schema, channel, _msg in make_reader(f).iter_messages():
            counted[channel.topic] = counted.get(channel.topic, 0) + 1
    listed = {t["topic_metadata"]["name"]: t["message_count"]
              for t in meta["topics_with_message_count"]}
    assert {t: c for t, c in listed.items() if c} == counted
    assert listed["/parameter_changes"] == 0          # (recorded, and nothing changed)
    assert meta["message_count"] == sum(counted.values())
    resent = sum(len(m) - len(once(m)) for t, m in read_topics(bag).items()
                 if t not in ("/diagnostics", "/parameter_events"))
    assert sum(c for t, c in counted.items()
               if t not in ("/diagnostics", "/parameter_events")) == 3500 + 16 + resent
    assert meta["storage_identifier"] == "mcap" and meta["version"] == 8
    for t in meta["topics_with_message_count"]:
        assert t["topic_metadata"]["offered_qos_profiles"]  # stored for replay


def test_bag_round_trips_to_the_run_record(bags, scenario_file):
    rec = simulate(load_scenario(scenario_file("scara_rbfnn_fsmc")), 0.5)
    for bag in bags:
        back = record_from_bag(bag)
        for name in ("t", "q", "dq", "u", "qd", "dqd", "signals"):
            np.testing.assert_array_equal(getattr(back, name), getattr(rec, name), name)


def test_overwrite_refused(bags):
    with pytest.raises(BagError, match=r"already exists; refusing to overwrite"):
        BagWriter(bags[0])


def damaged(bags, tmp_path, how):
    bag = tmp_path / "bag"
    shutil.copytree(bags[0], bag)
    (mcap,) = bag.glob("*.mcap")
    data = bytearray(mcap.read_bytes())
    if how == "truncated":
        mcap.write_bytes(data[: len(data) // 2])
    elif how == "corrupted":
        # the middle chunk's record header (rosbags writes no chunk CRCs, so damage inside a
        # payload cannot be told from data: README, "noticed")
        with mcap.open("rb") as f:
            starts = [c.chunk_start_offset for c in make_reader(f).get_summary().chunk_indexes]
        mid = starts[len(starts) // 2]
        data[mid: mid + 64] = b"\xff" * 64
        mcap.write_bytes(bytes(data))
    elif how == "no metadata":
        (bag / "metadata.yaml").unlink()
    elif how == "no mcap":
        mcap.unlink()
    return bag


@pytest.mark.parametrize("how, problem", [
    ("truncated", r"cannot be opened \(ReaderError: File end magic is invalid.\).*truncated"),
    ("corrupted", r"truncated or corrupt|has \d+ messages but metadata.yaml says"),
    ("no metadata", r"metadata.yaml is missing; if the recorder was killed, `robotctl bag "
                    r"recover"),
    ("no mcap", r"cannot be opened \(ReaderError: Some database files are missing"),
])
def test_report_of_a_broken_bag_says_what_is_wrong(bags, tmp_path, capfd, how, problem):
    bag = damaged(bags, tmp_path, how)
    assert main(["report", str(bag)]) == 2
    err = capfd.readouterr().err
    assert err.startswith(f"robotctl: error: bag {bag}")
    assert __import__("re").search(problem, err), err
    assert "Traceback" not in err


def test_recover_keeps_everything_flushed(tmp_path):
    """Write 1000 messages, flushing every 100; cut the file as a SIGKILL would leave it after
    message 750 (no summary, no metadata.yaml, a partial chunk): 700 are recovered."""
    from robotctl_ros.bag import cdr
    from robotctl_ros.bag.contract import CONTRACT_QOS
    writer = BagWriter(tmp_path / "bag")
    writer.add_topic("/commands/effort", "std_msgs/msg/Float64MultiArray", [CONTRACT_QOS])
    (mcap,) = (tmp_path / "bag").glob("*.mcap")
    snapshot = b""
    for i in range(1000):
        writer.write("/commands/effort", i * 1000, cdr.float64_multi_array([float(i)]))
        if (i + 1) % 100 == 0:
            writer.flush()
        if i == 749:
            snapshot = mcap.read_bytes()
    killed = tmp_path / "killed"
    killed.mkdir()
    (killed / "killed.mcap").write_bytes(snapshot + b"\x05\x10\x00")  # a torn record
    path, counts, stopped, damaged = recover(killed)
    assert counts == {"/commands/effort": 700}
    data = [m.data[0] for m in read_topics(path)["/commands/effort"]]
    assert data == [float(i) for i in range(700)]
    assert stopped != "end of file"
    assert (killed / "killed.mcap").read_bytes() == snapshot + b"\x05\x10\x00"  # untouched


class _Arm:
    """What plant_messages reads of a plant (two joints; outputs or none)."""
    joint_names = ("a", "b")
    wrench_frame = "tool"

    def __init__(self, outputs: bool):
        self.output_labels = ("tip",) if outputs else ()

    def measured_effort(self, x, u):
        return u

    def wrench(self, t, x, work=None):
        return np.zeros(6)

    def ground_truth(self, x, work=None):
        return self.joint_names, x[:2], x[2:]

    def outputs(self, t, x, work=None):
        return x[:1]


@pytest.mark.parametrize("outputs", [False, True])
@pytest.mark.parametrize("wrench, truth, clock", [(True, True, True), (False, True, False),
                                                  (True, False, True), (False, False, False)])
def test_plant_topics_are_what_plant_messages_sends_in_its_order(outputs, wrench, truth, clock):
    """The compiled loop's bulk encoder writes its blocks in plant_topics' order; the
    per-sample writers (plant node, offline bag) send plant_messages: the same list."""
    from robotctl_ros.bag.cdr import Templates
    from robotctl_ros.bag.sample import plant_messages, plant_topics
    arm, x = _Arm(outputs), np.arange(4.0)
    sent = [topic for topic, _ in plant_messages(Templates(), arm, 5, 5, x, np.zeros(2), x[:2],
                                                 x[2:], wrench=wrench, truth=truth,
                                                 clock=clock)]
    assert sent == plant_topics(arm, wrench=wrench, truth=truth, clock=clock)


def _chunked_bag(path, flush_every=100, n=1000):
    """n commands at 1 ms apart, a chunk per ``flush_every``: the bag and its MCAP file."""
    from robotctl_ros.bag import cdr
    from robotctl_ros.bag.contract import CONTRACT_QOS
    writer = BagWriter(path)
    writer.add_topic("/commands/effort", "std_msgs/msg/Float64MultiArray", [CONTRACT_QOS])
    for i in range(n):
        writer.write("/commands/effort", i * 1_000_000, cdr.float64_multi_array([float(i)]))
        if (i + 1) % flush_every == 0:
            writer.flush()
    writer.close()
    (mcap,) = path.glob("*.mcap")
    return mcap


def test_every_chunk_carries_its_crc(tmp_path):
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader
    mcap = _chunked_bag(tmp_path / "bag")
    with mcap.open("rb") as f:
        chunks = [r for r in StreamReader(f, emit_chunks=True, validate_crcs=True).records
                  if isinstance(r, Chunk)]
    assert len(chunks) == 10 and all(c.uncompressed_crc for c in chunks)


def test_a_flipped_byte_inside_a_chunk_is_named_and_the_rest_recovered(tmp_path, capfd):
    """rosbags wrote CRC 0, so a flipped bit was read back as data: now report and compare
    refuse the bag naming the chunk and its time range, and bag recover keeps the rest."""
    bag = tmp_path / "bag"
    mcap = _chunked_bag(bag)
    data = bytearray(mcap.read_bytes())
    at = data.index(np.float64(345.0).tobytes())      # the value of message 345, chunk 4
    data[at + 3] ^= 0x10
    mcap.write_bytes(bytes(data))
    with pytest.raises(BagError, match=r"chunk 4 \(messages 0.300000-0.399000 s\) fails its "
                       r"CRC: damaged on disk; `robotctl bag recover"):
        read_topics(bag)
    for argv in (["report", str(bag)], ["compare", str(bag), str(bag), "--out",
                                        str(tmp_path / "cmp")]):
        assert main(argv) == 2
        assert "chunk 4 (messages 0.300000-0.399000 s) fails its CRC" in capfd.readouterr().err
    path, counts, _, damaged = recover(bag)
    assert [str(d) for d in damaged] == [f"{mcap.name}: chunk 4 (messages 0.300000-0.399000 "
                                         f"s) fails its CRC: damaged on disk"]
    values = [m.data[0] for m in read_topics(path)["/commands/effort"]]
    assert counts == {"/commands/effort": 900}
    assert values == [float(i) for i in range(1000) if not 300 <= i < 400]
    assert main(["bag", "recover", str(bag), "--out", str(tmp_path / "again")]) == 0
    assert "left out: " in capfd.readouterr().err
