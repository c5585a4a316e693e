"""The one fall rule (stack.soak.FallCheck) that the soak and the ROS-free evaluations share."""

from multigait_control.stack.soak import FALL_HEIGHT, FALL_LOW_S, FALL_TILT_DEG, FallCheck

UP, LOW = FALL_HEIGHT + 0.1, FALL_HEIGHT - 0.05


def feed(check, samples):
    """(t, height, tilt) samples -> what update returned and dipped after each."""
    return [(check.update(t, h, a), check.dipped) for t, h, a in samples]


def test_a_tilt_past_the_limit_is_a_fall_at_once():
    assert feed(FallCheck(), [(0.0, UP, 5.0), (0.02, UP, FALL_TILT_DEG + 1.0)])[-1] == (True, False)


def test_a_trunk_low_for_the_hold_time_is_a_fall_and_not_before():
    out = feed(FallCheck(), [(0.0, LOW, 0.0), (FALL_LOW_S - 0.02, LOW, 0.0), (FALL_LOW_S, LOW, 0.0)])
    assert [f for f, _ in out] == [False, False, True]


def test_a_short_stay_low_is_a_dip_reported_once_when_the_trunk_comes_back_up():
    out = feed(FallCheck(), [(0.0, UP, 0.0), (0.1, LOW, 0.0), (0.5, LOW, 0.0), (0.6, UP, 0.0), (0.7, UP, 0.0)])
    assert out == [(False, False), (False, False), (False, False), (False, True), (False, False)]


def test_coming_back_up_after_the_hold_time_is_no_dip():
    out = feed(FallCheck(), [(0.0, LOW, 0.0), (FALL_LOW_S + 0.1, LOW, 0.0), (FALL_LOW_S + 0.2, UP, 0.0)])
    assert out[-1] == (False, False) and out[1][0]
