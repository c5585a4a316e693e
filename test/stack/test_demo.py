"""The headless demo as a user runs it: refusal without policies, and a short recorded run."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from multigait_control.bags.reader import Bag
from multigait_control.bags.types import cdr_stamp_ns
from multigait_control.testing.untrained import write_policy_dir
from multigait_msgs_py import topics

#: Multi-process ROS tests: `pytest -m "not ros"` skips them for a fast loop.
pytestmark = [pytest.mark.ros, pytest.mark.filterwarnings("ignore::DeprecationWarning")]


def _demo(args, timeout=300):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.run([sys.executable, "-m", "multigait_control.stack.demo", *args], env=env, capture_output=True,
                          text=True, timeout=timeout)


def test_demo_without_policies_names_what_is_missing(tmp_path):
    (tmp_path / "pol").mkdir()
    p = _demo(["--policy-dir", str(tmp_path / "pol"), "--out", str(tmp_path / "out")], timeout=60)
    assert p.returncode == 2
    assert "walk.pt" in p.stderr and "Traceback" not in p.stderr


def test_short_demo_summarises_and_records_from_t0(tmp_path):
    policies = write_policy_dir(tmp_path / "pol")
    profile = tmp_path / "short.yaml"
    profile.write_text("rate: 20\nsegments:\n  - hold: {speed: 0.2, duration: 2.0}\n"
                       "  - hold: {speed: 0.7, duration: 2.0}\n")
    out, bag = tmp_path / "out", tmp_path / "bag"
    p = _demo(["--policy-dir", str(policies), "--profile", str(profile), "--out", str(out), "--record", str(bag)])
    assert p.returncode == 0, p.stderr[-3000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["duration_s"] >= 4.0
    assert [(s["from"][0], s["to"][0]) for s in summary["switches"]] == [("walk", "trot")]
    assert summary["gaits"]["walk"]["share"] > 0 and summary["gaits"]["trot"]["share"] > 0
    assert (out / "demo_trace.png").stat().st_size > 10_000
    assert "walk" in p.stdout and "gait switches" in p.stdout
    with Bag(bag) as b:
        assert b.topics[topics.JOINT_STATES].count > 800 and b.topics[topics.CMD_VEL_APPLIED].count > 200
        first = min(cdr_stamp_ns(d) for *_, d in b.messages([topics.JOINT_STATES]))
    assert first == 0  # the sim waited for the recorder
    again = _demo(["--policy-dir", str(policies), "--profile", str(profile), "--out", str(out), "--record", str(bag)])
    assert again.returncode == 2 and "exists already" in again.stderr


def test_the_stack_stands_still_at_a_zero_command(tmp_path):
    """Issue 29's zero command through the whole stack (committed walk, FSM): after walking at
    0.3 m/s, 7 s at zero; the robot may move at most 0.03 m/s on average once it has stopped."""
    profile = tmp_path / "stop.yaml"
    profile.write_text("rate: 20\nsegments:\n  - hold: {speed: 0.3, duration: 3.0}\n"
                       "  - hold: {speed: 0.0, duration: 7.0}\n")
    out = tmp_path / "out"
    p = _demo(["--profile", str(profile), "--out", str(out), "--no-record", "--selector", "fsm"])
    assert p.returncode == 0, p.stderr[-3000:]
    summary = json.loads((out / "summary.json").read_text())
    st = summary["standstill"]
    assert st["duration_s"] > 4.0 and st["mean_abs_speed"] <= 0.03
    assert summary["gaits"]["walk"]["mean_speed"] > 0.05  # it did walk first
    assert "at a zero command" in p.stdout
