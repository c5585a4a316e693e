"""The demo's report on hand-made traces: switches and their joint-velocity ratio, CoT per stride, both readings."""

from __future__ import annotations

import numpy as np

from multigait_control.core.profiles import VelocityProfile
from multigait_control.stack import demo_report
from multigait_control.stack.demo import Trace
from multigait_msgs_py import robot
from multigait_msgs_py.robot import GRAVITY


def _trace(duration=6.0, dt=0.01, switch_t=2.0, qd_after=4.0, qd_later=2.0):
    tr = Trace()
    t = np.arange(0.0, duration, dt)
    tr.odom_t, tr.odom_v, tr.odom_z = list(t), [1.0] * len(t), [0.3] * len(t)
    qd = np.full((len(t), 12), 1.0)
    qd[(t >= switch_t) & (t < switch_t + 1.0)] = qd_after
    qd[t >= switch_t + 1.0] = qd_later
    # joints 0 and 1 work against each other: +q_dot tau on one, -q_dot tau on the other
    tau = np.zeros((len(t), 12))
    tau[:, 0], tau[:, 1] = 10.0, -10.0 * 0.5
    tr.js_t, tr.js_qd, tr.js_tau = list(t), qd.tolist(), tau.tolist()
    tr.gait_t, tr.gait = [0.0, switch_t], [("trot", 2.0), ("gallop", 2.0)]
    return tr


def test_switch_ratio_is_max_of_the_first_second_over_the_next():
    (sw,) = demo_report.switches(_trace())
    assert sw["from"] == ["trot", 2.0] and sw["to"] == ["gallop", 2.0] and sw["t"] == 2.0
    assert abs(sw["joint_velocity_ratio"] - 2.0) < 1e-9
    (late,) = demo_report.switches(_trace(duration=3.5))
    assert late["joint_velocity_ratio"] is None  # the run ends before the second window


def test_summary_gives_both_cot_readings():
    tr = _trace(qd_after=1.0, qd_later=1.0)  # q_dot 1 everywhere: powers 10 W and -5 W
    profile = VelocityProfile.from_dict({"rate": 20, "segments": [{"hold": {"speed": 1.0, "duration": 6.0}}]})
    s = demo_report.summarise(tr, profile, 0.0)
    mgv = robot.NOMINAL_MASS * GRAVITY * 1.0
    assert abs(s["overall"]["cot"] - 15.0 / mgv) < 1e-9  # the text's: |10| + |-5|
    assert abs(s["overall"]["cot_net"] - 5.0 / mgv) < 1e-9  # eq. 24 as printed: |10 - 5|
    assert s["overall"]["tracking_rmse"] < 1e-9
    assert abs(s["gaits"]["trot"]["share"] - 2.0 / 6.0) < 0.01


def test_cot_per_stride_uses_the_gait_period():
    starts, ends, cot = demo_report.stride_cot(_trace(qd_after=1.0, qd_later=1.0))
    assert np.allclose(np.diff(starts)[:3], 0.5)  # 2 Hz: strides of 0.5 s
    assert np.allclose(cot, cot[0])


def test_standstill_counts_only_settled_zero_commands():
    t = np.arange(0.0, 10.0, 0.01)
    cmd = np.where(t < 4.0, 0.5, 0.0)
    v = np.where(t < 4.0, 0.5, np.where(t < 5.5, 0.2, 0.01))
    st = demo_report.standstill(t, v, cmd)
    assert abs(st["mean_abs_speed"] - 0.01) < 0.001  # the 1.5 s after the stop are left out
    assert abs(st["duration_s"] - 4.5) < 0.02
    assert demo_report.standstill(t, v, np.full_like(t, 0.5))["mean_abs_speed"] is None


def test_gait_commands_take_the_sim_time_of_the_odom_sent_before_them():
    """Read under load, a 5 Hz /gait_command drains ahead of the 50 Hz /odom: its reading-time
    stamp (4.4 s) is replaced by the sim time of the last /odom its publisher had sent before it."""
    tr = Trace()
    tr.odom_t = [5.30, 5.32, 5.34, 5.36, 5.38, 5.40, 5.42]
    tr.odom_src = [1000 + 10 * i for i in range(7)]  # ns, one publisher: increasing
    tr.gait, tr.gait_t = [("trot", 2.4), ("walk", 0.8)], [4.40, 4.40]
    tr.gait_src = [999, 1055]  # before the first /odom; after the one of 5.40 s
    tr.resolve_gait_times()
    assert tr.gait_t == [0.0, 5.40]
    assert tr.until(4.5).gait == [("trot", 2.4)]
    tr.gait_src = [0, 0]  # an rmw without source timestamps keeps what it had
    tr.gait_t = [4.40, 4.40]
    tr.resolve_gait_times()
    assert tr.gait_t == [4.40, 4.40]


def test_gait_commands_land_on_the_selectors_tick_grid():
    """The lock-step sim may have sent the /odom of a control period after the tick (it runs a
    gait delay ahead) or not yet the one of the tick itself: either way the tick's time."""
    tr = Trace()
    tr.odom_t = [5.38, 5.40, 5.42, 5.58, 5.60, 5.62]
    tr.odom_src = [1000 + 10 * i for i in range(6)]
    tr.gait, tr.gait_t = [("trot", 2.4), ("walk", 0.8)], [0.0, 0.0]
    tr.gait_src = [1025, 1035]  # after the /odom of 5.42 s; after 5.58 s, before 5.60 s
    tr.resolve_gait_times(period=0.2)
    assert tr.gait_t == [5.4, 5.6]


def test_printout_lists_gait_switches_and_counts_frequency_changes(capsys):
    tr = _trace()
    tr.gait_t, tr.gait = [0.0, 1.0, 2.0, 3.0], [("trot", 2.0), ("trot", 2.1), ("gallop", 2.0), ("gallop", 2.4)]
    profile = VelocityProfile.from_dict({"rate": 20, "segments": [{"hold": {"speed": 1.0, "duration": 6.0}}]})
    demo_report.print_summary(demo_report.summarise(tr, profile, 0.0), "learned")
    out = capsys.readouterr().out
    assert "trot 2.1 Hz -> gallop 2.0 Hz" in out
    assert "trot 2.0 Hz -> trot 2.1 Hz" not in out
    assert "and 2 frequency changes within a gait (mean |delta f| 0.250 Hz, largest 0.400 Hz" in out
