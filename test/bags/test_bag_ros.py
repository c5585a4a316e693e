"""record and replay over ROS: round trips, splitting, signals, a full disk, replay timing, re-drive, bad bags."""

from __future__ import annotations

import resource
import signal
import time

import bag_testutil as bt
import numpy as np
import pytest
import yaml
from mcap_ros2.reader import read_ros2_messages
from rosbags.rosbag2 import Reader, Writer

from multigait_control.bags.reader import Bag
from multigait_control.bags.types import NS, cdr_stamp_ns
from multigait_msgs_py import topics
from multigait_msgs_py.codec import GaitCommand, gait_command_from_msg, gait_command_msg

#: Multi-process ROS tests: `pytest -m "not ros"` skips them for a fast loop.
pytestmark = [pytest.mark.ros, pytest.mark.filterwarnings("ignore::DeprecationWarning")]


def _js(k: int, period_ns: int = 1_000_000):
    from sensor_msgs.msg import JointState

    m = JointState()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(k * period_ns, NS)
    m.name = [f"j{i}" for i in range(12)]
    m.velocity = [float(k)] * 12
    return m


def _start_recorder(out, *extra, **kw):
    p = bt.start(["-m", "multigait_control.bags.record", "-o", str(out), *extra], **kw)
    bt.wait_for_line(p, "recording")
    return p


@pytest.fixture(autouse=True)
def _no_leftover_processes():
    yield
    bt.kill_started()


def test_record_round_trip_all_topics(tmp_path):
    from geometry_msgs.msg import Twist
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Imu, JointState
    from std_msgs.msg import Float32MultiArray

    ros = bt.RosSide()
    try:
        # a latched gait command published before the recorder exists: transient-local must bring it
        pub_gait = ros.node.create_publisher(Float32MultiArray, topics.GAIT_COMMAND, topics.gait_qos())
        pub_gait.publish(gait_command_msg(GaitCommand.for_gait("gallop")))
        rec = _start_recorder(tmp_path / "bag", "--stats", str(tmp_path / "stats.json"))
        pubs = {
            topics.JOINT_STATES: ros.node.create_publisher(JointState, topics.JOINT_STATES, topics.sensor_qos()),
            topics.IMU: ros.node.create_publisher(Imu, topics.IMU, topics.sensor_qos()),
            topics.CMD_VEL: ros.node.create_publisher(Twist, topics.CMD_VEL, topics.command_qos()),
            topics.CLOCK: ros.node.create_publisher(Clock, topics.CLOCK, topics.clock_qos()),
        }
        for t, p in [(topics.GAIT_COMMAND, pub_gait), *pubs.items()]:
            ros.wait_matched(p, settle=0)
            bt.wait_for_line(rec, f"]: {t}: ")
        time.sleep(1.5)  # margin: a concurrent test run on a colliding domain id can make a match line early
        sent = {t: [] for t in pubs}
        t0, k = time.perf_counter(), 0
        for _burst in range(4):  # 1 kHz-like bursts of /joint_states with the other streams interleaved
            for _ in range(400):
                m = _js(k)
                pubs[topics.JOINT_STATES].publish(m)
                sent[topics.JOINT_STATES].append(k * 1_000_000)
                if k % 2 == 0:
                    imu = Imu()
                    imu.header.stamp = m.header.stamp
                    pubs[topics.IMU].publish(imu)
                    sent[topics.IMU].append(k * 1_000_000)
                if k % 4 == 0:
                    pubs[topics.CLOCK].publish(Clock(clock=m.header.stamp))
                    sent[topics.CLOCK].append(k * 1_000_000)
                if k % 50 == 0:
                    pubs[topics.CMD_VEL].publish(Twist())
                    sent[topics.CMD_VEL].append(-1)
                k += 1
                bt.pace(t0, k, 0.001)
            time.sleep(0.1)
            t0 = time.perf_counter() - k * 0.001
        time.sleep(0.3)
        code, _, err = bt.stop(rec, signal.SIGINT)
    finally:
        ros.close()
    assert code == 0, err
    bag = tmp_path / "bag"
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 8 and meta["storage_identifier"] == "mcap"
    listed = {x["topic_metadata"]["name"]: x for x in meta["topics_with_message_count"]}
    assert set(listed) == set(topics.TOPIC_TYPES)  # every recorded topic, even the silent ones
    for t in sent:
        assert listed[t]["message_count"] == len(sent[t]), t
        assert listed[t]["topic_metadata"]["type"] == topics.TOPIC_TYPES[t]
    assert listed[topics.GAIT_COMMAND]["message_count"] == 1
    gait_qos = yaml.safe_load(listed[topics.GAIT_COMMAND]["topic_metadata"]["offered_qos_profiles"])
    assert gait_qos[0]["durability"] == 1 and gait_qos[0]["reliability"] == 1  # transient local, reliable
    assert meta["duration"]["nanoseconds"] > 1.5e9 and meta["message_count"] == sum(map(len, sent.values())) + 1
    with Reader(bag) as r:
        conns = [c for c in r.connections if c.topic == topics.JOINT_STATES]
        stamps = [cdr_stamp_ns(d) for _, _, d in r.messages(conns)]
        assert stamps == sent[topics.JOINT_STATES]
        ts = [t for _, t, _ in r.messages(conns)]
        assert all(b >= a for a, b in zip(ts, ts[1:]))
    mc = {}
    for f in sorted(bag.glob("*.mcap")):
        for m in read_ros2_messages(str(f)):
            mc.setdefault(m.channel.topic, []).append(m.ros_msg)
    got = [m.header.stamp.sec * NS + m.header.stamp.nanosec for m in mc[topics.JOINT_STATES]]
    assert got == sent[topics.JOINT_STATES]
    assert [m.header.stamp.sec * NS + m.header.stamp.nanosec for m in mc[topics.IMU]] == sent[topics.IMU]
    assert len(mc[topics.CLOCK]) == len(sent[topics.CLOCK])
    cmd = gait_command_from_msg(_as_rclpy_gait(mc[topics.GAIT_COMMAND][0]))
    assert cmd.active_gait == "gallop"


def _as_rclpy_gait(m):
    from std_msgs.msg import Float32MultiArray, MultiArrayDimension

    out = Float32MultiArray()
    out.layout.dim = [MultiArrayDimension(label=d.label, size=d.size, stride=d.stride) for d in m.layout.dim]
    out.data = list(m.data)
    return out


def test_record_sqlite_split_by_size_and_sigterm(tmp_path):
    from sensor_msgs.msg import JointState

    ros = bt.RosSide()
    try:
        rec = _start_recorder(tmp_path / "bag", "--storage", "sqlite3", "--max-bag-size", "150000",
                              "--topics", topics.JOINT_STATES, "/cmd_vel")
        pub = ros.node.create_publisher(JointState, topics.JOINT_STATES, topics.sensor_qos())
        ros.wait_matched(pub, settle=0)
        bt.wait_for_line(rec, f"]: {topics.JOINT_STATES}: ")
        time.sleep(1.5)  # margin: a concurrent test run on a colliding domain id can make a match line early
        t0 = time.perf_counter()
        for k in range(1500):
            pub.publish(_js(k))
            bt.pace(t0, k + 1, 0.001)
        time.sleep(0.3)
        code, _, err = bt.stop(rec, signal.SIGTERM)
    finally:
        ros.close()
    assert code == 0, err
    files = sorted((tmp_path / "bag").glob("*.db3"))
    assert len(files) >= 2
    with Bag(tmp_path / "bag") as b:
        assert set(b.topics) == {topics.JOINT_STATES, topics.CMD_VEL}
        assert [cdr_stamp_ns(d) for *_, d in b.messages([topics.JOINT_STATES])] == [k * 1_000_000 for k in
                                                                                     range(1500)]


def test_record_full_disk_exits_nonzero_with_readable_bag(tmp_path):
    from std_msgs.msg import Float32MultiArray

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (1_500_000, 1_500_000))

    ros = bt.RosSide()
    try:
        rec = _start_recorder(tmp_path / "bag", "--topics", topics.HEIGHT_MAP, preexec_fn=limit)
        pub = ros.node.create_publisher(Float32MultiArray, topics.HEIGHT_MAP, topics.sensor_qos())
        ros.wait_matched(pub, settle=0)
        bt.wait_for_line(rec, f"]: {topics.HEIGHT_MAP}: ")
        time.sleep(1.5)  # margin: a concurrent test run on a colliding domain id can make a match line early
        big = Float32MultiArray()
        big.data = [float(i) for i in range(20000)]  # 80 kB a message
        t_end = time.monotonic() + 30
        while rec.poll() is None and time.monotonic() < t_end:
            pub.publish(big)
            time.sleep(0.005)
        code, _, err = bt.stop(rec, signal.SIGINT)
    finally:
        ros.close()
    assert code == 1, err
    assert "record: error: writing" in err and "closed the bag readable" in err and "Traceback" not in err
    with Bag(tmp_path / "bag") as b:
        n = b.topics[topics.HEIGHT_MAP].count
        assert n >= 5 and sum(1 for _ in b.messages()) == n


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


def test_replay_rate_offset_and_topic_filter(tmp_path):
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    bag, ts = _irregular_bag(tmp_path / "bag", n=300, seed=1)
    offset = 0.5
    keep = ts - ts[0] >= offset * NS  # bag start is the first /joint_states
    ros = bt.RosSide()
    try:
        got = ros.probe(topics.JOINT_STATES, JointState, topics.sensor_qos(5000))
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
    err_ms = np.abs(np.diff([g[1] for g in got]) - np.diff(ts[keep]) / 2.0) / 1e6
    assert np.median(err_ms) < 1.0  # intervals halved (precision itself: test_replay_preserves_timing)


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


def test_record_bad_arguments_exit_2(tmp_path):
    (tmp_path / "exists").mkdir()
    for args in (["-o", str(tmp_path / "exists")], ["-o", str(tmp_path / "x"), "--topics", "/nope"],
                 ["-o", str(tmp_path / "y"), "--topics", "/nope:foo_msgs/msg/Bar"]):
        p = bt.run_cli(["-m", "multigait_control.bags.record", *args])
        lines = p.stderr.strip().splitlines()
        assert p.returncode == 2 and len(lines) == 1 and lines[0].startswith("record: error: "), p.stderr
