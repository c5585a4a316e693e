"""The one fall rule (core.falls): training's setting at once, the stack's FallCheck on a stream."""

import math

import numpy as np

from multigait_control.core.falls import (
    FALL_GRAVITY_Z,
    FALL_TILT_DEG,
    STACK_FALL_HEIGHT,
    STACK_FALL_LOW_S,
    TRAINING_FALL_HEIGHT,
    FallCheck,
    fell,
    gravity_z,
    tilt_deg,
)

UP, LOW = STACK_FALL_HEIGHT + 0.1, STACK_FALL_HEIGHT - 0.05


def gz_at(tilt: float) -> float:
    """gravity_z of a trunk rolled by ``tilt`` deg."""
    half = math.radians(tilt) / 2.0
    return gravity_z((math.cos(half), math.sin(half), 0.0, 0.0))


def feed(check, samples):
    """(t, height, tilt deg) samples -> what update returned and dipped after each."""
    return [(check.update(t, h, gz_at(a)), check.dipped) for t, h, a in samples]


def test_gravity_z_and_tilt_agree_with_the_threshold():
    assert gz_at(0.0) == -1.0 and abs(gz_at(90.0)) < 1e-12
    assert abs(gz_at(FALL_TILT_DEG) - FALL_GRAVITY_Z) < 1e-12
    half = math.radians(70.0) / 2.0
    assert abs(tilt_deg(math.cos(half), math.sin(half), 0.0, 0.0) - 70.0) < 1e-9


def test_training_rule_is_instant_on_arrays():
    gz = np.array([-1.0, gz_at(FALL_TILT_DEG + 1.0), -1.0, -1.0, -1.0])
    h = np.array([0.28, 0.28, TRAINING_FALL_HEIGHT - 0.01, 0.28, STACK_FALL_HEIGHT - 0.01])
    div = np.array([False, False, False, True, False])
    np.testing.assert_array_equal(fell(gz, h, div), [False, True, True, True, False])
    knee = np.array([True, False, False, False, False])
    np.testing.assert_array_equal(fell(gz, h, div, knee), [True, True, True, True, False])


def test_the_stack_setting_through_the_same_function():
    assert not fell(-1.0, LOW, min_height=STACK_FALL_HEIGHT, low_s=0.5, low_hold_s=STACK_FALL_LOW_S)
    assert fell(-1.0, LOW, min_height=STACK_FALL_HEIGHT, low_s=1.0, low_hold_s=STACK_FALL_LOW_S)


def test_a_tilt_past_the_limit_is_a_fall_at_once():
    assert feed(FallCheck(), [(0.0, UP, 5.0), (0.02, UP, FALL_TILT_DEG + 1.0)])[-1] == (True, False)


def test_a_trunk_low_for_the_hold_time_is_a_fall_and_not_before():
    out = feed(FallCheck(), [(0.0, LOW, 0.0), (STACK_FALL_LOW_S - 0.02, LOW, 0.0), (STACK_FALL_LOW_S, LOW, 0.0)])
    assert [f for f, _ in out] == [False, False, True]


def test_a_short_stay_low_is_a_dip_reported_once_when_the_trunk_comes_back_up():
    out = feed(FallCheck(), [(0.0, UP, 0.0), (0.1, LOW, 0.0), (0.5, LOW, 0.0), (0.6, UP, 0.0), (0.7, UP, 0.0)])
    assert out == [(False, False), (False, False), (False, False), (False, True), (False, False)]


def test_coming_back_up_after_the_hold_time_is_no_dip():
    out = feed(FallCheck(), [(0.0, LOW, 0.0), (STACK_FALL_LOW_S + 0.1, LOW, 0.0), (STACK_FALL_LOW_S + 0.2, UP, 0.0)])
    assert out[-1] == (False, False) and out[1][0]
