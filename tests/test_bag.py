"""MCAP logs: schemas, writer round trips through two independent readers, metadata.yaml, bad logs."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

import rosbags_cdr
from ship_bridge.bag import BagWriter, LogError, mcap_file, read_messages
from ship_bridge.schemas import message_definition, type_hash
from ship_msgs import topics as T
from ship_msgs.topics import TypeNotInstalled


def _write_small_log(directory: Path) -> Path:
    """A log of rosbags' CDR (an independent implementation, :mod:`rosbags_cdr`)."""
    w = BagWriter(directory, T.TOPICS)
    for k in range(20):
        ns = k * 100_000_000
        w.write(T.CLOCK.name, rosbags_cdr.clock(ns), ns)
        w.write(T.STATE.name, rosbags_cdr.joint_state(ns, ["yaw", "rudder"], [0.1 * k, 0.0], [0.01, 0.0]), ns)
    w.write(T.COURSE_SETPOINT.name, rosbags_cdr.float64(30.0), 0)
    return w.close()


def test_schema_text_has_dependencies_once_each():
    text = message_definition("sensor_msgs/msg/JointState")
    assert text.startswith("# This is a message that holds data")
    assert text.count("MSG: std_msgs/msg/Header") == 1 and text.count("MSG: builtin_interfaces/msg/Time") == 1
    assert ("=" * 80 + "\nMSG: std_msgs/msg/Header") in text
    assert type_hash("std_msgs/msg/Float64").startswith("RIHS01_")


def test_unknown_type_is_a_clear_error():
    with pytest.raises(TypeNotInstalled, match="not installed"):
        message_definition("std_msgs/msg/NoSuchType")
    with pytest.raises(TypeNotInstalled, match="message package 'nav3_msgs'"):
        message_definition("nav3_msgs/msg/Path")


def test_round_trip_with_mcap_ros2(tmp_path):
    log = _write_small_log(tmp_path / "run")
    states = [(t, m) for topic, t, m in read_messages(log, [T.STATE.name])]
    assert len(states) == 20
    assert states[5][0] == 500_000_000 and states[5][1].position[0] == pytest.approx(0.5)


def test_round_trip_with_rosbags_using_the_logs_own_schemas(tmp_path):
    from rosbags.highlevel import AnyReader

    log = _write_small_log(tmp_path / "run")
    for source in ([log], [mcap_file(log)]):  # the rosbag2 directory, and the bare .mcap
        with AnyReader(source) as reader:  # no default typestore: types come from our schemas
            counts = {c.topic: c.msgcount for c in reader.connections}
            assert counts[T.STATE.name] == 20 and counts[T.COURSE_SETPOINT.name] == 1
            conn = [c for c in reader.connections if c.topic == T.STATE.name]
            msgs = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(connections=conn)]
            assert msgs[3].name == ["yaw", "rudder"] and msgs[3].position[0] == pytest.approx(0.3)


def test_metadata_agrees_with_the_mcap(tmp_path):
    from mcap.reader import make_reader

    log = _write_small_log(tmp_path / "run")
    info = yaml.safe_load((log / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap" and info["ros_distro"] == "jazzy"
    assert info["message_count"] == 41 and info["duration"]["nanoseconds"] == 1_900_000_000
    assert info["files"][0]["path"] == info["relative_file_paths"][0] == mcap_file(log).name
    for key in ("compression_format", "compression_mode", "custom_data"):
        assert key in info
    with open(mcap_file(log), "rb") as f:
        summary = make_reader(f).get_summary()
    channels = {c.topic: c for c in summary.channels.values()}
    stats = summary.statistics.channel_message_counts
    for entry in info["topics_with_message_count"]:
        meta = entry["topic_metadata"]
        ch = channels[meta["name"]]
        assert yaml.safe_load(ch.metadata["offered_qos_profiles"]) == meta["offered_qos_profiles"]
        assert ch.metadata["topic_type_hash"] == meta["type_description_hash"]
        assert summary.schemas[ch.schema_id].name == meta["type"]
        assert stats[ch.id] == entry["message_count"]


def test_bad_logs(tmp_path):
    with pytest.raises(LogError, match="no such log"):
        list(read_messages(tmp_path / "missing.mcap"))
    (tmp_path / "empty").mkdir()
    with pytest.raises(LogError, match="no .mcap file"):
        list(read_messages(tmp_path / "empty"))
    (tmp_path / "zero.mcap").write_bytes(b"")
    with pytest.raises(LogError, match="empty file"):
        list(read_messages(tmp_path / "zero.mcap"))
    (tmp_path / "junk.mcap").write_bytes(b"this is not an mcap file at all" * 10)
    with pytest.raises(LogError, match="not a readable MCAP"):
        list(read_messages(tmp_path / "junk.mcap"))


def test_non_ros2_profile_is_refused(ros1_mcap):
    with pytest.raises(LogError, match="profile is 'ros1', expected 'ros2'"):
        list(read_messages(ros1_mcap))


def test_rosbag2_metadata_record_and_the_checker(tmp_path):
    """The MCAP carries rosbag2's ``rosbag2`` Metadata record; ``check_metadata`` accepts a fresh log."""
    from mcap.reader import make_reader

    from ship_bridge.log_check import check_metadata

    log = _write_small_log(tmp_path / "run")
    with open(mcap_file(log), "rb") as f:
        records = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert records["rosbag2"]["ROS_DISTRO"] == "jazzy"
    info = yaml.safe_load((log / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert yaml.safe_load(records["rosbag2"]["serialized_metadata"]) == info
    contents = check_metadata(log)
    assert contents.records["rosbag2"]["ROS_DISTRO"] == "jazzy" and not contents.truncated


def test_qos_policies_are_the_strings_rmw_parses():
    """rosbag2 v9 decodes policies with rmw_qos_*_policy_from_str: only these spellings are accepted."""
    valid = {"history": {"keep_last", "keep_all", "system_default"},
             "reliability": {"reliable", "best_effort", "system_default", "best_available"},
             "durability": {"volatile", "transient_local", "system_default", "best_available"},
             "liveliness": {"automatic", "manual_by_topic", "system_default", "best_available"}}
    for topic in T.TOPICS:
        profile = topic.qos.to_rosbag2()
        for key, allowed in valid.items():
            assert profile[key] in allowed, (topic.name, key, profile[key])
        assert profile["deadline"] == {"sec": 9223372036, "nsec": 854775807}  # RMW_DURATION_INFINITE


def test_read_messages_decodes_with_the_logs_schemas_in_log_time_order(tmp_path):
    log = _write_small_log(tmp_path / "run")
    times = [t for _, t, _ in read_messages(log)]
    assert times == sorted(times) and len(times) == 41


def _write_log(directory: Path, steps: int) -> Path:
    """A log of ``steps`` states and clocks, slightly out of log-time order as the recorder writes them."""
    from ship_msgs import cdr

    w = BagWriter(directory, T.TOPICS, chunk_size=64 * 1024)
    for k in range(steps):
        ns = k * 100_000_000
        w.write(T.CLOCK.name, cdr.encode_clock(ns + 100_000_000), ns + 100_000_000)  # one step ahead, as /clock may arrive
        w.write(T.STATE.name, cdr.encode_joint_state(ns, "g/base_link_frd", ["yaw", "rudder"], [k * 1e-3, 0.0]), ns)
    return w.close()


def _peak_bytes(log: Path, truncated: bool) -> tuple[int, int]:
    """Peak Python memory while streaming the log, and the number of messages read."""
    import tracemalloc
    import warnings

    from ship_bridge.bag import read_raw

    tracemalloc.start()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        n = sum(1 for _ in read_raw(log, allow_truncated=truncated))
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak, n


@pytest.mark.parametrize("truncated", [False, True], ids=["complete", "truncated"])
def test_streaming_reader_memory_does_not_grow_with_the_log(tmp_path, truncated):
    peaks = {}
    for steps in (2_000, 20_000):
        log = _write_log(tmp_path / f"log{steps}", steps)
        if truncated:
            f = mcap_file(log)
            f.write_bytes(f.read_bytes()[: int(f.stat().st_size * 0.9)])  # summary and footer gone: the index-free pass
        peaks[steps], n = _peak_bytes(log, truncated)
        assert n > (1.6 if truncated else 2) * steps * 0.9
    assert peaks[20_000] < 2 * peaks[2_000], peaks  # ten times the log, not ten times the memory


@pytest.mark.parametrize("truncated", [False, True], ids=["complete", "truncated"])
def test_streaming_reader_gives_log_time_order_with_file_order_for_ties(tmp_path, truncated):
    import warnings

    from ship_bridge.bag import read_raw

    log = _write_log(tmp_path / "log", 3000)
    if truncated:
        f = mcap_file(log)
        f.write_bytes(f.read_bytes()[:-200])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        got = [(m.log_time, m.topic) for m in read_raw(log, allow_truncated=True)]
    assert [t for t, _ in got] == sorted(t for t, _ in got)
    # equal log times keep the file order: the clock logged a step ahead, then the state of that time
    assert got[1:3] == [(100_000_000, T.CLOCK.name), (100_000_000, T.STATE.name)]


def _three_views(log: Path) -> dict[str, dict]:
    """Counts, time range and messages of a log directory as rosbags, mcap's own reader and metadata.yaml see it."""
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader

    with AnyReader([log]) as reader:
        rosbags = {"counts": {c.topic: c.msgcount for c in reader.connections}, "span": (reader.start_time, reader.end_time - 1),
                   "messages": [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]}
    counts, spans, messages = {}, [], []
    for path in sorted(log.glob("*.mcap")):
        with open(path, "rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            for cid, n in summary.statistics.channel_message_counts.items():
                counts[summary.channels[cid].topic] = counts.get(summary.channels[cid].topic, 0) + n
            spans.append((summary.statistics.message_start_time, summary.statistics.message_end_time))
            messages += [(ch.topic, m.log_time, bytes(m.data)) for _, ch, m in reader.iter_messages(log_time_order=True)]
    info = yaml.safe_load((log / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    start = info["starting_time"]["nanoseconds_since_epoch"]
    meta = {"counts": {e["topic_metadata"]["name"]: e["message_count"] for e in info["topics_with_message_count"]},
            "span": (start, start + info["duration"]["nanoseconds"])}
    return {"rosbags": rosbags, "mcap": {"counts": counts, "span": (spans[0][0], spans[-1][1]), "messages": messages}, "metadata": meta}


def test_a_killed_recorders_file_is_reindexed_and_a_restarted_one_writes_the_next(tmp_path):
    """A file cut mid-chunk (SIGKILL) reads up to its last complete chunk; reindex makes it whole for every reader;
    the restarted recorder's file is listed after it. rosbags, mcap and metadata.yaml agree at each stage."""
    import warnings

    from ship_bridge.bag import TruncatedLogWarning, read_raw, reindex, scan_log
    from ship_bridge.log_check import check_metadata
    from ship_msgs import cdr

    log = _write_log(tmp_path / "run", 3000)
    complete = list(read_raw(log))
    f = mcap_file(log)
    f.write_bytes(f.read_bytes()[: f.stat().st_size // 2])
    with pytest.warns(TruncatedLogWarning, match=r"truncated MCAP \(no footer: was the recorder killed\?\); \d+ messages readable"):
        prefix = list(read_raw(log))
    assert 0 < len(prefix) < len(complete)
    for topic in (T.CLOCK.name, T.STATE.name):  # what is left is what was written first, topic by topic
        got = [m for m in prefix if m.topic == topic]
        assert got == [m for m in complete if m.topic == topic][: len(got)]
    assert reindex(log) == {f.name: len(prefix)}
    assert not scan_log(log, allow_truncated=False).truncated and check_metadata(log).counts[T.STATE.name] > 0
    views = _three_views(log)
    assert views["rosbags"]["counts"] == views["mcap"]["counts"] == views["metadata"]["counts"]
    assert views["rosbags"]["span"] == views["mcap"]["span"] == views["metadata"]["span"] == (prefix[0].log_time, prefix[-1].log_time)
    assert views["rosbags"]["messages"] == views["mcap"]["messages"] == [(m.topic, m.log_time, m.data) for m in prefix]

    w = BagWriter(log, T.TOPICS, index=1)  # the restarted recorder
    later = 10**12
    w.write(T.STATE.name, cdr.encode_joint_state(later, "g/base_link_frd", ["yaw", "rudder"], [0.5, 0.0]), later)
    w.close()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # both files are complete now
        info = check_metadata(log)
    assert [p.name for p in info.files] == ["run_0.mcap", "run_1.mcap"] and info.end == later
    views = _three_views(log)
    assert views["rosbags"]["counts"] == views["mcap"]["counts"] == views["metadata"]["counts"] == {t: n for t, n in info.counts.items() if n}
    assert views["rosbags"]["span"] == views["mcap"]["span"] == views["metadata"]["span"] == (prefix[0].log_time, later)
    assert views["rosbags"]["messages"] == views["mcap"]["messages"][: len(views["rosbags"]["messages"])]


def _times():
    from ship_bridge.recorder import LogTimes
    from ship_msgs.auth import LinkKey

    key = LinkKey.generate()
    out: list[tuple[str, int]] = []
    return LogTimes(lambda topic, data, t: out.append((topic, t)), key, graph_id="g1"), key, out


def test_log_times_are_the_graphs_whatever_arrives():
    """The recorder's rules without DDS: the graph's signed messages at their stamps, the rest at the graph's time, apart."""
    from ship_msgs import cdr
    from ship_msgs import convert as C
    from ship_msgs.auth import LinkKey

    lt, key, out = _times()
    own, step = "g1/base_link_frd", 100_000_000

    def signed(topic, ns, names, values, k=key):
        return C.signed_joint_state(k, topic, ns, own, names, values)

    lt.state(signed(T.STATE.name, 0, ["yaw"], [0.0]))  # the graph's first state logs the plant's /clock with it
    lt.signed(T.RUDDER_COMMAND.name, signed(T.RUDDER_COMMAND.name, 0, ["rudder"], [0.1]))
    lt.state(signed(T.STATE.name, step, ["yaw"], [0.0]))
    lt.signed(T.RUDDER_COMMAND.name, signed(T.RUDDER_COMMAND.name, step, ["rudder"], [0.2]))
    lt.signed(T.RUDDER_COMMAND.name, signed(T.RUDDER_COMMAND.name, 2 * step, ["rudder"], [0.1]))  # signed, ahead of the states read
    lt.signed(T.RUDDER_COMMAND.name, cdr.encode_joint_state(step, own, ["rudder"], [0.3]))  # the frame and stamp copied, no tag
    lt.signed(T.RUDDER_COMMAND.name, signed(T.RUDDER_COMMAND.name, step, ["rudder"], [0.3], k=LinkKey.generate()))  # another key
    lt.signed(T.RUDDER_COMMAND.name, signed(T.RUDDER_COMMAND.name, 0, ["rudder"], [0.1]))  # a replay of the first command
    lt.state(cdr.encode_joint_state(7 * step, own, ["yaw"], [0.0]))  # a forged state: time does not move
    lt.unstamped(T.HEADING_DEG.name, cdr.encode_float64(1.0))
    lt.stamped(T.ODOMETRY.name, cdr.encode_odometry(step, own, own, (0, 0, 0), (0, 0, 0, 1), (0, 0, 0), (0, 0, 0)))
    lt.state(signed(T.STATE.name, 3 * step, ["yaw"], [0.0]))
    refused = [(T.REFUSED_PREFIX + T.RUDDER_COMMAND.name, step)] * 3
    assert out == [(T.STATE.name, 0), (T.CLOCK.name, 0), (T.RUDDER_COMMAND.name, 0), (T.STATE.name, step), (T.CLOCK.name, step),
                   (T.RUDDER_COMMAND.name, step), (T.RUDDER_COMMAND.name, 2 * step), *refused, (T.REFUSED_PREFIX + T.STATE.name, step), (T.HEADING_DEG.name, step), (T.ODOMETRY.name, step),
                   (T.STATE.name, 3 * step), (T.CLOCK.name, 3 * step)]
    assert lt.refused == 4 and lt.refused_times == 0
    out.clear()
    lt.state(signed(T.STATE.name, 2 * step, ["yaw"], [0.0]))  # a past state of the graph's own, replayed: evidence
    lt.state(signed(T.STATE.name, 4 * step, ["yaw"], [0.0]))
    assert out == [(T.REFUSED_PREFIX + T.STATE.name, 3 * step), (T.STATE.name, 4 * step), (T.CLOCK.name, 4 * step)]
    assert lt.clock_ns == 4 * step


def test_a_late_answer_of_the_graphs_own_is_logged_at_its_stamp_not_as_evidence():
    """A controller held back by a loaded host answers a state two minutes past: signed, it is the graph's, in order."""
    from ship_msgs import convert as C

    lt, key, out = _times()
    own, s = "g1/base_link_frd", 1_000_000_000
    for k in range(1201):  # the graph's states, 0.1 s apart, to 120 s
        lt.state(C.signed_joint_state(key, T.STATE.name, k * s // 10, own, ["yaw"], [0.0]))
    lt.signed(T.RUDDER_COMMAND.name, C.signed_joint_state(key, T.RUDDER_COMMAND.name, 0, own, ["rudder"], [0.1]))
    lt.signed(T.RUDDER_COMMAND.name, C.signed_joint_state(key, T.RUDDER_COMMAND.name, s // 10, own, ["rudder"], [0.1]))
    assert out[-2:] == [(T.RUDDER_COMMAND.name, 0), (T.RUDDER_COMMAND.name, s // 10)] and lt.refused == 0
    lt.signed(T.RUDDER_COMMAND.name, C.signed_joint_state(key, T.RUDDER_COMMAND.name, 0, own, ["rudder"], [0.1]))  # older: a replay
    assert out[-1] == (T.REFUSED_PREFIX + T.RUDDER_COMMAND.name, 120 * s) and lt.refused == 1


def test_the_log_keeps_the_graphs_messages_without_their_tag_and_evidence_as_received():
    from ship_msgs import cdr
    from ship_msgs import convert as C
    from ship_bridge.recorder import LogTimes
    from ship_msgs.auth import LinkKey

    key = LinkKey.generate()
    out: list[tuple[str, bytes]] = []
    lt = LogTimes(lambda topic, data, t: out.append((topic, data)), key, graph_id="g1")
    state = C.signed_joint_state(key, T.STATE.name, 0, "g1/base_link_frd", ["yaw"], [0.5])
    forged = cdr.encode_joint_state(0, "g1/base_link_frd", ["rudder"], [0.6])
    lt.state(state)
    lt.signed(T.RUDDER_COMMAND.name, forged)
    assert out[0] == (T.STATE.name, cdr.encode_joint_state(0, "g1/base_link_frd", ["yaw"], [0.5]))  # no tag in the log
    assert out[2] == (T.REFUSED_PREFIX + T.RUDDER_COMMAND.name, forged)


def test_a_restarted_recorder_logs_its_first_messages_at_the_graphs_time_not_zero():
    from ship_msgs import cdr
    from ship_msgs import convert as C

    lt, key, out = _times()
    t = 1211 * 1_000_000_000
    lt.unstamped(T.HEADING_DEG.name, cdr.encode_float64(10.0))  # before any state: the recorder does not know the time yet
    lt.state(cdr.encode_joint_state(5, "g1/base_link_frd", ["yaw"], [0.0]))  # a forgery waits too
    lt.state(C.signed_joint_state(key, T.STATE.name, t, "g1/base_link_frd", ["yaw"], [0.0]))
    assert out == [(T.HEADING_DEG.name, t), (T.REFUSED_PREFIX + T.STATE.name, t), (T.STATE.name, t), (T.CLOCK.name, t)]
    alone, _, out = _times()
    alone.unstamped(T.HEADING_DEG.name, cdr.encode_float64(1.0))
    alone.flush()  # no state ever came: logged at the start
    assert out[-1] == (T.HEADING_DEG.name, 0)


def test_an_order_and_its_acknowledgement_are_logged_at_their_own_stamp_before_the_state_of_their_step():
    """Lockstep: the officer's order stamped t(k), the autopilot's acknowledgement with that stamp, then state k."""
    from ship_msgs import convert as C

    step, own = 100_000_000, "g1/base_link_frd"
    lt, key, out = _times()
    lt.state(C.signed_joint_state(key, T.STATE.name, 0, own, ["yaw"], [0.0]))
    lt.signed(T.COURSE_ORDER.name, C.signed_joint_state(key, T.COURSE_ORDER.name, step, own, ["course"], [0.5]))
    lt.signed(T.SET_COURSE.name, C.signed_joint_state(key, T.SET_COURSE.name, step, own, ["course"], [0.5]))
    lt.state(C.signed_joint_state(key, T.STATE.name, step, own, ["yaw"], [0.0]))
    assert out[2:] == [(T.COURSE_ORDER.name, step), (T.SET_COURSE.name, step), (T.STATE.name, step), (T.CLOCK.name, step)]


def test_the_recorder_keeps_parameter_changes_and_drops_the_nodes_declarations():
    """A node's declarations at start depend on when the recorder matched: logging them would break determinism."""
    from rcl_interfaces.msg import Parameter, ParameterEvent
    from rclpy.serialization import serialize_message

    from ship_bridge.recorder import is_parameter_change

    declared = ParameterEvent(node="/autopilot", new_parameters=[Parameter(name="gains.kp")])
    changed = ParameterEvent(node="/autopilot", changed_parameters=[Parameter(name="gains.kp")])
    assert not is_parameter_change(serialize_message(declared))
    assert is_parameter_change(serialize_message(changed))
    assert is_parameter_change(b"\x00\x01\x00\x00garbage")  # unreadable bytes are evidence: kept
