"""The selector node's guarded switch down on /odom (core.selection.GuardedFsm on a SpeedWindow)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time

import pytest

from multigait_msgs_py import topics
from multigait_msgs_py.codec import gait_command_from_msg
from multigait_msgs_py.rosutil import SpinningNode, to_stamp

#: Multi-process ROS tests: `pytest -m "not ros"` skips them for a fast loop.
pytestmark = pytest.mark.ros


class _Driver:
    """Plays the sim's /clock and /odom and a teleop's /cmd_vel, and takes /gait_command."""

    def __init__(self):
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import Float32MultiArray

        self._spin = SpinningNode("guard_driver")
        n = self._spin.node
        self.pub_clock = n.create_publisher(Clock, topics.CLOCK, topics.clock_qos())
        self.pub_odom = n.create_publisher(Odometry, topics.ODOM, topics.sensor_qos())
        self.pub_cmd = n.create_publisher(Twist, topics.CMD_VEL, topics.command_qos())
        self.got: list[tuple[float, str]] = []  # (wall, "gait freq")
        n.create_subscription(Float32MultiArray, topics.GAIT_COMMAND, self._on_gait, topics.gait_qos(depth=50))
        self._msgs = (Clock, Odometry, Twist)
        self.t = 0.0
        self._spin.start()

    def _on_gait(self, msg) -> None:
        c = gait_command_from_msg(msg)
        self.got.append((time.monotonic(), f"{c.active_gait} {c.frequency:.1f}"))

    def run(self, sim_s: float, cmd: float, measured: float) -> None:
        """``sim_s`` of sim time at 50 Hz: /odom at ``measured`` m/s, /clock, /cmd_vel at ``cmd``."""
        Clock, Odometry, Twist = self._msgs
        for _ in range(int(round(sim_s / 0.02))):
            self.t += 0.02
            od = Odometry()
            od.header.stamp = to_stamp(self.t)
            od.twist.twist.linear.x = measured
            self.pub_odom.publish(od)
            tw = Twist()
            tw.linear.x = cmd
            self.pub_cmd.publish(tw)
            self.pub_clock.publish(Clock(clock=to_stamp(self.t)))
            time.sleep(0.01)

    def close(self) -> None:
        self._spin.close()


def test_a_switch_down_waits_for_the_robot_then_goes_through_the_faster_trot(tmp_path):
    log = open(tmp_path / "selector.log", "w")
    sel = subprocess.Popen([sys.executable, "-m", "multigait_control.nodes.selector", "--ros-args",
                            "-p", "use_sim_time:=true", "-p", "mode:=fsm"],
                           env=dict(os.environ, PYTHONUNBUFFERED="1"), stdout=log, stderr=subprocess.STDOUT)
    d = _Driver()
    try:
        deadline = time.monotonic() + 90
        while not any(g == "gallop 2.4" for _, g in d.got):  # the node up and matched, galloping
            assert time.monotonic() < deadline, "no gallop 2.4 for a 1.5 m/s command"
            d.run(0.4, cmd=1.5, measured=1.5)
        # stepped down to 0.5 m/s while the robot still runs 1.4: the gallop stays ...
        t_down = time.monotonic()
        d.run(1.2, cmd=0.5, measured=1.4)
        time.sleep(1.0)
        held = [g for w, g in d.got if w > t_down + 0.5]  # past those in flight at the step
        assert len(held) >= 2 and set(held) == {"gallop 2.4"}, held
        # ... for at most 2 s of sim time, then the trot takes over at 2.4 Hz ...
        t_wait = time.monotonic()
        deadline = time.monotonic() + 30
        while not any(g == "trot 2.4" for w, g in d.got if w > t_wait):
            assert time.monotonic() < deadline, d.got[-5:]
            d.run(0.4, cmd=0.5, measured=1.4)
        # ... and goes to Table 5's 1.2 Hz once the robot is in the trot's row
        t_slow = time.monotonic()
        deadline = time.monotonic() + 30
        while not any(g == "trot 1.2" for w, g in d.got if w > t_slow):
            assert time.monotonic() < deadline, d.got[-5:]
            d.run(0.4, cmd=0.5, measured=0.6)
    finally:
        d.close()
        sel.terminate()
        sel.wait(timeout=10)
        log.close()
    # each switch is logged with the 0.5 s mean it was made on
    log = (tmp_path / "selector.log").read_text()
    assert "gallop 2.4 Hz -> trot 2.4 Hz (v*=0.50 m/s, measured 1.40 m/s)" in log, log
    m = re.search(r"trot 2\.4 Hz -> trot 1\.2 Hz \(v\*=0\.50 m/s, measured ([0-9.]+) m/s\)", log)
    assert m and 0.6 <= float(m.group(1)) < 0.85, log
    assert log.count("gallop 2.4 Hz -> trot 2.4 Hz") == 1, log
