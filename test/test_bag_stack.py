"""The recorder on the real stack (sim in lock-step, policy, selector): every /joint_states is in the bag."""

from __future__ import annotations

import signal

import bag_testutil as bt
import numpy as np
import pytest

from multigait_control.bagcore import Bag, cdr_stamp_ns
from multigait_msgs_py import topics

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


@pytest.fixture(autouse=True)
def _no_leftover_processes():
    yield
    bt.kill_started()


def test_recorder_captures_every_joint_state_of_the_stack(tmp_path):
    from sensor_msgs.msg import JointState

    from multigait_control.untrained import write_policy_dir

    policies = write_policy_dir(tmp_path / "policies")
    ros = bt.RosSide("stack_probe")
    procs = {}
    try:
        probe = ros.probe(topics.JOINT_STATES, JointState, topics.sensor_qos(10000))
        procs["record"] = bt.start(["-m", "multigait_control.record", "-o", str(tmp_path / "bag"), "--topics",
                                    topics.JOINT_STATES, topics.ODOM, topics.GAIT_COMMAND, topics.CLOCK])
        bt.wait_for_line(procs["record"], "recording")
        procs["policy"] = bt.start(["-m", "multigait_control.policy", "--ros-args", "-p", f"policy_dir:={policies}",
                                    "-p", "lockstep:=true"])
        procs["selector"] = bt.start(["-m", "multigait_control.selector", "--ros-args", "-p", "mode:=fixed",
                                      "-p", "gait:=trot"])
        procs["sim"] = bt.start(["-m", "multigait_sim.sim", "--ros-args", "-p", "mode:=lockstep",
                                 "-p", "joint_state_rate:=500.0"])
        # run until the probe has seen 3 s of sim time (1500 messages at 500 Hz) or 90 s of wall time
        ros.spin_for(90, until=lambda: len(probe) >= 1500)
        for name in ("sim", "policy", "selector"):  # the sim first: nothing is published after this
            code, _, err = bt.stop(procs.pop(name), signal.SIGINT)
        ros.spin_for(1.5)
        code, _, err = bt.stop(procs.pop("record"), signal.SIGINT)
    finally:
        for p in procs.values():
            p.kill()
            p.communicate()
        ros.close()
    assert code == 0, err
    assert len(probe) >= 500, "the stack did not run"
    with Bag(tmp_path / "bag") as b:
        rec = np.array([cdr_stamp_ns(d) for *_, d in b.messages([topics.JOINT_STATES])], np.int64)
    seen = np.array([p[0] for p in probe], np.int64)
    lo, hi = max(seen[0], rec[0]), min(seen[-1], rec[-1])
    assert hi - lo > 0.5e9
    # over the interval both were listening, the bag holds exactly what the probe received (re-sends too);
    # the first stamp is left out: lock-step re-sends of it may reach one before the other has matched
    in_rec = np.sort(rec[(rec > lo) & (rec <= hi)])
    in_probe = np.sort(seen[(seen > lo) & (seen <= hi)])
    assert in_rec.size > 500 and np.array_equal(in_rec, in_probe)
    # and no sim step is missing: unique stamps every 2 ms (500 Hz) from the first to the last
    u = np.unique(rec)
    assert np.all(np.diff(u) == 2_000_000), np.flatnonzero(np.diff(u) != 2_000_000)[:10]
    p = bt.run_cli(["-m", "multigait_control.analyze", str(tmp_path / "bag"), "-o", str(tmp_path / "an"),
                    "--no-plots"])
    assert p.returncode == 0, p.stderr
