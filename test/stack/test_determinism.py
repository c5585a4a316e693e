"""Lock-step determinism whatever drives it: two recorded demo runs of one profile and seed are identical."""

import json
import os
import subprocess
import sys

import pytest

from multigait_control.bags.reader import Bag
from multigait_control.bags.types import cdr_stamp_ns, typestore
from multigait_control.core.paths import policy_dir
from multigait_control.testing.untrained import write_policy_dir
from multigait_msgs_py import topics
from multigait_msgs_py.codec import decode_gait_command

#: Multi-process ROS tests: `pytest -m "not ros"` skips them for a fast loop.
pytestmark = [pytest.mark.ros, pytest.mark.filterwarnings("ignore::DeprecationWarning")]

#: Walk, trot 1.2 Hz and gallop 2.4 Hz of Table 5: two gait switches within 4.5 s.
PROFILE = ("rate: 20\nsegments:\n  - hold: {speed: 0.2, duration: 1.5}\n  - hold: {speed: 0.7, duration: 1.5}\n"
           "  - hold: {speed: 1.3, duration: 1.5}\n")


def _streams(bag, t_end_ns):
    """Per topic, what a run put on it up to t_end: stamped messages as (stamp, bytes), sorted;
    /gait_command (no header) as its sequence of payloads."""
    out = {}
    with Bag(bag) as b:
        for topic in (topics.JOINT_STATES, topics.CMD_VEL_APPLIED):
            msgs = sorted({(cdr_stamp_ns(d), bytes(d)) for *_, d in b.messages([topic])})
            out[topic] = [m for m in msgs if m[0] <= t_end_ns]
        gaits = [bytes(d) for *_, d in b.messages([topics.GAIT_COMMAND])]
    # the selector ticks every 200 ms from t = 0; the runs last longer than t_end by a varying amount
    out[topics.GAIT_COMMAND] = gaits[: int(t_end_ns / 200e6) + 1]
    return out


def _gait_label(data: bytes) -> str:
    m = typestore().deserialize_cdr(data, topics.TOPIC_TYPES[topics.GAIT_COMMAND])
    return decode_gait_command([d.label for d in m.layout.dim], [int(d.size) for d in m.layout.dim], m.data).label


def _two_demo_runs(tmp_path, policies, selector):
    profile = tmp_path / "three.yaml"
    profile.write_text(PROFILE)
    runs = []
    for k in range(2):
        out, bag = tmp_path / f"out{k}", tmp_path / f"bag{k}"
        p = subprocess.run([sys.executable, "-m", "multigait_control.stack.demo", "--policy-dir", str(policies),
                            "--selector", selector, "--profile", str(profile), "--out", str(out), "--record", str(bag),
                            "--seed", "2"],
                           env=dict(os.environ, PYTHONUNBUFFERED="1"), capture_output=True, text=True, timeout=300)
        assert p.returncode == 0, p.stderr[-3000:]
        runs.append((out, bag))
    return runs


def _assert_identical(runs):
    a, b = (_streams(bag, 4_400_000_000) for _, bag in runs)
    for topic in a:
        assert len(a[topic]) > 10, topic
        assert a[topic] == b[topic], f"{topic}: the runs differ ({len(a[topic])} vs {len(b[topic])} messages)"
    assert a[topics.JOINT_STATES][0][0] == 0 and a[topics.CMD_VEL_APPLIED][0][0] == 0  # from t = 0
    assert len(a[topics.CMD_VEL_APPLIED]) == 221  # every 20 ms tick of [0, 4.4] s
    return a


def test_two_lockstep_demo_runs_record_identical_streams(tmp_path):
    runs = _two_demo_runs(tmp_path, write_policy_dir(tmp_path / "pol"), "fsm")
    switches = [json.loads((out / "summary.json").read_text())["switches"] for out, _ in runs]
    assert [(s["from"][0], s["to"][0]) for s in switches[0]] == [("walk", "trot"), ("trot", "gallop")]
    _assert_identical(runs)


def test_two_lockstep_runs_of_the_learned_selector_are_identical(tmp_path):
    """The learned selector's tick at t observes the state and the stamped height map of t
    itself, waiting for them in lock-step: taking whatever had arrived (the lock-step sim runs up
    to a gait delay ahead, /imu and /height_map come on their own subscriptions) made two demo
    runs of one seed differ (RMSE 0.14129 against 0.14156 over the ramp)."""
    runs = _two_demo_runs(tmp_path, policy_dir(), "learned")
    summaries = [json.loads((out / "summary.json").read_text()) for out, _ in runs]
    assert summaries[0]["selector"] == "learned"
    streams = _assert_identical(runs)
    gaits = {_gait_label(d) for d in streams[topics.GAIT_COMMAND][3:]}
    assert len(gaits) >= 2, gaits  # its own decisions (the FSM stands in for the first 0.5 s)


def test_a_command_profile_that_starts_late_still_drives_the_first_lockstep_tick(tmp_path):
    """The policy and the selector wait for the first stamped command however long the profile
    takes to start (here 2 s longer than their ``lockstep_wait_s``): on a timeout, the first
    tick would run on /cmd_vel's standing command and the run would depend on start-up times."""
    import time

    from multigait_control.stack.bringup import Stack, commands
    from multigait_control.stack.config import StackConfig
    from ros_probe import Probe

    profile = tmp_path / "late.yaml"
    profile.write_text("rate: 20\nsegments:\n  - hold: {speed: 0.2, duration: 1.0}\n")
    cfg = StackConfig(mode="lockstep", selector="fsm", policy_dir=str(write_policy_dir(tmp_path / "pol")),
                      profile=str(profile), seed=2, wait_subscribers=2,  # the policy node and the probe
                      cmd_accel=0.0)  # the first tick's raw 0.2 m/s tells the profile's command from standing
    stack = Stack(cfg, log_dir=str(tmp_path / "logs"))
    stack.env["ROS_DOMAIN_ID"] = os.environ["ROS_DOMAIN_ID"]
    cmds = commands(cfg)
    probe = Probe("late_profile_probe")
    try:
        for name in ("sim", "policy", "selector"):
            stack._spawn(name, cmds[name])
        probe.wait_for(lambda: probe.get(topics.JOINT_STATES), 120, "the lock-step sim's state at t = 0")
        time.sleep(4.0)  # lockstep_wait_s (2 s) and more
        assert not probe.get(topics.CMD_VEL_APPLIED), "the first tick ran without the profile"
        stack._spawn("profile", cmds["profile"])
        probe.wait_for(lambda: len(probe.get(topics.CMD_VEL_APPLIED)) >= 5, 60, "ticks driven by the profile")
        first = min(probe.get(topics.CMD_VEL_APPLIED), key=lambda m: m[1])
        assert first[1] == 0.0 and abs(first[2].twist.linear.x - 0.2) < 1e-9, (first[1], first[2].twist.linear.x)
        assert "waiting for the first /cmd_vel_stamped" in (tmp_path / "logs" / "selector.log").read_text()
        assert "waiting for the first" in (tmp_path / "logs" / "policy.log").read_text()
    finally:
        stack.stop()
        probe.close()
