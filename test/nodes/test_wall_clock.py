"""Without the simulator: the selector and the policy node on the wall clock (use_sim_time false)."""

import subprocess
import sys
import time

import numpy as np
import pytest

from multigait_msgs_py import topics

#: Multi-process ROS tests: `pytest -m "not ros"` skips them for a fast loop.
pytestmark = pytest.mark.ros


def _start(args):
    return subprocess.Popen([sys.executable, "-m", *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True)


def _stop(p):
    p.terminate()
    try:
        return p.communicate(timeout=10)[0]
    except subprocess.TimeoutExpired:
        p.kill()
        return p.communicate()[0]


def test_selector_alone_publishes_gait_commands_at_5_hz_of_wall_time():
    from ros_probe import Probe

    probe = Probe("selector_alone_probe")
    node = _start(["multigait_control.nodes.selector", "--ros-args", "-p", "mode:=fsm"])
    try:
        probe.wait_for(lambda: len(probe.get(topics.GAIT_COMMAND)) >= 3, 60, "/gait_command from the selector")
        probe.clear()
        time.sleep(4.0)
        wall = [w for w, _, _ in probe.get(topics.GAIT_COMMAND)]
    finally:
        out = _stop(node)
        probe.close()
    rate = (len(wall) - 1) / (wall[-1] - wall[0])
    assert 4.5 < rate < 5.5, (rate, out[-2000:])
    assert "wall clock" in out


def test_policy_node_runs_on_wall_stamped_states(tmp_path):
    """A driver's 200 Hz wall-stamped /joint_states and /imu (no /clock): /joint_command at 50 Hz."""
    from rclpy.clock import Clock
    from sensor_msgs.msg import Imu, JointState

    from multigait_control.testing.untrained import write_policy_dir
    from ros_probe import Probe, standing_state

    write_policy_dir(tmp_path)
    probe = Probe("wall_policy_probe")
    pub_js = probe.node.create_publisher(JointState, topics.JOINT_STATES, topics.sensor_qos())
    pub_imu = probe.node.create_publisher(Imu, topics.IMU, topics.sensor_qos())
    node = _start(["multigait_control.nodes.policy", "--ros-args", "-p", f"policy_dir:={tmp_path}"])
    gait = _start(["multigait_control.nodes.selector", "--ros-args", "-p", "mode:=fixed", "-p", "gait:=trot"])
    clock = Clock()
    try:
        deadline = time.monotonic() + 60
        t_count = None
        while time.monotonic() < deadline:
            imu, _ = standing_state(clock.now().to_msg())
            _, js = standing_state(clock.now().to_msg())  # a little later than the IMU: not the same stamp
            pub_imu.publish(imu)
            pub_js.publish(js)
            time.sleep(0.005)
            if t_count is None and len(probe.get(topics.JOINT_COMMAND)) >= 5:
                probe.clear()
                t_count = time.monotonic()
            if t_count is not None and time.monotonic() > t_count + 3.0:
                break
        cmds = probe.get(topics.JOINT_COMMAND)
    finally:
        out = _stop(node) + _stop(gait)
        probe.close()
    assert t_count is not None, out[-2000:]
    wall = np.array([w for w, _, _ in cmds])
    rate = (len(wall) - 1) / (wall[-1] - wall[0])
    # the publisher loop here runs at best at 200 Hz; each 20 ms slot of stamps gives one tick
    assert 40.0 < rate < 60.0, (rate, out[-2000:])
