"""Episode terminations on hand-made arrays."""

import numpy as np

from multigait_control.training import terminations as TM


def test_fall_by_tilt_height_or_divergence():
    gz = np.array([-1.0, -0.4, -1.0, -1.0])  # upright, tilted past 60 deg, upright, upright
    h = np.array([0.28, 0.28, 0.10, 0.28])  # ..., trunk on the ground, ...
    div = np.array([False, False, False, True])
    np.testing.assert_array_equal(TM.fell(gz, h, div), [False, True, True, True])
    knee = np.array([True, False, False, False])  # upright, but resting on a knee
    np.testing.assert_array_equal(TM.fell(gz, h, div, knee), [True, True, True, True])
    np.testing.assert_array_equal(TM.fell(gz, h, div, ~knee), [False, True, True, True])
    np.testing.assert_array_equal(TM.fell(gz, h, div, np.zeros(4, bool)), [False, True, True, True])


def test_divergence_on_nan_or_exploding_velocity():
    state = np.zeros((3, 5))
    state[1, 2] = np.nan
    qvel = np.zeros((3, 4))
    qvel[2, 0] = 2e3
    np.testing.assert_array_equal(TM.diverged(state, qvel), [False, True, True])


def test_off_grid_within_the_margin_of_any_edge():
    xy = np.array([[5.0, 5.0], [0.5, 5.0], [9.5, 5.0], [5.0, 0.2], [5.0, 9.9]])
    np.testing.assert_array_equal(TM.off_grid(xy, (0.0, 0.0), (10.0, 10.0)), [False, True, True, True, True])


def test_time_out_at_the_episode_length_or_leaving_the_grid_standing():
    length = np.array([400, 10, 10, 10])
    off = np.array([False, True, True, False])
    fell = np.array([False, False, True, False])
    # leaving the grid while falling is a fall, not a time-out
    np.testing.assert_array_equal(TM.time_out(length, 400, off, fell), [True, True, False, False])
