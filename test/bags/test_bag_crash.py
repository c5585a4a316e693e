"""A recorder killed with SIGKILL while recording /joint_states at 1 kHz: reindex recovers the bag,
which then opens with rosbags and the mcap reader, missing at most the last second."""

import signal

import bag_testutil as bt
import pytest

from multigait_control.bags.reader import Bag
from multigait_control.bags.reindex import reindex
from multigait_control.bags.types import BagError, cdr_stamp_ns
from multigait_msgs_py import topics

#: Multi-process ROS tests: `pytest -m "not ros"` skips them for a fast loop.
pytestmark = [pytest.mark.ros, pytest.mark.filterwarnings("ignore::DeprecationWarning")]


@pytest.fixture(autouse=True)
def _no_leftover_processes():
    yield
    bt.kill_started()


def test_sigkilled_recorder_bag_is_recovered_by_reindex(tmp_path):
    from sensor_msgs.msg import JointState

    bag = tmp_path / "bag"
    ros = bt.RosSide("crash_probe")
    try:
        probe = ros.probe(topics.JOINT_STATES, JointState, topics.sensor_qos(20000))
        sim = bt.start(["-m", "multigait_sim.sim", "--ros-args", "-p", "mode:=realtime",
                        "-p", "joint_state_rate:=1000.0"])
        rec = bt.start(["-m", "multigait_control.bags.record", "-o", str(bag), "--topics", topics.JOINT_STATES,
                        "--use-sim-time-stamps"])
        bt.wait_for_line(rec, "/joint_states: 1 publisher")
        # 3,000 states sent while recording (3 s of a sim that keeps real time; longer on a loaded
        # machine, where a fixed wall time once gave only 1,339)
        n0 = len(probe)
        ros.spin_for(60.0, until=lambda: len(probe) - n0 >= 3000)
        rec.send_signal(signal.SIGKILL)
        rec.wait(timeout=10)
        ros.spin_for(0.2)
        killed_at = max(s for s, _, _ in probe)  # newest state sent before the kill (ns of sim time)
        bt.stop(sim, signal.SIGINT)
    finally:
        ros.close()
    with pytest.raises(BagError):  # as the recorder left it
        with Bag(bag) as b:
            list(b.messages())
    summary = reindex(bag)
    assert (tmp_path / "bag.crashed").is_dir()  # the original is kept
    with Bag(bag) as b:
        stamps = sorted(cdr_stamp_ns(d) for *_, d in b.messages([topics.JOINT_STATES]))
    assert summary.message_count == len(stamps) > 2000
    missing_s = (killed_at - stamps[-1]) / 1e9
    print(f"recovered {len(stamps)} joint states; the last {missing_s:.3f} s before the kill are missing")
    assert missing_s <= 1.0
    # the mcap package's own (seeking) reader opens it too
    from mcap.reader import make_reader

    with open(next(bag.glob("*.mcap")), "rb") as f:
        n = sum(1 for _ in make_reader(f).iter_messages())
    assert n == len(stamps)
