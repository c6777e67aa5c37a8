"""SIGKILL the recorder mid-run: the MCAP stays readable up to its last finished chunk.

The recorder process is the real one (``python -m ship_bridge.recorder``) with 1 KiB chunks; this
test publishes numbered states and clocks at it, kills it with SIGKILL while messages are still
flowing, and checks that what the file yields is exactly a prefix (bytes and order) of what was
published on each topic.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import warnings

import pytest

import rosbags_cdr
from ship_bridge.bag import LogError, TruncatedLogWarning, load_log, mcap_file, read_messages, reindex
from ship_bridge.log_check import check_metadata
from ship_msgs import topics as T
from spin import spin_until

N_MAX = 4000


def _cdr_serializers():
    """CDR from rosbags (:mod:`rosbags_cdr`, an independent implementation; rclpy's serialize_message pads JointState)."""
    def state(ns, k, key):
        """(the state signed with ``key``, as the plant publishes it; the same without its tag, as the log keeps it)."""
        def js(effort=()):
            return rosbags_cdr.joint_state(ns, ["yaw", "rudder"], [0.001 * k, 0.0], [1e-4, 0.0], effort)

        plain = js()
        return js(key.tag(T.STATE.name, plain[:-4])), plain  # the tag signs all but effort

    return rosbags_cdr.clock, state


@pytest.mark.graph
def test_sigkilled_recorder_leaves_a_readable_prefix(tmp_path, ros_context):
    from rclpy.duration import Duration
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from ship_msgs.auth import LinkKey

    out = tmp_path / "killed"
    key = LinkKey.generate()
    rec = subprocess.Popen([sys.executable, "-m", "ship_bridge.recorder", "--out", str(out), "--chunk-kib", "1"],
                           env={**os.environ, **key.env()}, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    node = Node("kill_feeder", context=ros_context)
    pubs = {T.STATE.name: node.create_publisher(T.STATE.msg_class, T.STATE.name, T.STATE.qos.to_rclpy())}  # the recorder writes /clock
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    clock, state = _cdr_serializers()
    sent: dict[str, list[bytes]] = {T.CLOCK.name: [], T.STATE.name: []}
    try:
        spin_until(ex.spin_once, lambda: all(p.get_subscription_count() for p in pubs.values()), 30, "the recorder to subscribe")
        # Matching is seen at the writer first: the feed goes on once the recorder has acknowledged the first state, so
        # its reader has matched this writer too (else the early samples come late, as repairs).
        path = None
        for k in range(N_MAX):
            ns = k * 100_000_000
            signed, plain = state(ns, k, key)
            pubs[T.STATE.name].publish(signed)
            sent[T.STATE.name].append(plain)
            sent[T.CLOCK.name].append(clock(ns))  # what the recorder logs after each state
            if k == 0:
                assert pubs[T.STATE.name].wait_for_all_acked(Duration(seconds=30)), "the recorder never acknowledged the first state"
            time.sleep(0.0005)  # paced, at most 2 kHz: a feed, not a wait
            path = path or next(out.glob("*.mcap"), None)
            if path is not None and k % 50 == 0 and path.stat().st_size > 12_000:  # several chunks are on disk
                break
        rec.send_signal(signal.SIGKILL)  # mid-stream: messages are in flight and in the open chunk
        for j in range(k + 1, k + 20):  # and the graph goes on publishing
            signed, plain = state(j * 100_000_000, j, key)
            sent[T.STATE.name].append(plain)
            pubs[T.STATE.name].publish(signed)
        rec.wait(timeout=10)
    finally:
        if rec.poll() is None:
            rec.kill()
        ex.shutdown()
        node.destroy_node()
    assert rec.returncode == -signal.SIGKILL
    assert (out / "metadata.yaml").exists()  # written at the start and kept current, not only at the end

    with pytest.warns(TruncatedLogWarning, match="truncated MCAP"):
        log = load_log(out)
    assert log.truncated
    for topic, published in sent.items():
        got = [m.data for m in log.messages if m.topic == topic]
        assert 0 < len(got) < len(published), topic  # something was recorded, and the kill cut the stream
        assert got == published[: len(got)], f"{topic}: the readable messages are not a prefix of what was published"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TruncatedLogWarning)
        states = [m for _, _, m in read_messages(out, [T.STATE.name])]
    assert [round(s.position[0] / 0.001) for s in states] == list(range(len(states)))

    with pytest.raises(LogError, match=r"truncated MCAP \(no footer: was the recorder killed\?\)"):
        load_log(out, allow_truncated=False)
    assert mcap_file(out).stat().st_size > 0

    # the recovery bringup runs after a recorder's death, and scripts/reindex.py by hand: rosbags opens the log
    from rosbags.highlevel import AnyReader

    kept = reindex(out)
    assert kept == {mcap_file(out).name: len(log.messages)}
    check_metadata(out)  # metadata.yaml agrees with the recovered file
    with AnyReader([out]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        states = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(connections=[c for c in reader.connections
                                                                                                   if c.topic == T.STATE.name])]
    assert counts == {t: sum(1 for m in log.messages if m.topic == t) for t in sent}
    assert [round(s.position[0] / 0.001) for s in states] == list(range(len(states)))
    assert not load_log(out, allow_truncated=False).truncated
