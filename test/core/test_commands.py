"""core.commands: the /cmd_vel filter, the forward-speed slew and the stamped commands."""

import numpy as np
import pytest

from multigait_control.core.commands import CommandFilter, CommandLimits, CommandSlew, StampedCommands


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
    slew = CommandSlew(accel=1.0)
    cmd = np.array([0.6, 0.0, 0.0])
    assert slew.apply(cmd, 5.0, start=0.58)[0] == pytest.approx(0.58)  # not from standing
    assert slew.apply(cmd, 5.02, start=0.0)[0] == pytest.approx(0.6)   # start counts only at the first
    fresh = CommandSlew(accel=1.0)
    assert fresh.apply(cmd, 0.0, start=None)[0] == 0.0                  # unknown speed: standing
    assert CommandSlew(accel=1.0).apply(cmd, 0.0, start=float("nan"))[0] == 0.0


def test_command_slew_passes_a_stream_that_respects_the_limit():
    """A re-drive of recorded applied commands comes out as recorded."""
    first = CommandSlew(1.0)
    applied = [first.apply(np.array([v, 0.0, 0.0]), 0.02 * k)
               for k, v in enumerate([0.0] * 5 + [1.5] * 100 + [0.2] * 100)]
    again = CommandSlew(1.0)
    for k, a in enumerate(applied):
        np.testing.assert_array_equal(again.apply(a, 0.02 * k), a)


def test_slew_law_on_arrays_by_hand():
    from multigait_control.core.commands import slew

    prev = np.array([0.0, 1.0, 2.0])
    target = np.array([1.0, 1.01, 0.0])
    assert np.allclose(slew(prev, target, 1.0, 0.02), [0.02, 1.01, 1.98])
    assert np.allclose(slew(prev, target, 0.0, 0.02), target)  # 0: raw steps
    assert slew(0.5, 0.4, 1.0, -1.0) == 0.5  # time going back moves nothing
