import numpy as np
import pytest

from multigait_control.core.selection import (
    CommandFilter,
    CommandLimits,
    GuardedFsm,
    SpeedWindow,
    fixed_select,
    fsm_select,
)


@pytest.mark.parametrize(
    "speed, gait, freq",
    [
        (0.0, "walk", 0.8), (0.37, "walk", 0.8), (0.38, "trot", 1.2), (0.849, "trot", 1.2),
        (0.85, "gallop", 2.4), (1.99, "gallop", 2.4), (2.0, "gallop", 3.2), (2.99, "gallop", 3.2),
        (5.0, "gallop", 3.2), (-0.5, "trot", 1.2),
    ],
)
def test_fsm_is_table5(speed, gait, freq):
    cmd = fsm_select(speed)
    assert cmd.active_gait == gait
    assert cmd.frequency == pytest.approx(freq)
    np.testing.assert_array_equal(cmd.weights, np.eye(3)[["walk", "trot", "gallop"].index(gait)])


def test_fixed_mode_uses_table4_and_given_frequency():
    cmd = fixed_select("gallop", 2.0)
    np.testing.assert_allclose(cmd.theta[0:4], [0, 1.6 * np.pi, 0.8 * np.pi, 0.4 * np.pi])
    np.testing.assert_allclose(cmd.theta[8:12], 0.5)
    assert fixed_select("walk", 0.0).frequency == pytest.approx(0.8)
    with pytest.raises(ValueError, match="unknown gait"):
        fixed_select("canter", 1.0)


def test_filter_rejects_nan_and_keeps_last():
    f = CommandFilter()
    assert f.update(0.5, 0.0, 0.1, now=0.0) == (True, "")
    ok, why = f.update(float("nan"), 0.0, 0.0, now=0.1)
    assert not ok and "non-finite" in why
    np.testing.assert_allclose(f.current(0.2), [0.5, 0.0, 0.1])
    ok, _ = f.update(float("inf"), 0.0, 0.0, now=0.3)
    assert not ok


def test_filter_clamps_with_message():
    f = CommandFilter(CommandLimits(vx=(0.0, 3.0), vy=(0.0, 0.0), wz=(-0.5, 0.5)))
    ok, why = f.update(4.0, 0.2, -1.0, now=0.0)
    assert ok and "clamped" in why
    np.testing.assert_allclose(f.current(0.0), [3.0, 0.0, -0.5])


def test_stale_command_decays_to_standing():
    f = CommandFilter(CommandLimits(timeout=1.0, decay=1.0))
    f.update(1.5, 0.0, 0.0, now=0.0)
    assert not f.stale(0.5)
    np.testing.assert_allclose(f.current(0.5)[0], 1.5)
    assert f.stale(1.5)
    v1 = f.current(1.5)[0]
    v2 = f.current(2.0)[0]
    assert v1 == pytest.approx(0.5)  # 1 s of decay at 1 m/s^2 since the last look at t=0.5
    assert v2 == pytest.approx(0.0)
    assert f.current(10.0)[0] == 0.0


def test_no_command_means_standing():
    assert np.all(CommandFilter().current(0.0) == 0.0)


def test_stamped_commands_apply_by_stamp_and_validate():
    from multigait_control.core.selection import StampedCommands

    s = StampedCommands()
    assert not s.active and s.at(0.0) is None and not s.covers(0.0)
    assert s.add(0.02, 0.5, 0.0, 0.1)[0]
    assert s.add(0.0, 0.3, 0.0, 0.0)[0]  # out of order: sorted in
    np.testing.assert_array_equal(s.at(0.0), [0.3, 0.0, 0.0])
    np.testing.assert_array_equal(s.at(0.019), [0.3, 0.0, 0.0])
    np.testing.assert_array_equal(s.at(0.02), [0.5, 0.0, 0.1])
    np.testing.assert_array_equal(s.at(5.0), [0.5, 0.0, 0.1])
    assert s.covers(0.02) and not s.covers(0.04)
    ok, why = s.add(0.04, float("nan"), 0.0, 0.0)
    assert not ok and "non-finite" in why and "/cmd_vel_stamped" in why
    assert not s.add(float("nan"), 0.1, 0.0, 0.0)[0]
    ok, why = s.add(0.06, 9.0, 0.0, 0.0)  # clamped to Table 5's range
    assert ok and "clamped" in why and s.at(0.06)[0] < 9.0
    assert s.at(-0.5) is None


def test_command_slew_limits_the_forward_speed_step_on_the_tick_clock():
    from multigait_control.core.selection import CommandSlew

    slew = CommandSlew(accel=1.0)
    step = np.array([2.0, 0.0, 0.3])
    outs = [slew.apply(step, 0.02 * k) for k in range(120)]
    vx = np.array([o[0] for o in outs])
    assert vx[0] == 0.0  # from standing
    np.testing.assert_allclose(np.diff(vx[:100]), 0.02)  # 1 m/s^2 at 50 Hz
    assert vx[100] == pytest.approx(2.0) and vx[-1] == 2.0
    assert all(o[2] == 0.3 for o in outs)  # the yaw rate passes unchanged
    down = slew.apply(np.zeros(3), 0.02 * 119 + 0.5)  # a tick 0.5 s after the last: 0.5 m/s less
    assert down[0] == pytest.approx(1.5)
    slew.reset()
    assert slew.apply(step, 10.0)[0] == 0.0
    assert CommandSlew(accel=0.0).apply(step, 0.0)[0] == 2.0  # 0: steps pass
    with pytest.raises(ValueError):
        CommandSlew(accel=float("nan"))


def test_command_slew_started_under_a_moving_robot_slews_from_its_speed():
    from multigait_control.core.selection import CommandSlew

    slew = CommandSlew(accel=1.0)
    cmd = np.array([0.6, 0.0, 0.0])
    assert slew.apply(cmd, 5.0, start=0.58)[0] == pytest.approx(0.58)  # not from standing
    assert slew.apply(cmd, 5.02, start=0.0)[0] == pytest.approx(0.6)   # start counts only at the first
    fresh = CommandSlew(accel=1.0)
    assert fresh.apply(cmd, 0.0, start=None)[0] == 0.0                  # unknown speed: standing
    assert CommandSlew(accel=1.0).apply(cmd, 0.0, start=float("nan"))[0] == 0.0


def test_command_slew_passes_a_stream_that_respects_the_limit():
    """A re-drive of recorded applied commands comes out as recorded."""
    from multigait_control.core.selection import CommandSlew

    first = CommandSlew(1.0)
    applied = [first.apply(np.array([v, 0.0, 0.0]), 0.02 * k)
               for k, v in enumerate([0.0] * 5 + [1.5] * 100 + [0.2] * 100)]
    again = CommandSlew(1.0)
    for k, a in enumerate(applied):
        np.testing.assert_array_equal(again.apply(a, 0.02 * k), a)


def _gf(cmd):
    return cmd.active_gait, cmd.frequency


def _fsm_at(gait, freq, guard=True):
    from multigait_msgs_py.codec import GaitCommand

    fsm = GuardedFsm(guard)
    fsm.current = GaitCommand.for_gait(gait, freq)
    return fsm


def test_guarded_fsm_waits_for_the_robot_to_slow_then_hands_it_down():
    # stepped down to 0.7 m/s while the robot still runs 1.4: the gallop stays ...
    fsm = _fsm_at("gallop", 2.4)
    assert _gf(fsm.select(0.0, 0.7, measured=1.4)) == ("gallop", 2.4)
    assert fsm.waiting_since == 0.0
    assert _gf(fsm.select(0.2, 0.7, measured=1.0)) == ("gallop", 2.4)
    # ... until it is in the trot's row
    assert _gf(fsm.select(0.4, 0.7, measured=0.8)) == ("trot", 1.2)
    assert fsm.waiting_since is None
    # a gallop at 3.2 Hz slowing under 2.0 m/s goes to its 2.4 Hz row while it waits
    fsm = _fsm_at("gallop", 3.2)
    assert _gf(fsm.select(0.0, 0.2, measured=2.3)) == ("gallop", 3.2)
    assert _gf(fsm.select(0.2, 0.2, measured=1.5)) == ("gallop", 2.4)
    assert _gf(fsm.select(0.4, 0.2, measured=0.6)) == ("trot", 1.2)
    # trot -> walk the same way: the trot stays while the robot runs 0.38 m/s or more
    assert _gf(fsm.select(0.6, 0.2, measured=0.5)) == ("trot", 1.2)
    assert _gf(fsm.select(0.8, 0.2, measured=0.3)) == ("walk", 0.8)
    assert _gf(fsm.select(1.0, 0.2, measured=0.6)) == ("walk", 0.8)  # never back up on the measurement


def test_guarded_fsm_hands_a_settled_fast_robot_to_the_faster_frequency_after_the_wait():
    # a gallop that settles above the trot's row (1.05 m/s at a 0.7 m/s command)
    fsm = _fsm_at("gallop", 2.4)
    for k in range(10):
        assert _gf(fsm.select(0.2 * k, 0.7, measured=1.05)) == ("gallop", 2.4)
    assert _gf(fsm.select(2.0, 0.7, measured=1.05)) == ("trot", 2.4)  # GUARD_MAX_HOLD_S
    assert _gf(fsm.select(2.2, 0.7, measured=0.95)) == ("trot", 2.4)  # above the row: stays fast
    assert _gf(fsm.select(2.4, 0.7, measured=0.8)) == ("trot", 1.2)
    # to the walk after the wait: walk 1.6 Hz, then 0.8 Hz in its row
    fsm = _fsm_at("trot", 1.2)
    for k in range(10):
        assert _gf(fsm.select(0.2 * k, 0.2, measured=0.45)) == ("trot", 1.2)
    assert _gf(fsm.select(2.0, 0.2, measured=0.45)) == ("walk", 1.6)
    assert _gf(fsm.select(2.2, 0.2, measured=0.3)) == ("walk", 0.8)


def test_guarded_fsm_is_table5_where_the_guard_has_nothing_to_do():
    # up: Table 5, whatever the measurement (a trot overshooting its command stays a trot)
    fsm = _fsm_at("trot", 1.2)
    assert _gf(fsm.select(0.0, 0.6, measured=1.1)) == ("trot", 1.2)
    assert _gf(fsm.select(0.2, 1.5, measured=0.6)) == ("gallop", 2.4)
    # between the rows of one gait: Table 5 (gallop 3.2 -> 2.4 Hz at once)
    assert _gf(_fsm_at("gallop", 3.2).select(0.0, 1.5, measured=2.6)) == ("gallop", 2.4)
    # no measurement, no current gait, a gait outside Table 5, or the guard off: Table 5
    assert _gf(_fsm_at("gallop", 2.4).select(0.0, 0.7, measured=None)) == ("trot", 1.2)
    assert _gf(GuardedFsm().select(0.0, 0.7, measured=1.4)) == ("trot", 1.2)
    assert _gf(_fsm_at("trot", 1.8).select(0.0, 0.2, measured=1.4)) == ("walk", 0.8)
    assert _gf(_fsm_at("gallop", 2.4, guard=False).select(0.0, 0.7, measured=1.4)) == ("trot", 1.2)
    # backwards: |v| as in Table 5
    assert _gf(_fsm_at("gallop", 2.4).select(0.0, -0.7, measured=-1.4)) == ("gallop", 2.4)
    # time going back (a restarted sim) starts over
    fsm = _fsm_at("gallop", 2.4)
    assert _gf(fsm.select(5.0, 0.7, measured=1.4)) == ("gallop", 2.4)
    assert _gf(fsm.select(0.0, 0.7, measured=1.4)) == ("trot", 1.2)


def test_speed_window_covers_a_stamp_once_its_samples_reach_a_window_back():
    w = SpeedWindow(0.5)
    assert not w.covers(1.0)
    for t in (0.7, 0.8, 0.9, 1.0):
        w.add(t, 0.3)
    assert not w.covers(1.0)  # the few samples of a listener that just started
    w = SpeedWindow(0.5)
    for t in (0.5, 0.7, 1.0):
        w.add(t, 0.3)
    assert w.covers(1.0) and not w.covers(0.9)


def test_speed_window_means_the_last_half_second_up_to_a_stamp():
    w = SpeedWindow(0.5)
    assert w.mean(1.0) is None and w.latest is None
    for k in range(51):  # 0 .. 1.0 s at 50 Hz, speed = stamp
        w.add(k * 0.02, k * 0.02)
    assert w.latest == pytest.approx(1.0)
    # (0.48, 0.98]: 0.5 .. 0.98
    assert w.mean(0.98) == pytest.approx(np.mean(np.arange(25, 50) * 0.02))
    assert w.mean(5.0) is None  # nothing within the window: stale
    w.add(0.3, float("nan"))  # ignored, not taken for a restart
    assert w.latest == pytest.approx(1.0)
    w.add(0.0, 0.7)  # time went back over 0.5 s: a restarted sim
    assert w.mean(0.0) == pytest.approx(0.7)
