"""Faults in real time with the FSM and a trotting robot: a killed policy node never drops the robot."""

from __future__ import annotations

import os
import signal
import subprocess
import time

import numpy as np
import pytest
from conftest import REPO

from multigait_control.core.policy_file import load_policy, trained_joint_dynamics
from multigait_control.stack.bringup import Stack, commands
from multigait_control.stack.config import StackConfig
from multigait_msgs_py import robot, topics
from ros_probe import Probe

#: Multi-process ROS tests: `pytest -m "not ros"` skips them for a fast loop.
pytestmark = pytest.mark.ros


def _tilt_deg(odom_msg) -> float:
    q = odom_msg.pose.pose.orientation
    return float(np.degrees(np.arccos(np.clip(1.0 - 2.0 * (q.x * q.x + q.y * q.y), -1.0, 1.0))))


def test_killed_policy_node_puts_the_robot_in_the_stance_and_a_restart_takes_over(tmp_path):
    policies = REPO / "policies"
    if not all((policies / f"{g}.pt").exists() for g in ("walk", "trot", "gallop")):
        pytest.skip("no trained policies")
    jd = trained_joint_dynamics(load_policy(policies / "trot.pt").metadata)
    cfg = StackConfig(mode="realtime", selector="fsm", policy_dir=str(policies),
                      extra_sim_params={"joint_damping": jd.damping, "joint_frictionloss": jd.frictionloss,
                                        "joint_armature": jd.armature})
    stack = Stack(cfg, log_dir=str(tmp_path / "logs"))
    stack.env["ROS_DOMAIN_ID"] = os.environ["ROS_DOMAIN_ID"]
    probe = Probe("fault_probe")
    restarted = None
    try:
        with stack:
            probe.wait_for(lambda: len(probe.get(topics.JOINT_COMMAND)) > 50, 60, "/joint_command from the policy")
            t_end = time.monotonic() + 4.0
            while time.monotonic() < t_end:  # trot at 0.6 m/s (FSM: trot 1.2 Hz)
                probe.send_cmd_vel(0.6)
                time.sleep(0.1)
            probe.clear()
            os.killpg(stack.procs["policy"].pid, signal.SIGKILL)
            t_kill = time.monotonic()
            def stance_diag():
                return [w for w, _, m in probe.get(topics.DIAGNOSTICS) if "safe stance" in m.status[0].message]

            probe.wait_for(lambda: bool(stance_diag()), 5.0, "the sim's safe-stance diagnostic")
            t_diag = stance_diag()[0]
            time.sleep(3.0)
            odom = probe.get(topics.ODOM)
            heights = [m.pose.pose.position.z for _, _, m in odom]
            tilts = [_tilt_deg(m) for _, _, m in odom]
            assert t_diag - t_kill < 1.0, t_diag - t_kill
            assert min(heights) > 0.15 and max(tilts) < 30.0, (min(heights), max(tilts))
            assert "safe stance" in (tmp_path / "logs" / "sim.log").read_text()
            # a restarted policy node takes over from the stance and tracks the command again
            probe.clear()
            restarted = subprocess.Popen(commands(cfg)["policy"], env=stack.env, stdout=subprocess.DEVNULL,
                                         stderr=subprocess.STDOUT, start_new_session=True)
            probe.wait_for(lambda: len(probe.get(topics.JOINT_COMMAND)) > 0, 60, "/joint_command after the restart")
            t_back = time.monotonic()
            while time.monotonic() < t_back + 5.0:
                probe.send_cmd_vel(0.6)
                time.sleep(0.1)
            odom = probe.get(topics.ODOM)
            t0 = odom[0][0]
            v = np.array([m.twist.twist.linear.x for w, _, m in odom if w > t_back + 3.0])
            assert abs(float(np.mean(v)) - 0.6) < 0.2, float(np.mean(v))
            # No jump: the stance's target is the nominal pose and the restarted runner ramps its
            # targets in from it over 0.5 s (the probe may match the new publisher a few ticks
            # late); without the ramp the first target was 1.03 rad from the nominal pose.
            first = np.asarray(probe.get(topics.JOINT_COMMAND)[0][2].position)
            assert np.abs(first - robot.DEFAULT_JOINT_POS).max() < 0.5
            assert min(m.pose.pose.position.z for _, _, m in odom) > 0.15 and t0 <= t_back + 1.0
    finally:
        if restarted is not None and restarted.poll() is None:
            os.killpg(restarted.pid, signal.SIGINT)
            restarted.wait(timeout=10)
        probe.close()
