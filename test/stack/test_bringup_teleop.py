"""bringup --teleop: the terminal keeps the teleop's lines, the nodes' output goes to a log folder."""

import os
import subprocess
import sys

import pytest

from multigait_control.stack.bringup import teleop_log_dir


def test_the_teleop_log_folder_is_in_ros_log_folder():
    assert teleop_log_dir({"ROS_LOG_DIR": "/x/logs"}).startswith("/x/logs/bringup_")
    assert teleop_log_dir({"ROS_HOME": "/h"}).startswith("/h/log/bringup_")
    assert "/.ros/log/bringup_" in teleop_log_dir({})


@pytest.mark.ros
def test_bringup_teleop_without_a_terminal_prints_only_its_own_lines(tmp_path):
    """teleop refuses stdin that is not a TTY at once, so the stack starts and stops: every
    line on the terminal is bringup's or teleop's, and each node has its log file."""
    env = {**os.environ, "ROS_LOG_DIR": str(tmp_path)}
    out = subprocess.run([sys.executable, "-m", "multigait_control.bringup", "--teleop", "--selector", "fixed",
                          "--gait", "trot"], stdin=subprocess.DEVNULL, capture_output=True, text=True, env=env,
                         timeout=120)
    lines = [ln for ln in (out.stdout + out.stderr).splitlines() if ln.strip()]
    assert out.returncode == 2, lines
    assert lines and all(ln.startswith(("bringup:", "teleop:")) for ln in lines), lines
    (folder,) = tmp_path.glob("bringup_*")
    assert {p.name for p in folder.iterdir()} >= {"sim.log", "policy.log", "selector.log"}
    assert f"{folder}/<name>.log" in out.stdout
