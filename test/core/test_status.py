"""The teleop's status line (core.status) on hand-made inputs."""

import numpy as np

from multigait_control.core import metrics
from multigait_control.core.status import RobotStatus
from multigait_msgs_py.robot import NOMINAL_MASS


def test_status_shows_gait_speed_and_cot_over_the_window():
    s = RobotStatus(window=1.0)
    assert "WAITING" in s.line(0.0) and "no gait yet" in s.line(0.0)
    s.on_gait("trot", 2.4)
    for k in range(100):  # 2 s at 50 Hz: 0.5 m/s, then 1.0 m/s
        t = 0.02 * k
        s.on_odom(t, 0.5 if t < 1.0 else 1.0, wall=10.0 + t)
        s.on_joint_states(t, np.ones(12), np.full(12, 2.0))  # 24 W
    line = s.line(12.0)
    assert line.startswith("trot 2.4 Hz")
    assert "v +1.00 m/s" in line  # only the last second counts
    cot = metrics.mean_cot(np.array([24.0]), NOMINAL_MASS, np.array([1.0]))
    assert f"CoT {cot:.2f}" in line and "STALE" not in line


def test_status_warns_on_stale_streams_and_stances():
    s = RobotStatus(stale_after=1.0)
    s.on_odom(0.0, 0.0, wall=5.0)
    assert "STALE: no /odom for 2.0 s" in s.line(7.0)
    s.on_diagnostic("multigait_sim", "no /joint_command for 0.06 s: safe stance", {"safe_stance": "True"})
    assert "SAFE STANCE" in s.line(5.5)
    s.on_diagnostic("multigait_sim", "commands resumed", {"safe_stance": "False"})
    assert "SAFE STANCE" not in s.line(5.5)
    s.on_diagnostic("multigait_policy", "no /joint_states", {"safe": "True"})
    assert "STANCE (policy" in s.line(5.5)
