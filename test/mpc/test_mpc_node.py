"""The mpc node driving the sim node with pure torques on /joint_command."""

import subprocess
import sys
import time

import numpy as np
import pytest

from multigait_msgs_py import topics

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


def test_mpc_node_trots_the_sim_forward_on_cmd_vel():
    from ros_probe import Probe

    probe = Probe("mpc_node_probe")
    sim = _start(["multigait_sim.sim", "--ros-args", "-p", "mode:=realtime", "-p", "imu_rate:=200.0"])
    mpc = _start(["multigait_control.mpc_node", "--ros-args", "-p", "use_sim_time:=true"])
    try:
        probe.wait_for(lambda: len(probe.get(topics.JOINT_COMMAND)) >= 10, 60, "/joint_command from the mpc node")
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            probe.send_cmd_vel(0.4)
            odom = probe.get(topics.ODOM)
            if odom and odom[-1][1] >= 5.0:
                break
            time.sleep(0.1)
        odom = probe.get(topics.ODOM)
        cmds = probe.get(topics.JOINT_COMMAND)
    finally:
        out = _stop(mpc) + _stop(sim)
        probe.close()
    assert odom and odom[-1][1] >= 5.0, out[-3000:]
    last = odom[-1][2].pose.pose.position
    assert last.x > 0.6 and last.z > 0.2, (last, out[-3000:])
    cmd = cmds[-1][2]
    assert len(cmd.position) == 0 and len(cmd.effort) == 12
    assert {(len(c[2].position), len(c[2].effort)) for c in cmds} == {(0, 12)}
    effort = np.array([c[2].effort for c in cmds])
    assert np.all(np.abs(effort) <= 33.5 + 1e-9)
    z = np.array([o[2].pose.pose.position.z for o in odom if o[1] > 1.0])
    assert z.min() > 0.2, [(round(o[1], 2), round(o[2].pose.pose.position.z, 3)) for o in odom[::5]]
    assert np.mean(np.abs(effort) >= 33.5 - 1e-6) < 0.02, np.mean(np.abs(effort) >= 33.5 - 1e-6)
    rate = (len(cmds) - 1) / (cmds[-1][1] - cmds[0][1])
    assert 150 < rate < 250, rate  # one command per /joint_states, 200 Hz by default
