"""Command profiles, teleop key handling, selector start-up errors, the policy watchdog."""

import subprocess
import sys
import time

import numpy as np
import pytest

from multigait_control.core.profiles import VelocityProfile
from multigait_control.nodes.teleop import TeleopState
from multigait_msgs_py import robot


def test_profile_ramps_and_holds():
    p = VelocityProfile.from_dict({"rate": 10, "segments": [
        {"hold": {"speed": 0.2, "duration": 2.0}},
        {"ramp": {"from": 0.2, "to": 1.2, "duration": 4.0}},
        {"hold": {"speed": 1.2, "duration": 1.0, "yaw_rate": 0.3}},
    ]})
    assert p.duration == pytest.approx(7.0)
    assert p.command(1.0) == (0.2, 0.0)
    assert p.command(4.0)[0] == pytest.approx(0.7)
    assert p.command(6.5) == (1.2, 0.3)
    assert p.command(100.0) == (1.2, 0.3)


@pytest.mark.parametrize("bad", [
    {"segments": []},
    {"segments": [{"hold": {"speed": 0.2}}]},
    {"segments": [{"jump": {"speed": 0.2, "duration": 1}}]},
    {"segments": [{"hold": {"speed": float("nan"), "duration": 1}}]},
    {"segments": [{"hold": {"speed": 0.1, "duration": -1}}]},
])
def test_bad_profiles_are_rejected(bad):
    with pytest.raises(ValueError):
        VelocityProfile.from_dict(bad)


def test_shipped_profiles_cover_table5():
    ramp = VelocityProfile.load("ramp")
    speeds = [ramp.command(t)[0] for t in np.arange(0, ramp.duration, 0.1)]
    assert min(speeds) < 0.38 and max(speeds) > 2.0  # walk ... gallop 3.2 Hz
    assert VelocityProfile.load("steps").duration > 10
    with pytest.raises(FileNotFoundError, match="ramp"):
        VelocityProfile.load("no_such_profile")


def test_teleop_help_needs_no_terminal():
    """--help prints the usage and the keys with stdin not a TTY; a real start without one is refused."""
    run = [sys.executable, "-m", "multigait_control.teleop"]
    helped = subprocess.run([*run, "--help"], stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=60)
    assert helped.returncode == 0, helped.stderr
    assert helped.stdout.startswith("usage: teleop") and "w / s" in helped.stdout and "TTY" not in helped.stderr
    refused = subprocess.run(run, stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=60)
    assert refused.returncode == 2 and "interactive terminal" in refused.stderr


def test_teleop_keys():
    s = TeleopState()
    for k in "www":
        assert s.apply(k)
    assert s.vx == pytest.approx(0.3)
    s.apply("a")
    assert s.wz == pytest.approx(0.1)
    for _ in range(10):
        s.apply("d")
    assert s.wz == pytest.approx(-0.5)
    s.apply(" ")
    assert (s.vx, s.wz) == (0.0, 0.0)
    s.apply("s")
    assert s.vx == 0.0
    assert not s.apply("q")


def run_node(args, timeout=60):
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True, timeout=timeout)


@pytest.mark.ros
def test_learned_selector_without_file_is_a_startup_error(tmp_path):
    r = run_node(["multigait_control.nodes.selector", "--ros-args", "-p", "mode:=learned",
                  "-p", f"policy_dir:={tmp_path}"])
    assert r.returncode == 2
    assert "selector.pt" in r.stderr + r.stdout and "does not exist" in r.stderr + r.stdout


@pytest.mark.ros
def test_policy_node_refuses_missing_policies(tmp_path):
    r = run_node(["multigait_control.nodes.policy", "--ros-args", "-p", f"policy_dir:={tmp_path}"])
    assert r.returncode == 2
    assert "missing trained policies" in r.stderr + r.stdout


@pytest.mark.ros
def test_policy_watchdog_goes_to_stance_when_states_stop(tmp_path):
    """Feed the policy node a few states of a crouched robot, stop: it must hold the joints where
    they were last measured (not jump to the nominal pose) and say why."""
    from sensor_msgs.msg import Imu, JointState

    from multigait_control.testing.untrained import write_policy_dir
    from multigait_msgs_py import topics
    from multigait_msgs_py.rosutil import to_stamp
    from ros_probe import Probe, standing_state

    write_policy_dir(tmp_path)
    crouched = robot.DEFAULT_JOINT_POS.copy()
    crouched[1::3] += 0.25
    crouched[2::3] -= 0.5
    probe = Probe("watchdog_probe")
    pub_js = probe.node.create_publisher(JointState, topics.JOINT_STATES, topics.sensor_qos())
    pub_imu = probe.node.create_publisher(Imu, topics.IMU, topics.sensor_qos())
    node = subprocess.Popen([sys.executable, "-m", "multigait_control.nodes.policy", "--ros-args",
                             "-p", f"policy_dir:={tmp_path}", "-p", "state_timeout:=0.5"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.monotonic() + 60
        k = 0
        while time.monotonic() < deadline and len(probe.get(topics.JOINT_COMMAND)) < 5:
            imu, js = standing_state(to_stamp(0.02 * k))
            js.position = crouched.tolist()
            pub_imu.publish(imu)
            pub_js.publish(js)
            k += 1
            time.sleep(0.02)
        assert len(probe.get(topics.JOINT_COMMAND)) >= 5, "the policy node never answered"
        probe.clear()
        time.sleep(1.5)  # states stopped: the watchdog fires after 0.5 s
        cmds = probe.get(topics.JOINT_COMMAND)
        assert cmds, "no stance command after the states stopped"
        np.testing.assert_allclose(cmds[-1][2].position, crouched, atol=1e-6)
    finally:
        node.terminate()
        out, _ = node.communicate(timeout=20)
        probe.close()
    assert "holding the joints where they are" in out


@pytest.mark.ros
@pytest.mark.parametrize("node, param", [
    ("multigait_sim.sim", "terrain:=moon"), ("multigait_sim.sim", "joint_state_rate:=300.0"),
    ("multigait_sim.sim", "command_timeout:=-1.0"), ("multigait_sim.sim", "joint_damping:=-0.5"),
    ("multigait_sim.sim", "tf_rate:=300.0"), ("multigait_control.nodes.foxglove", "status_rate:=0.0"),
    ("multigait_control.nodes.policy", "state_timeout:=-1.0"), ("multigait_control.nodes.policy", "cmd_timeout:=0.0"),
    ("multigait_control.nodes.selector", "period:=-0.2"), ("multigait_control.nodes.selector", "mode:=magic"),
    ("multigait_control.nodes.selector", "cmd_timeout:=nan"), ("multigait_control.nodes.policy", "cmd_accel:=-1.0"),
    ("multigait_control.nodes.policy", "switch_blend_s:=-0.3"),
])
def test_bad_startup_parameters_give_one_fatal_line_and_exit_2(node, param):
    r = run_node([node, "--ros-args", "-p", param])
    assert r.returncode == 2, r.stdout + r.stderr
    out = r.stdout + r.stderr
    assert "Traceback" not in out and "[FATAL]" in out
    assert param.split(":=")[0].split("_")[0] in out.split("[FATAL]")[1]
