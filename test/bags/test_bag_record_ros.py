"""record over ROS: round trips of every topic, splitting, signals, a full disk, bad arguments."""

from __future__ import annotations

import resource
import signal
import time

import bag_testutil as bt
import pytest
import yaml
from mcap_ros2.reader import read_ros2_messages
from rosbags.rosbag2 import Reader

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


def test_record_bad_arguments_exit_2(tmp_path):
    (tmp_path / "exists").mkdir()
    for args in (["-o", str(tmp_path / "exists")], ["-o", str(tmp_path / "x"), "--topics", "/nope"],
                 ["-o", str(tmp_path / "y"), "--topics", "/nope:foo_msgs/msg/Bar"]):
        p = bt.run_cli(["-m", "multigait_control.bags.record", *args])
        lines = p.stderr.strip().splitlines()
        assert p.returncode == 2 and len(lines) == 1 and lines[0].startswith("record: error: "), p.stderr
