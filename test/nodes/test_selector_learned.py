"""The selector node's learned mode on live topics (wall clock, no simulator)."""

import hashlib
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest

from multigait_msgs_py import topics
from multigait_msgs_py.gait_table import GAIT_NAMES

pytestmark = pytest.mark.ros


def _selector_dir(tmp_path):
    """The committed gait policies and a selector exported over them (untrained weights: this
    test checks the node's plumbing, not the decisions)."""
    import torch

    from multigait_control.core.paths import policy_dir
    from multigait_control.core.selector_observation import SelectorObsConfig
    from multigait_control.training.selector_model import make_actor
    from multigait_control.training.selector_runner import export_selector

    for g in GAIT_NAMES:
        shutil.copy(policy_dir() / f"{g}.pt", tmp_path / f"{g}.pt")
    hashes = {g: hashlib.sha256((tmp_path / f"{g}.pt").read_bytes()).hexdigest() for g in GAIT_NAMES}
    torch.manual_seed(0)
    cfg = SelectorObsConfig()
    export_selector(make_actor(cfg.obs_dim), cfg, hashes, {"iterations": 0}, tmp_path / "selector.pt")
    return tmp_path


def _stop(p):
    p.terminate()
    try:
        return p.communicate(timeout=10)[0]
    except subprocess.TimeoutExpired:
        p.kill()
        return p.communicate()[0]


def test_learned_mode_is_the_default_and_publishes_valid_gait_commands_at_5_hz(tmp_path):
    from rclpy.clock import Clock
    from sensor_msgs.msg import Imu, JointState
    from std_msgs.msg import Float32MultiArray

    from multigait_msgs_py.codec import gait_command_from_msg, labelled_msg
    from ros_probe import Probe, standing_state

    d = _selector_dir(tmp_path)
    probe = Probe("selector_learned_probe")
    pub_js = probe.node.create_publisher(JointState, topics.JOINT_STATES, topics.sensor_qos())
    pub_imu = probe.node.create_publisher(Imu, topics.IMU, topics.sensor_qos())
    pub_hm = probe.node.create_publisher(Float32MultiArray, topics.HEIGHT_MAP, topics.sensor_qos())
    node = subprocess.Popen([sys.executable, "-m", "multigait_control.nodes.selector", "--ros-args",
                             "-p", f"policy_dir:={d}"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True)
    clock = Clock()
    try:
        deadline, t_count, k = time.monotonic() + 60, None, 0
        while time.monotonic() < deadline:
            imu, js = standing_state(clock.now().to_msg())
            pub_imu.publish(imu)
            pub_js.publish(js)
            if k % 40 == 0:
                pub_hm.publish(labelled_msg([("height", np.full(91, 0.3))]))
                probe.send_cmd_vel(1.0)
            k += 1
            time.sleep(0.005)
            if t_count is None and len(probe.get(topics.GAIT_COMMAND)) >= 5:
                probe.clear()
                t_count = time.monotonic()
            if t_count is not None and time.monotonic() > t_count + 4.0:
                break
        got = probe.get(topics.GAIT_COMMAND)
    finally:
        out = _stop(node)
        probe.close()
    assert "mode=learned" in out, out[-3000:]
    assert "learned selector's first decision" in out, out[-3000:]
    wall = [w for w, _, _ in got]
    rate = (len(wall) - 1) / (wall[-1] - wall[0])
    assert 4.5 < rate < 5.5, (rate, out[-2000:])
    for _, _, msg in got:
        cmd = gait_command_from_msg(msg)  # raises on an invalid command
        assert cmd.active_gait in GAIT_NAMES


def test_auto_mode_without_a_matching_selector_runs_the_fsm_and_says_why(tmp_path):
    d = _selector_dir(tmp_path)
    (d / "trot.pt").write_bytes((d / "trot.pt").read_bytes() + b"retrained")
    p = subprocess.Popen([sys.executable, "-m", "multigait_control.nodes.selector", "--ros-args",
                          "-p", f"policy_dir:={d}"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         text=True, start_new_session=True)
    time.sleep(6.0)
    out = _stop(p)
    assert "mode=fsm" in out and "trot.pt" in out and "running the FSM" in out, out[-3000:]


def test_a_bad_decision_filter_is_a_startup_error(tmp_path):
    d = _selector_dir(tmp_path)
    r = subprocess.run([sys.executable, "-m", "multigait_control.nodes.selector", "--ros-args",
                        "-p", f"policy_dir:={d}", "-p", "decision_filter:=1:2"], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "decision filter '1:2'" in r.stdout + r.stderr
