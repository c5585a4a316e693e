"""replay over ROS: timing, the command line, rate, offset and topic filter, re-drive, bad bags."""

from __future__ import annotations

import time

import bag_testutil as bt
import numpy as np
import pytest
from rosbags.rosbag2 import Writer

from multigait_control.bags.reader import Bag
from multigait_control.bags.types import NS
from multigait_msgs_py import topics
from ros_probe import sim_window

#: Multi-process ROS tests: `pytest -m "not ros"` skips them for a fast loop.
pytestmark = [pytest.mark.ros, pytest.mark.filterwarnings("ignore::DeprecationWarning")]


@pytest.fixture(autouse=True)
def _no_leftover_processes():
    yield
    bt.kill_started()


def _irregular_bag(path, n=400, seed=0):
    rng = np.random.default_rng(seed)
    gaps = rng.uniform(0.5e6, 12e6, n).astype(np.int64)
    ts = bt.WALL0 + np.cumsum(gaps)
    z = np.zeros(12)
    js = [(int(t), bt.joint_state(k * 1_000_000, z, z, z)) for k, t in enumerate(ts)]
    clk = [(int(t) + 100, bt.clock(k * 1_000_000)) for k, t in enumerate(ts) if k % 5 == 0]
    return bt.write_topic_bag(path, {topics.JOINT_STATES: js, topics.CLOCK: clk}), ts


def _replay_receive_times(bag, ts) -> np.ndarray:
    """Play ``bag`` with replay's Player and publishers in this process (so the probe's match is
    known before it starts). Returns the middleware receive time (ns) of each /joint_states
    message; asserts that every message arrives, in order."""
    import threading

    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    from multigait_control.bags.player import Player, PlayOptions
    from multigait_control.bags.replay import publisher_qos
    from multigait_control.bags.ros import message_class

    ros = bt.RosSide()
    try:
        got = ros.probe(topics.JOINT_STATES, JointState, topics.sensor_qos(5000))
        clk = ros.probe(topics.CLOCK, Clock, topics.clock_qos())
        with Bag(bag) as b:
            pubs = {t: ros.node.create_publisher(message_class(b.topics[t].msgtype), t, publisher_qos(b, t))
                    for t in b.topics}
            for p in pubs.values():
                ros.wait_matched(p, settle=0.2)
            player = Player(b, PlayOptions(), lambda t, d: pubs[t].publish(d))
            th = threading.Thread(target=player.run, args=(threading.Event(),))
            th.start()
            ros.spin_for(30, until=lambda: not th.is_alive())
            th.join()
            ros.spin_for(2.0, until=lambda: len(got) >= len(ts))
    finally:
        ros.close()
    assert len(got) == len(ts) and len(clk) == len(ts[::5])
    assert [g[0] for g in got] == [k * 1_000_000 for k in range(len(ts))]
    return np.array([g[1] for g in got], dtype=np.int64)


def test_replay_preserves_timing(tmp_path):
    """Messages arrive on the bag's schedule (gaps of 0.5 to 12 ms over 2.6 s): at its rate, with no
    drift and no burst. The bounds are on the schedule, not on the machine's wake-up latency:
    measured here, the median interval error is 0.05 ms on a quiet machine and 1.0-1.4 ms beside
    four busy processes in other sessions (autogroups share the CPU by session) for this in-process
    player, 1.5-2.1 ms for the replay CLI, and the receiving side is delayed the same way."""
    bag, ts = _irregular_bag(tmp_path / "bag")
    recv = _replay_receive_times(bag, ts)
    t_bag, t_recv = (ts - ts[0]) / 1e9, (recv - recv[0]) / 1e9
    late_ms = (t_recv - t_bag) * 1e3
    late_ms -= late_ms.min()  # against the least delayed message: a correct player is never early
    rate = np.polyfit(t_bag, t_recv, 1)[0]
    drift_ms = abs(float(np.median(late_ms[-50:]) - np.median(late_ms[:50])))
    err_ms = np.abs(np.diff(t_recv) - np.diff(t_bag)) * 1e3
    print(f"replay: rate {rate:.5f}, lateness median {np.median(late_ms):.3f} ms, p90 "
          f"{np.percentile(late_ms, 90):.3f}, max {late_ms.max():.3f}, drift {drift_ms:.3f} ms; "
          f"interval error median {np.median(err_ms):.3f} ms")
    # a replay 1 % fast ends 26 ms early (rate 0.99); one that ignored the stamps (a burst) or timed
    # each message from the last publish (gaining its overhead each time) drifts by tens of ms or
    # more; measured, this one stays within 0.03 % of the rate and under 1 ms median lateness under
    # that load (rate 1.01: 0.990, median lateness 13 ms; 1.005: 0.995 and 7 ms)
    assert abs(rate - 1.0) < 2e-3, rate
    assert np.median(late_ms) < 5.0 and drift_ms < 10.0, (np.median(late_ms), drift_ms)


def test_replay_cli_plays_the_bag(tmp_path):
    from sensor_msgs.msg import JointState

    bag, ts = _irregular_bag(tmp_path / "bag", n=200, seed=2)
    ros = bt.RosSide()
    try:
        got = ros.probe(topics.JOINT_STATES, JointState, topics.sensor_qos(5000))
        p = bt.start(["-m", "multigait_control.bags.replay", str(bag), "--wait-subscribers", "20", "--delay", "4"])
        ros.spin_for(60, until=lambda: p.poll() is not None)
        ros.spin_for(1.0, until=lambda: len(got) >= len(ts))
        code, _, err = bt.stop(p)
    finally:
        ros.close()
    assert code == 0, err
    assert [g[0] for g in got] == [k * 1_000_000 for k in range(len(ts))]


def _probe_send_times(ros, topic, msgtype_cls, qos) -> list[tuple[int, int]]:
    """Raw subscription storing (header stamp ns, the publisher's send time ns) per message: the
    DDS source timestamp, taken in the publisher's write call, so free of this process's delays."""
    from multigait_control.bags.types import cdr_stamp_ns

    got: list[tuple[int, int]] = []

    def cb(data, info):
        got.append((cdr_stamp_ns(data), info["source_timestamp"]))
        while (r := _take(sub)) is not None:
            got.append((cdr_stamp_ns(r[0]), r[1]["source_timestamp"]))

    sub = ros.node.create_subscription(msgtype_cls, topic, cb, qos, raw=True)
    return got


def _take(sub):
    with sub.handle:
        return sub.handle.take_message(sub.msg_type, True)


def test_replay_rate_offset_and_topic_filter(tmp_path):
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    bag, ts = _irregular_bag(tmp_path / "bag", n=300, seed=1)
    offset = 0.5
    keep = ts - ts[0] >= offset * NS  # bag start is the first /joint_states
    ros = bt.RosSide()
    try:
        got = _probe_send_times(ros, topics.JOINT_STATES, JointState, topics.sensor_qos(5000))
        clk = ros.probe(topics.CLOCK, Clock, topics.clock_qos())
        p = bt.start(["-m", "multigait_control.bags.replay", str(bag), "--rate", "2", "--start-offset", str(offset),
                      "--topics", topics.JOINT_STATES, "--wait-subscribers", "20", "--delay", "4"])
        ros.spin_for(60, until=lambda: p.poll() is not None)
        ros.spin_for(0.5, until=lambda: len(got) >= keep.sum())
        code, _, err = bt.stop(p)
    finally:
        ros.close()
    assert code == 0, err
    assert not clk
    assert [g[0] // 1_000_000 for g in got] == list(np.flatnonzero(keep))
    # Intervals halved (precision itself: test_replay_preserves_timing), read from the player's
    # own send times: receipts add the probe's wake-ups in this busy process (receipt minus send:
    # median up to 6 ms beside two busy loops; the median receipt interval error read 1.3-3.1 ms).
    # A send is late by the player's wake-up (median 2.8-3.8 ms there) but never early, so the rate
    # is read between the least-delayed sends of the first and last 0.1 s: there 1 +- 1e-4 of the
    # schedule at --rate 2; a player that timed each message from its last send read 0.95-0.96
    # (0.39-0.92 beside busy loops).
    sched = (ts[keep] - ts[keep][0]) / NS / 2.0
    sent = [(g[1] / NS, s) for g, s in zip(got, sched)]
    a, b = sim_window(sent, edge_s=0.1)
    assert (b[1] - a[1]) / (b[0] - a[0]) == pytest.approx(1.0, abs=0.005)
    late_ms = (np.array([e[0] - e[1] for e in sent]) - (a[0] - a[1])) * 1e3
    assert np.median(late_ms) < 10.0, np.median(late_ms)  # on the schedule throughout, no burst


def test_redrive_follows_live_sim_time(tmp_path):
    from geometry_msgs.msg import Twist
    from rosgraph_msgs.msg import Clock

    bag = bt.write_synthetic_run(tmp_path / "run")  # /cmd_vel 0.25 before 2 s of sim time, 0.5 after
    ros = bt.RosSide()
    try:
        cmd = ros.probe(topics.CMD_VEL, Twist, topics.command_qos(100))
        live = ros.node.create_publisher(Clock, topics.CLOCK, topics.clock_qos())
        sim = {"t": 100.0}
        arrivals = []
        p = bt.start(["-m", "multigait_control.bags.replay", str(bag), "--redrive", "--start-offset", "1.0",
                      "--delay", "4"])
        ros.wait_matched(live, timeout=30, settle=0)
        t_end = time.monotonic() + 40
        while p.poll() is None and time.monotonic() < t_end:
            m = Clock()
            m.clock.sec, m.clock.nanosec = divmod(int(round(sim["t"] * NS)), NS)
            live.publish(m)
            n = len(cmd)
            ros.spin_for(0.004)
            arrivals += [sim["t"]] * (len(cmd) - n)
            sim["t"] += 0.008  # the live stack runs at twice the wall clock
        code, _, err = bt.stop(p)
    finally:
        ros.close()
    assert code == 0, err
    import re

    from multigait_control.bags.types import typestore

    t0 = float(re.search(r"on the live sim time \(from t=([0-9.]+) s\)", err).group(1))
    vx = [typestore().deserialize_cdr(d, "geometry_msgs/msg/Twist").linear.x for *_, d in cmd]
    # the bag's /cmd_vel 0.5 m/s starts at 2.0 s of its sim time: 1 s of live sim time after the start
    first_fast = vx.index(0.5)
    assert arrivals[first_fast] - t0 == pytest.approx(1.0, abs=0.06)
    assert vx.count(0.5) == 41 and set(vx) == {0.25, 0.5}  # 2.0 .. 6.0 s, all of them
    assert 10 <= vx.count(0.25) <= 11  # the one in force at 1.0 s, then 1.0 .. 1.9 s


def _unknown_type_bag(path):
    msgdef = "float64 x\n"
    with Writer(path, version=8) as w:
        c = w.add_connection("/foo", "foo_msgs/msg/Bar", msgdef=msgdef, rihs01="RIHS01_" + "0" * 64)
        w.write(c, bt.WALL0, bytes([0, 1, 0, 0]) + bytes(8))
    return path


def test_replay_bad_input_exit_2(tmp_path):
    bag, _ = _irregular_bag(tmp_path / "good", n=20)
    trunc, _ = _irregular_bag(tmp_path / "trunc", n=2000)
    f = next(trunc.glob("*.mcap"))
    f.write_bytes(f.read_bytes()[: f.stat().st_size * 2 // 3])
    garbage, _ = _irregular_bag(tmp_path / "garbage", n=20)
    (garbage / "metadata.yaml").write_text("\x00\x01 not: [yaml")
    cases = {
        "truncated": [str(trunc)],
        "garbage metadata": [str(garbage)],
        "unknown type": [str(_unknown_type_bag(tmp_path / "foo"))],
        "topic not in bag": [str(bag), "--topics", "/odom"],
        "redrive without cmd_vel": [str(bag), "--redrive"],
        "no bag": [str(tmp_path / "nothing")],
    }
    for name, args in cases.items():
        p = bt.run_cli(["-m", "multigait_control.bags.replay", *args])
        lines = p.stderr.strip().splitlines()
        assert p.returncode == 2, (name, p.stderr)
        assert len(lines) == 1 and lines[0].startswith("replay: error: "), (name, p.stderr)
    p = bt.run_cli(["-m", "multigait_control.bags.analyze", str(tmp_path / "foo")])
    assert p.returncode == 2 and "lacks" in p.stderr
