"""End-to-end: the three nodes as real processes over DDS on a private domain."""

from __future__ import annotations

import time

import numpy as np
import pytest

from multigait_control.stack.bringup import Stack
from multigait_control.stack.config import StackConfig
from multigait_control.stack.cpu import CpuMeter
from multigait_control.testing.untrained import write_policy_dir
from multigait_msgs_py import topics
from multigait_msgs_py.codec import gait_command_from_msg, labelled_msg
from ros_probe import Probe, median_rate, received_between, sim_window, stamped_rate

#: Multi-process ROS tests: `pytest -m "not ros"` skips them for a fast loop.
pytestmark = pytest.mark.ros


@pytest.fixture(scope="module")
def policy_dir(tmp_path_factory):
    return str(write_policy_dir(tmp_path_factory.mktemp("policies")))


@pytest.fixture(scope="module")
def probe():
    p = Probe()
    yield p
    p.close()


def gait_of(entry):
    cmd = gait_command_from_msg(entry[2])
    return cmd.active_gait, round(cmd.frequency, 3)


def test_realtime_rates_fsm_switching_and_bad_input(policy_dir, probe, tmp_path):
    cfg = StackConfig(mode="realtime", selector="fsm", policy_dir=policy_dir, joint_state_rate=200.0)
    stack = Stack(cfg, log_dir=str(tmp_path / "logs"))
    stack.env["ROS_DOMAIN_ID"] = __import__("os").environ["ROS_DOMAIN_ID"]
    with stack:
        # a teleop at rest sends zero: the selector's first ticks wait for a velocity command
        deadline = time.monotonic() + 60
        while len(probe.get(topics.JOINT_COMMAND)) <= 50 or not probe.get(topics.GAIT_COMMAND):
            assert time.monotonic() < deadline, "no /joint_command and /gait_command from the stack"
            probe.send_cmd_vel(0.0)
            time.sleep(0.1)
        probe.clear()
        probe.wait_for(lambda: probe.get(topics.JOINT_STATES), 10, "/joint_states")
        pids = {n: p.pid for n, p in stack.procs.items()}
        meter = CpuMeter()
        meter.start(pids, probe.latest_stamp())
        t_end = time.monotonic() + 4.0
        while time.monotonic() < t_end:
            probe.send_cmd_vel(0.0)
            time.sleep(0.1)
        cpu = meter.stop(pids, probe.latest_stamp())
        js, jc, gc = (probe.get(t) for t in (topics.JOINT_STATES, topics.JOINT_COMMAND, topics.GAIT_COMMAND))
        # All three nodes run on sim time, so each wall rate is its nominal rate times the sim's
        # real-time factor. The sim is paced to the wall clock and never runs ahead of it; when
        # the CPU cannot keep up (on this VM the host took 30 % of it as steal time at times) it
        # drops the debt and says so in its log. The nodes' own CPU need per sim second must fit
        # the machine with room to spare; falling far short is then only allowed to a machine
        # that had no CPU left to give (stack.cpu).
        a, b = sim_window(js)
        rtf = (b[1] - a[1]) / (b[0] - a[0])
        print(f"real-time factor {rtf:.3f}, /joint_states {stamped_rate(js, a, b):.1f} Hz, "
              f"/gait_command {median_rate(gc):.2f} Hz, CPU {cpu}")
        assert 0 < cpu["per_sim_s"]["sim"] < 0.5, cpu
        assert sum(cpu["per_sim_s"].values()) < 0.5 * cpu["cores"], cpu
        assert rtf < 1.02, rtf
        if rtf < 0.95:
            assert "real-time overrun" in (tmp_path / "logs" / "sim.log").read_text(), rtf
            assert rtf > 0.8 or cpu["saturated"], (rtf, cpu)
        assert stamped_rate(js, a, b) == pytest.approx(200.0 * rtf, rel=0.05)
        assert stamped_rate(jc, a, b) == pytest.approx(50.0 * rtf, rel=0.05)
        # /gait_command has no stamp: its rate is read from the gaps between receipts, and the
        # count between the probe's two least-delayed instants says no tick went missing.
        assert median_rate(gc) == pytest.approx(5.0 * rtf, rel=0.05)
        assert abs(received_between(gc, a, b) - 5.0 * (b[1] - a[1])) <= 1.0
        # In sim time the rates are exact: stamps on the 5 ms, 20 ms grids.
        js_stamps = np.array([e[1] for e in js])
        np.testing.assert_allclose(np.diff(js_stamps)[np.diff(js_stamps) < 0.01], 0.005, atol=1e-6)
        jc_stamps = np.array([e[1] for e in jc])
        np.testing.assert_allclose(np.round(jc_stamps / 0.02) * 0.02, jc_stamps, atol=1e-6)

        # /cmd_vel steps through Table 5's ranges switch the FSM's gait and frequency.
        expected = [(0.2, ("walk", 0.8)), (0.6, ("trot", 1.2)), (1.4, ("gallop", 2.4)), (2.4, ("gallop", 3.2))]
        for speed, want in expected:
            probe.clear()
            for _ in range(10):
                probe.send_cmd_vel(speed)
                time.sleep(0.1)
            got = [gait_of(e) for e in probe.get(topics.GAIT_COMMAND)]
            assert got and got[-1] == want, (speed, got)

        # A NaN /cmd_vel is rejected: the gait stays, every node keeps running.
        probe.clear()
        for _ in range(5):
            probe.send_cmd_vel(float("nan"))
            time.sleep(0.1)
        time.sleep(0.5)
        assert gait_of(probe.get(topics.GAIT_COMMAND)[-1]) == ("gallop", 3.2)
        # A malformed /gait_command (wrong labels, then NaN) is rejected by the policy node.
        probe.gait_pub.publish(labelled_msg([("weights", np.array([1.0, 0, 0])), ("bogus", np.zeros(12))]))
        bad = labelled_msg([("weights", np.array([np.nan, 0, 0])), ("phase_offset", np.zeros(4)),
                            ("duty_cycle", np.full(4, 0.5)), ("period", np.full(4, 0.5))])
        probe.gait_pub.publish(bad)
        probe.clear()
        time.sleep(1.0)
        assert len(probe.get(topics.JOINT_COMMAND)) > 40
        assert not stack.dead(), stack.dead()
    log = (tmp_path / "logs" / "policy.log").read_text()
    assert "rejected /gait_command" in log
    assert "non-finite" in (tmp_path / "logs" / "selector.log").read_text()


def run_lockstep(policy_dir, probe, seconds: float, seed: int, rate: float = 200.0, tmp=None):
    # The sim holds t = 0 until the policy node and the probe both subscribe.
    cfg = StackConfig(mode="lockstep", selector="fixed", gait="trot", frequency=2.0, seed=seed,
                      policy_dir=policy_dir, joint_state_rate=rate,
                      wait_subscribers=2)
    stack = Stack(cfg, log_dir=str(tmp) if tmp else None, quiet=True)
    stack.env["ROS_DOMAIN_ID"] = __import__("os").environ["ROS_DOMAIN_ID"]
    probe.clear()
    with stack:
        probe.wait_for(lambda: probe.latest_stamp() >= seconds, 120, f"{seconds} s of lock-step sim time")
        assert not stack.dead(), stack.dead()
    return probe.get(topics.JOINT_STATES)


def test_lockstep_runs_with_one_seed_are_identical(policy_dir, probe, tmp_path):
    a = run_lockstep(policy_dir, probe, 2.0, seed=7, tmp=tmp_path / "a")
    b = run_lockstep(policy_dir, probe, 2.0, seed=7, tmp=tmp_path / "b")

    def boundary_states(entries):
        out = {}
        for _, stamp, msg in entries:
            if stamp <= 2.0 and abs(stamp / 0.02 - round(stamp / 0.02)) < 1e-6:
                out[round(stamp, 3)] = np.array(msg.position)
        return out

    sa, sb = boundary_states(a), boundary_states(b)
    common = sorted(set(sa) & set(sb))
    assert len(common) >= 100, len(common)  # 101 boundaries in [0, 2] s
    moved = max(np.abs(sa[t] - sa[common[0]]).max() for t in common)
    assert moved > 1e-3  # the robot did something
    for t in common:
        np.testing.assert_array_equal(sa[t], sb[t], err_msg=f"t={t}")


def test_lockstep_joint_states_at_1khz(policy_dir, probe):
    entries = run_lockstep(policy_dir, probe, 1.0, seed=1, rate=1000.0)
    stamps = np.array(sorted({round(e[1], 6) for e in entries if e[1] <= 1.0}))
    assert len(stamps) >= 990  # 1001 stamps in [0, 1] s at 1 ms
    assert stamps[0] <= 0.01  # the sim waited for the probe (without it: 0.44 s on CI)
    assert np.allclose(np.diff(stamps)[np.diff(stamps) < 0.0015], 0.001, atol=1e-7)
