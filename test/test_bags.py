"""MCAP logs in bags/: rosbag2 layout, independent readers (mcap + mcap_ros2, rosbags), expected
efforts = the Pinocchio reference, offline replay, make-bag reproducibility, CLI, bad input."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from pkm_dynamics.cli.main import main
from pkm_reference.bags import make_reference_bag

REPO = Path(__file__).resolve().parent.parent
BAGS = REPO / "bags"
ROBOTS = ("3RRR", "3RPR", "delta", "4PRRR", "6UPS")
TOPICS = {"/platform/state": "pkm_dynamics/msg/PlatformState",
          "/platform/pose": "geometry_msgs/msg/PoseStamped",
          "/platform/twist": "geometry_msgs/msg/TwistStamped",
          "/platform/accel": "geometry_msgs/msg/AccelStamped",
          "/pkm_dynamics/joint_efforts": "sensor_msgs/msg/JointState"}
N = 1001       # 2 s at 500 Hz, both ends included
AXES = ("x", "y", "z", "rx", "ry", "rz")


def definition_of(robot):
    from pkm_dynamics.definition.load import load_definition
    return load_definition(REPO / "config" / "robots" / f"{robot}.yaml")


def mcap_read(path):
    """(header, summary, metadata {name: dict}, {topic: [(schema, channel, message, decoded)]})."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header, summary = reader.get_header(), reader.get_summary()
        meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        msgs = {}
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            msgs.setdefault(channel.topic, []).append((schema, channel, message, decoded))
    return header, summary, meta, msgs


@pytest.fixture(scope="module")
def logs():
    return {r: mcap_read(BAGS / f"{r}.mcap") for r in ROBOTS}


def rosbags_dir(path, tmp_path):
    """A rosbag2 directory (metadata.yaml from the file's own 'rosbag2' record + the .mcap)."""
    from pkm_dynamics.bags.reader import read_bag
    d = tmp_path / Path(path).stem
    d.mkdir()
    os.symlink(os.path.abspath(path), d / Path(path).name)
    info = read_bag(path).rosbag2
    (d / "metadata.yaml").write_text(yaml.safe_dump({"rosbag2_bagfile_information": info}))
    return d


def test_small_files():
    sizes = {r: (BAGS / f"{r}.mcap").stat().st_size for r in ROBOTS}
    assert sum(sizes.values()) < 4 * 2 ** 20, sizes


@pytest.mark.parametrize("robot", ROBOTS)
def test_rosbag2_layout(logs, robot):
    from pkm_dynamics.bags import schemas
    header, summary, meta, msgs = logs[robot]
    assert header.profile == "ros2"
    assert {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()} == TOPICS
    for s in summary.schemas.values():
        assert s.encoding == "ros2msg"
        text = s.data.decode()
        assert text == schemas.message_definition(s.name)
        assert text.count("=" * 80 + "\nMSG: ") >= 2          # the dependencies are in the text
        for line in text.splitlines():
            assert not line.startswith("=") or line == "=" * 80
    for c in summary.channels.values():
        assert c.message_encoding == "cdr"
        qos = yaml.safe_load(c.metadata["offered_qos_profiles"])
        assert qos[0]["reliability"] == "reliable" and qos[0]["durability"] == "volatile"
        assert qos[0]["deadline"] == {"sec": 9223372036, "nsec": 854775807}
        assert c.metadata["topic_type_hash"].startswith("RIHS01_")
    st = summary.statistics
    assert st.message_count == 5 * N and set(st.channel_message_counts.values()) == {N}
    assert st.message_start_time == 1_700_000_000 * 10 ** 9
    assert st.message_end_time == st.message_start_time + 2 * 10 ** 9
    assert meta["rosbag2"]["ROS_DISTRO"] == "jazzy"
    info = yaml.safe_load(meta["rosbag2"]["serialized_metadata"])
    assert info["version"] == 9 and info["storage_identifier"] == "mcap" and info["message_count"] == 5 * N
    assert {t["topic_metadata"]["name"]: t["topic_metadata"]["type"] for t in info["topics_with_message_count"]} \
        == TOPICS
    d = definition_of(robot)
    pk = meta["pkm_dynamics"]
    assert pk["robot"] == robot
    assert pk["definition_sha256"] == d.structure_sha256()
    assert pk["values_sha256"] == d.values().sha256()
    assert pk["generator_version"] and pk["created"]
    assert pk["command"] == f"pkm-dynamics make-bag {robot} --out bags/{robot}.mcap --duration 2 --rate 500 " \
                            "--trajectory smooth"


def test_type_hashes_are_the_rosidl_ones():
    """The recorded RIHS01 hashes are the ones rosidl generated (json next to the .msg files)."""
    import json
    from pkm_dynamics.bags import schemas
    for ty in TOPICS.values():
        pkg, name = schemas.split_type(ty)
        f = schemas._share_file(pkg, name, ".json")
        if f is None:
            pytest.skip(f"no rosidl type description for {ty} (interfaces not built)")
        want = [h["hash_string"] for h in json.loads(f.read_text())["type_hashes"] if h["type_name"] == ty]
        assert schemas.type_hash(ty) == want[0]


@pytest.mark.parametrize("robot", ROBOTS)
def test_rosbags_reads_every_file(logs, robot, tmp_path):
    """rosbags (independent reader): opens the file, checks the type hashes against the schema
    texts, and decodes the same values as mcap_ros2."""
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag2.storage_mcap import McapReader
    path = BAGS / f"{robot}.mcap"
    storage = McapReader(path)
    storage.open()
    try:
        assert {c.topic: c.msgcount for c in storage.connections} == {t: N for t in TOPICS}
    finally:
        storage.close()
    _, _, _, msgs = logs[robot]
    with AnyReader([rosbags_dir(path, tmp_path)]) as reader:       # verifies RIHS01 vs msg text
        assert {c.topic: c.msgtype for c in reader.connections} == TOPICS
        seen = {t: 0 for t in TOPICS}
        for conn, stamp, raw in reader.messages():
            k = seen[conn.topic]
            seen[conn.topic] += 1
            if k % 97:
                continue
            m = reader.deserialize(raw, conn.msgtype)
            ref = msgs[conn.topic][k][3]
            assert stamp == msgs[conn.topic][k][2].log_time
            assert (m.header.stamp.sec, m.header.stamp.nanosec) == (ref.header.stamp.sec, ref.header.stamp.nanosec)
            if conn.topic == "/platform/state":
                assert m.pose.position.x == ref.pose.position.x and m.accel.angular.z == ref.accel.angular.z
            if conn.topic.endswith("joint_efforts"):
                assert list(m.name) == list(ref.name)
                np.testing.assert_array_equal(m.effort, ref.effort)
        assert seen == {t: N for t in TOPICS}


@pytest.mark.parametrize("robot", ROBOTS)
def test_inputs_exercise_every_free_dof(robot):
    from pkm_dynamics.bags.reader import input_states, read_bag
    from pkm_dynamics.core.rotations import quaternion_to_matrix
    bag = read_bag(BAGS / f"{robot}.mcap")
    s, parts = input_states(bag, "state"), input_states(bag, "parts")
    for a, b in zip(s.arrays(), parts.arrays()):
        np.testing.assert_array_equal(a, b)                      # the three topics carry the same states
    assert np.all(np.diff(s.stamp_ns) == 2_000_000) and set(s.frame_id) == {"base"}
    d = definition_of(robot)
    r0 = quaternion_to_matrix(s.quaternion[0])
    rel = np.einsum("nij,kj->nik", quaternion_to_matrix(s.quaternion), r0)
    rot = np.stack([rel[:, 2, 1], rel[:, 0, 2], rel[:, 1, 0]], axis=1)     # ~ small rotation angles
    coords = np.concatenate([s.position, rot], axis=1)
    speed = np.concatenate([s.linear_velocity, s.angular_velocity], axis=1)
    for k, axis in enumerate(AXES):
        if axis in d.platform_dof:
            assert np.ptp(coords[:, k]) > (0.01 if k < 3 else 0.03), (robot, axis)
            assert np.ptp(speed[:, k]) > 0.01
        else:
            assert np.ptp(coords[:, k]) < 1e-12 and np.all(speed[:, k] == 0), (robot, axis)


@pytest.mark.parametrize("robot", ROBOTS)
def test_expected_efforts_are_the_pinocchio_reference(logs, robot):
    from pkm_reference.pinocchio_reference import ReferenceModel
    _, _, _, msgs = logs[robot]
    d = definition_of(robot)
    ref = ReferenceModel(d, d.values())
    for k in (0, 137, 500, 777, N - 1):
        st = msgs["/platform/state"][k][3]
        js = msgs["/pkm_dynamics/joint_efforts"][k][3]
        assert js.header.stamp == st.header.stamp or (js.header.stamp.sec, js.header.stamp.nanosec) == \
            (st.header.stamp.sec, st.header.stamp.nanosec)
        p, o = st.pose.position, st.pose.orientation

        def v(x):
            return [x.x, x.y, x.z]
        r = ref.inverse_dynamics(v(p), [o.x, o.y, o.z, o.w], v(st.twist.linear), v(st.twist.angular),
                                 v(st.accel.linear), v(st.accel.angular))
        scale = max(np.max(np.abs(r["actuator_efforts"])), 1e-9)
        np.testing.assert_allclose(js.effort, r["actuator_efforts"], rtol=0, atol=1e-12 * scale + 1e-15)
        np.testing.assert_allclose(js.position, r["actuator_positions"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(js.velocity, r["actuator_velocities"], rtol=0, atol=1e-12)
        assert list(js.name) == list(d.actuator_names)


@pytest.mark.parametrize("robot", ROBOTS)
def test_offline_replay(robot):
    from pkm_dynamics.bags.replay import replay
    r = replay(BAGS / f"{robot}.mcap", tol=1e-8)
    assert r.samples == N and r.ok, r.table()
    assert r.max_rel <= 1e-8
    assert np.ptp(r.recorded, axis=0).max() > 1e-2           # the efforts vary along the motion


def test_replay_of_the_three_stamped_topics():
    from pkm_dynamics.bags.replay import replay
    r = replay(BAGS / "6UPS.mcap", source="parts")
    assert r.samples == N and r.ok and r.inputs.topic.startswith("/platform/pose")


def plain(m):
    """A decoded message as nested tuples (mcap_ros2 classes compare by class identity)."""
    if hasattr(m, "__slots__"):
        return tuple((f, plain(getattr(m, f))) for f in m.__slots__)
    if isinstance(m, (list, tuple)):
        return tuple(plain(x) for x in m)
    return m


def same_message(a, b, rel=1e-12):
    """Equal structure, text and integers; floats equal to ``rel`` (NumPy's sin/cos may differ in
    the last bit between CPUs with other SIMD kernels, so the log made on one machine is compared
    on another to that precision, not bit for bit)."""
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(same_message(x, y, rel) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float):
        return abs(a - b) <= rel * max(1.0, abs(a), abs(b))
    return a == b


def decoded(path):
    from pkm_dynamics.bags.reader import read_bag
    bag = read_bag(path)
    return {t: [(lt, plain(m)) for lt, m in v] for t, v in bag.messages.items()}


def test_make_bag_reproduces_the_committed_file(tmp_path):
    """Same inputs -> same decoded messages: regenerate 3RRR and compare with bags/3RRR.mcap."""
    out = tmp_path / "3RRR.mcap"
    make_reference_bag("3RRR", out)
    a, b = decoded(BAGS / "3RRR.mcap"), decoded(out)
    assert a.keys() == b.keys()
    for topic in a:
        assert len(a[topic]) == len(b[topic]) == N
        for (ta, ma), (tb, mb) in zip(a[topic], b[topic]):
            assert ta == tb and same_message(ma, mb), topic


def test_make_bag_options_and_cli(tmp_path, capsys):
    out = tmp_path / "d.mcap"
    make_reference_bag("delta", out, duration=0.1, rate=200, trajectory_name="sines", compression="lz4")
    _, summary, meta, msgs = mcap_read(out)
    assert summary.statistics.channel_message_counts and {len(v) for v in msgs.values()} == {21}
    assert {c.compression for c in summary.chunk_indexes} == {"lz4"}
    assert meta["pkm_dynamics"]["trajectory"] == "sines" and "--rate 200" in meta["pkm_dynamics"]["command"]
    capsys.readouterr()
    assert main(["replay", str(out)]) == 0
    text = capsys.readouterr().out
    assert "OK: max relative error" in text and all(f"leg{i}_q1" in text for i in (1, 2, 3))
    assert main(["replay", str(out), "--tol", "1e-300"]) == 1
    assert "FAIL" in capsys.readouterr().out


def test_make_bag_cli_expects_the_model_and_agrees_with_the_reference_log(tmp_path):
    """The CLI's log carries the generated model's efforts (kind: model); on the same smooth
    trajectory they agree with the committed log, whose efforts came from the Pinocchio reference."""
    out = tmp_path / "3RRR.mcap"
    assert main(["make-bag", "3RRR", "--out", str(out)]) == 0
    _, _, meta, _ = mcap_read(out)
    assert meta["pkm_dynamics"]["kind"] == "model"
    assert meta["pkm_dynamics"]["expected_from"].startswith("pkm_dynamics ")
    efforts = "/pkm_dynamics/joint_efforts"
    mine, ref = decoded(out)[efforts], decoded(BAGS / "3RRR.mcap")[efforts]
    assert len(mine) == len(ref) == N
    a = np.array([dict(m)["effort"] for _, m in mine])
    b = np.array([dict(m)["effort"] for _, m in ref])
    assert np.max(np.abs(a - b)) <= 1e-8 * max(1.0, np.max(np.abs(b)))


def test_plot_writes_png(tmp_path):
    import matplotlib.image
    out = tmp_path / "efforts.png"
    assert main(["plot", str(BAGS / "4PRRR.mcap"), "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = matplotlib.image.imread(out)
    assert img.shape[0] > 600 and img.shape[1] > 800
    assert np.std(img[..., :3]) > 0.05                    # not a blank canvas
    out2 = tmp_path / "recorded_only.png"
    assert main(["plot", str(BAGS / "3RRR.mcap"), "--out", str(out2), "--no-compute"]) == 0
    assert out2.stat().st_size > 10_000


# ---- bad input: one line on stderr, exit 2, no traceback ------------------------------------

def one_line_error(capsys, argv, *needles):
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("pkm-dynamics: "), err
    for n in needles:
        assert n in err, err
    return err


def write_partial_bag(path, topics):
    """A valid log with only some of the topics (copied from bags/3RRR.mcap)."""
    from mcap.reader import make_reader
    from pkm_dynamics.bags.writer import BagWriter
    from pkm_dynamics.bags.reader import read_bag
    info = read_bag(BAGS / "3RRR.mcap").info
    w = BagWriter(path)
    w.add_metadata("pkm_dynamics", info)
    with open(BAGS / "3RRR.mcap", "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(topics=topics):
            w.add_topic(channel.topic, schema.name)
            w.write(channel.topic, message.data, message.log_time)
    w.close()


def test_bad_files(tmp_path, capsys):
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    one_line_error(capsys, ["replay", str(empty)], "empty file")
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(os.urandom(3000))
    one_line_error(capsys, ["replay", str(junk)], "not an MCAP file")
    junk2 = tmp_path / "junk2.mcap"
    junk2.write_bytes(b"\x89MCAP0\r\n" + os.urandom(3000))
    one_line_error(capsys, ["plot", str(junk2), "--out", str(tmp_path / "x.png")], "damaged")
    one_line_error(capsys, ["replay", str(tmp_path / "missing.mcap")], "cannot read")
    data = (BAGS / "6UPS.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    one_line_error(capsys, ["replay", str(cut)], "truncated", "readable")
    capsys.readouterr()
    assert main(["replay", str(cut), "--allow-truncated"]) == 0        # the complete chunks replay fine
    assert "OK" in capsys.readouterr().out


def test_truncated_read_keeps_complete_chunks(tmp_path):
    from pkm_dynamics.bags.reader import read_bag
    data = (BAGS / "6UPS.mcap").read_bytes()
    full = read_bag(BAGS / "6UPS.mcap")
    last = 0
    for frac in (0.2, 0.5, 0.9):
        cut = tmp_path / f"cut{frac}.mcap"
        cut.write_bytes(data[: int(len(data) * frac)])
        bag = read_bag(cut, allow_truncated=True)
        assert not bag.complete and bag.info["robot"] == "6UPS"
        n = bag.count("/platform/state")
        assert last <= n < N
        last = n
        for topic, msgs in bag.messages.items():        # a prefix of the full file, nothing garbled
            assert [plain(m) for _, m in msgs] == [plain(m) for _, m in full.messages[topic][: len(msgs)]]
    assert last > 0


def test_wrong_robot_is_refused_with_both_hashes(capsys):
    d3, d6 = definition_of("3RRR").structure_sha256(), definition_of("6UPS").structure_sha256()
    one_line_error(capsys, ["replay", str(BAGS / "3RRR.mcap"), "--robot", "6UPS"], d3, d6, "refusing")
    one_line_error(capsys, ["plot", str(BAGS / "3RRR.mcap"), "--robot", "6UPS", "--out", "/tmp/never.png"], d3, d6)
    one_line_error(capsys, ["replay", str(BAGS / "3RRR.mcap"), "--robot", "nosuchrobot"], "unknown robot")


def test_other_values_are_refused(robot_copy, capsys):
    path = robot_copy("3RRR", {"mass: 2.5": "mass: 3.5"})
    one_line_error(capsys, ["replay", str(BAGS / "3RRR.mcap"), "--robot", str(path)], "values sha256")


def test_missing_topics(tmp_path, capsys):
    only_out = tmp_path / "only_efforts.mcap"
    write_partial_bag(only_out, ["/pkm_dynamics/joint_efforts"])
    one_line_error(capsys, ["replay", str(only_out)], "no platform inputs", "/platform/state")
    only_in = tmp_path / "only_inputs.mcap"
    write_partial_bag(only_in, ["/platform/state"])
    one_line_error(capsys, ["replay", str(only_in)], "no efforts", "joint_efforts")
    one_line_error(capsys, ["replay", str(only_in), "--inputs", "parts"], "no platform inputs")


def test_make_bag_bad_arguments(tmp_path, capsys):
    one_line_error(capsys, ["make-bag", "3RRR", "--out", str(tmp_path / "a.mcap"), "--duration", "-1"], "--duration")
    one_line_error(capsys, ["make-bag", "3RRR", "--out", str(tmp_path / "a.mcap"), "--rate", "nan"], "--rate")
    one_line_error(capsys, ["make-bag", "3RRR", "--out", str(tmp_path / "no" / "a.mcap")], "does not exist")
    one_line_error(capsys, ["make-bag", "nosuch", "--out", str(tmp_path / "a.mcap")], "unknown robot")
    assert not list(tmp_path.glob("*.mcap")) and not list(tmp_path.glob(".make-bag-*"))


def test_console_error_has_no_traceback(tmp_path):
    empty = tmp_path / "e.mcap"
    empty.write_bytes(b"")
    p = subprocess.run([sys.executable, "-m", "pkm_dynamics", "replay", str(empty)], capture_output=True,
                       text=True, cwd=REPO, timeout=120)
    assert p.returncode == 2 and "Traceback" not in p.stderr and p.stderr.count("\n") == 1, p.stderr


# ----------------------------------------------------------------- bags and CLI
def edited_copy(path, edit, info_change=None):
    """A copy of bags/3RRR.mcap: ``edit(topic, index, msg)`` changes decoded messages in place
    (re-encoded); ``info_change`` {key: value or None} changes the pkm_dynamics record."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from pkm_dynamics.bags.writer import BagWriter, encode
    with open(BAGS / "3RRR.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        info = next(dict(m.metadata) for m in reader.iter_metadata() if m.name == "pkm_dynamics")
        for k, v in (info_change or {}).items():
            if v is None:
                info.pop(k)
            else:
                info[k] = v
        w = BagWriter(path)
        w.add_metadata("pkm_dynamics", info)
        counts = {}
        for schema, channel, message, msg in reader.iter_decoded_messages():
            k = counts[channel.topic] = counts.get(channel.topic, -1) + 1
            edit(channel.topic, k, msg)
            w.add_topic(channel.topic, schema.name)
            w.write(channel.topic, encode(schema.name, msg), message.log_time)
    w.close()
    return path


def test_crc_damage_is_refused_even_with_allow_truncated(tmp_path, capsys):
    data = bytearray((BAGS / "3RRR.mcap").read_bytes())
    data[len(data) // 2] ^= 0x55                      # inside a zstd chunk (CRC-checked)
    bad = tmp_path / "crc.mcap"
    bad.write_bytes(bytes(data))
    for extra in ([], ["--allow-truncated"]):
        one_line_error(capsys, ["replay", str(bad), *extra], "damaged", "CRC mismatch")
    one_line_error(capsys, ["plot", str(bad), "--allow-truncated", "--out", str(tmp_path / "x.png")], "CRC")


@pytest.mark.parametrize("drop", [1, 8])
def test_a_bag_missing_its_last_bytes_is_not_complete(tmp_path, capsys, drop):
    from pkm_dynamics.bags.reader import read_bag
    data = (BAGS / "3RRR.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:-drop])
    bag = read_bag(cut, allow_truncated=True)
    assert not bag.complete and bag.count("/platform/state") == N    # every message is still there
    one_line_error(capsys, ["replay", str(cut)], "truncated")
    assert read_bag(BAGS / "3RRR.mcap").complete


def test_a_log_without_hashes_is_refused_or_flagged_unchecked(tmp_path, capsys):
    from pkm_dynamics.bags.replay import replay
    path = edited_copy(tmp_path / "nohash.mcap", lambda *a: None, {"definition_sha256": None, "values_sha256": None})
    one_line_error(capsys, ["replay", str(path)], "records no definition_sha256", "refusing")
    capsys.readouterr()
    assert main(["replay", str(path), "--allow-unhashed"]) == 0
    assert "UNCHECKED" in capsys.readouterr().out
    assert replay(path, allow_unhashed=True).hash_checked is False
    assert replay(BAGS / "3RRR.mcap").hash_checked is True


def test_a_repeated_stamp_is_not_a_false_fail(tmp_path):
    """Inputs 10 and 11 (different states) both stamped like input 10, their efforts too: each input
    must still be compared with its own effort (in order), not with the last of that stamp."""
    from pkm_dynamics.bags.replay import replay
    stamps = {}

    def edit(topic, k, msg):
        if k == 10:
            stamps[topic] = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        if k == 11:
            msg.header.stamp.sec, msg.header.stamp.nanosec = stamps[topic]
    path = edited_copy(tmp_path / "dup.mcap", edit)
    for source in ("state", "parts"):
        r = replay(path, source=source)
        assert r.samples == N and r.ok, (source, r.max_rel)


def test_plot_exits_non_zero_when_the_error_is_nan(tmp_path, capsys):
    def edit(topic, k, msg):
        if topic.endswith("joint_efforts") and k == 5:
            msg.effort = [float("nan")] + list(msg.effort[1:])
    path = edited_copy(tmp_path / "edited.mcap", edit)
    capsys.readouterr()
    assert main(["plot", str(path), "--out", str(tmp_path / "efforts.png")]) == 1
    out = capsys.readouterr().out
    assert out.startswith("FAIL: ") and "max relative error nan" in out, out
    assert main(["replay", str(path)]) == 1


def test_info_prints_the_values_hash_of_the_loaded_definition(robot_copy, capsys):
    """The artifact folder is keyed by structure, so it serves other values too: ``info`` must print
    the hash of the values it loaded, and say which values made the folder."""
    import random
    from pkm_dynamics import load_model
    from pkm_dynamics.definition.load import load_definition
    mass = f"{random.uniform(3.0, 4.0):.9f}"                          # values no folder was made with
    heavier = robot_copy("3RRR", {"mass: 2.5": f"mass: {mass}"})      # same structure, other values
    folder = load_model(heavier).model_path
    made_with = json.loads((folder / "model.json").read_text())["values_sha256"]
    models = folder.parent
    capsys.readouterr()
    assert main(["info", str(heavier), "--model-dir", str(models), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["values_sha256"] == load_definition(heavier).values().sha256() != made_with
    assert info["artifact_values_sha256"] == made_with
    assert main(["info", str(heavier), "--model-dir", str(models)]) == 0
    out = capsys.readouterr().out
    assert f"sha256 {info['values_sha256']} (the model folder was generated with values sha256 {made_with})" in out
