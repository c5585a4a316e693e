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
    cfg, stack = _trotting_stack(tmp_path)
    probe = Probe("fault_probe")
    restarted = None
    try:
        with stack:
            probe.wait_for(lambda: len(probe.get(topics.JOINT_COMMAND)) > 50, 60, "/joint_command from the policy")
            _drive_sim(probe, 4.0)  # trot at 0.6 m/s (FSM: trot 1.2 Hz)
            probe.clear()
            os.killpg(stack.procs["policy"].pid, signal.SIGKILL)
            t_kill = time.monotonic()
            def stance_diag():
                # the entry message, or the sim's periodic status saying it is in the stance (it may
                # have entered it a moment before the kill, on a stalled tick, and so not again)
                return [w for w, _, m in probe.get(topics.DIAGNOSTICS)
                        if "safe stance" in m.status[0].message
                        or any(kv.key == "safe_stance" and kv.value == "True" for kv in m.status[0].values)]

            probe.wait_for(lambda: bool(stance_diag()), 5.0, "the sim's safe-stance diagnostic")
            t_diag = stance_diag()[0]
            time.sleep(3.0)
            odom = probe.get(topics.ODOM)
            heights = [m.pose.pose.position.z for _, _, m in odom]
            tilts = [_tilt_deg(m) for _, _, m in odom]
            assert t_diag - t_kill < 1.0, t_diag - t_kill
            # the crouched stance kept the recipe-2 walk and 0.6 m/s trot up in 32 of 32 stops on the
            # core (the nominal-pose stance: 29 of 32; SimConfig's comment)
            print(f"stance after the kill: min trunk height {min(heights):.3f} m, max tilt {max(tilts):.1f} deg")
            assert min(heights) > 0.15 and max(tilts) < 30.0, (min(heights), max(tilts))
            assert "safe stance" in (tmp_path / "logs" / "sim.log").read_text()
            # a restarted policy node takes over from the stance and tracks the command again
            probe.clear()
            restarted = subprocess.Popen(commands(cfg)["policy"], env=stack.env, stdout=subprocess.DEVNULL,
                                         stderr=subprocess.STDOUT, start_new_session=True)
            probe.wait_for(lambda: len(probe.get(topics.JOINT_COMMAND)) > 0, 60, "/joint_command after the restart")
            t_back = time.monotonic()
            t_first = probe.get(topics.JOINT_COMMAND)[0][1]  # sim time of the new node's first target seen
            _drive_sim(probe, 5.0)
            odom = probe.get(topics.ODOM)
            t0 = odom[0][0]
            v = np.array([m.twist.twist.linear.x for m in _in_window(odom, t_first + 3.0)])
            assert abs(float(np.mean(v)) - 0.6) < 0.2, float(np.mean(v))
            assert t0 <= t_back + 1.0
            # No jump: the restarted runner ramps its targets in over 0.5 s from the joint positions
            # of its first tick (the stance's crouched pose); without the ramp the first target was
            # 1.03 rad from the pose. The sim says how far the first target it took was from the
            # joints. (The probe's first target is no measure: it may match the new publisher late,
            # once 0.58 rad from the pose, the ramp half done.)
            jumps = [float(kv.value) for _, _, m in probe.get(topics.DIAGNOSTICS) if m.status[0].name == "multigait_sim"
                     for kv in m.status[0].values if kv.key == "resume_jump_rad"]
            assert jumps, "no resume diagnostic from the sim"
            print(f"first target after the restart: {jumps[0]:.3f} rad from the joints")
            assert jumps[0] < 0.3, jumps
    finally:
        if restarted is not None and restarted.poll() is None:
            os.killpg(restarted.pid, signal.SIGINT)
            restarted.wait(timeout=10)
        probe.close()


def _trotting_stack(tmp_path):
    policies = REPO / "policies"
    if not all((policies / f"{g}.pt").exists() for g in ("walk", "trot", "gallop")):
        pytest.skip("no trained policies")
    jd = trained_joint_dynamics(load_policy(policies / "trot.pt").metadata)
    cfg = StackConfig(mode="realtime", selector="fsm", policy_dir=str(policies),
                      extra_sim_params={"joint_damping": jd.damping, "joint_frictionloss": jd.frictionloss,
                                        "joint_armature": jd.armature})
    stack = Stack(cfg, log_dir=str(tmp_path / "logs"))
    stack.env["ROS_DOMAIN_ID"] = os.environ["ROS_DOMAIN_ID"]
    return cfg, stack


def _drive(probe, seconds, vx=0.6):
    """Teleop: /cmd_vel at 10 Hz for ``seconds`` of wall time."""
    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end:
        probe.send_cmd_vel(vx)
        time.sleep(0.1)


def _drive_sim(probe, sim_seconds, vx=0.6, wall_cap=60.0) -> tuple[float, float]:
    """Teleop at 10 Hz until the sim has advanced ``sim_seconds`` by its /joint_states stamps,
    counted from the first state the probe receives; returns that window (t0, t1) in sim time.

    The behaviour under test is defined in sim time. A machine that stalls (CI once ran
    3 s of wall time in which the real-time sim, which drops its debt after such a lag,
    advanced 0.1 s) would otherwise shorten a wall-time window to a few ticks.
    """
    deadline = time.monotonic() + wall_cap
    t0 = None
    while True:
        now = probe.latest_stamp()
        if now >= 0.0 and t0 is None:
            t0 = now
        if t0 is not None and now >= t0 + sim_seconds:
            return t0, now
        if time.monotonic() > deadline:
            raise AssertionError(f"the sim advanced {0.0 if t0 is None else now - t0:.2f} s of the "
                                 f"{sim_seconds} s asked in {wall_cap} s of wall time")
        probe.send_cmd_vel(vx)
        time.sleep(0.1)


def _in_window(msgs, t0, t1=float("inf")):
    """The messages of a probe list stamped within [t0, t1] (sim time)."""
    return [m for _, stamp, m in msgs if t0 - 1e-9 <= stamp <= t1 + 1e-9]


def _restart(stack, cfg, name):
    p = subprocess.Popen(commands(cfg)[name], env=stack.env, stdout=open(stack.log_dir + f"/{name}2.log", "w"),
                         stderr=subprocess.STDOUT, start_new_session=True)
    stack.procs[name + "2"] = p  # stopped with the stack
    return p


def test_killed_selector_keeps_the_gait_in_force_and_a_restart_picks_up(tmp_path):
    from multigait_msgs_py.codec import gait_command_from_msg

    cfg, stack = _trotting_stack(tmp_path)
    probe = Probe("selector_fault_probe")
    try:
        with stack:
            probe.wait_for(lambda: len(probe.get(topics.JOINT_COMMAND)) > 50, 60, "/joint_command from the policy")
            _drive_sim(probe, 3.0)
            before = gait_command_from_msg(probe.get(topics.GAIT_COMMAND)[-1][2])
            os.killpg(stack.procs["selector"].pid, signal.SIGKILL)
            probe.clear()
            t_clear = time.monotonic()
            t0, t1 = _drive_sim(probe, 3.0)
            # the selector is gone (a command it sent before the kill may still reach a busy probe)
            assert not [w for w, _, _ in probe.get(topics.GAIT_COMMAND) if w > t_clear + 1.0]
            v = [m.twist.twist.linear.x for m in _in_window(probe.get(topics.ODOM), t1 - 1.5, t1)]
            assert abs(float(np.mean(v)) - 0.6) < 0.2, float(np.mean(v))  # still trotting on the gait in force
            # and the policy answered (nearly) every 20 ms control period of the window
            ticks = len(_in_window(probe.get(topics.JOINT_COMMAND), t0, t1))
            assert ticks > 0.8 * (t1 - t0) / 0.02, (ticks, t0, t1)
            probe.clear()
            _restart(stack, cfg, "selector")
            deadline = time.monotonic() + 60
            while not probe.get(topics.GAIT_COMMAND) and time.monotonic() < deadline:
                _drive(probe, 0.2)  # the teleop keeps sending while the selector comes back
            _drive(probe, 1.0)
            after = [gait_command_from_msg(m) for _, _, m in probe.get(topics.GAIT_COMMAND)]
            assert all(c.active_gait == before.active_gait for c in after)  # picks up without a jump
            assert all(abs(c.frequency - before.frequency) < 1e-6 for c in after)
            assert min(m.pose.pose.position.z for _, _, m in probe.get(topics.ODOM)) > 0.15
    finally:
        probe.close()


def test_killed_sim_puts_the_policy_in_its_stance_once_and_a_restarted_sim_is_driven_again(tmp_path):
    cfg, stack = _trotting_stack(tmp_path)
    probe = Probe("sim_fault_probe")
    try:
        with stack:
            probe.wait_for(lambda: len(probe.get(topics.JOINT_COMMAND)) > 50, 60, "/joint_command from the policy")
            _drive_sim(probe, 2.0)
            os.killpg(stack.procs["sim"].pid, signal.SIGKILL)
            seen = probe.take(topics.JOINT_STATES)
            _drive(probe, 2.0)
            seen += probe.get(topics.JOINT_STATES)  # any still in flight when the sim died

            def safe_diags():
                return [m for _, _, m in probe.get(topics.DIAGNOSTICS)
                        if m.status[0].name == "multigait_policy" and m.status[0].level == bytes([2])]

            assert len(safe_diags()) == 1, [m.status[0].message for m in safe_diags()]  # said once
            # the policy holds the joints where the sim's last state put them (no jump to the nominal pose)
            stance = probe.get(topics.JOINT_COMMAND)[-1][2]
            states = {(m.header.stamp.sec, m.header.stamp.nanosec): m for _, _, m in seen}
            held = states.get((stance.header.stamp.sec, stance.header.stamp.nanosec))
            assert held is not None, "the held targets are not those of a state the sim sent"
            np.testing.assert_allclose(stance.position, np.clip(held.position, robot.JOINT_LOWER, robot.JOINT_UPPER),
                                       atol=1e-6)
            probe.clear()
            _restart(stack, cfg, "sim")
            probe.wait_for(lambda: len(probe.get(topics.JOINT_COMMAND)) > 100, 60, "/joint_command for the new sim")
            _, t1 = _drive_sim(probe, 4.0)
            cmds = probe.get(topics.JOINT_COMMAND)
            odom = probe.get(topics.ODOM)
            assert cmds[-1][1] > 3.0  # ticking on the new sim's clock
            assert min(m.pose.pose.position.z for _, _, m in odom) > 0.15
            v = [m.twist.twist.linear.x for m in _in_window(odom, t1 - 1.0, t1)]
            assert float(np.mean(v)) > 0.3, float(np.mean(v))  # and it trots again
        log = (tmp_path / "logs" / "policy.log").read_text()
        assert log.count("holding the joints where they are") == 1 and "state streams are back" in log
    finally:
        probe.close()
