"""The environment's per-episode draws: commands and gait frequencies (training.sampling)."""

from dataclasses import replace

import numpy as np
import pytest

from multigait_control.training.env import EnvConfig
from multigait_control.training.sampling import draw_commands, draw_frequencies

GALLOP = EnvConfig(freq_range=(2.0, 3.2), vx_range=(0.6, 3.0), zero_command_prob=0.0)


def test_no_low_share_draws_what_the_committed_runs_drew():
    a, b = np.random.default_rng(7), np.random.default_rng(7)
    np.testing.assert_array_equal(draw_frequencies(a, 64, GALLOP), b.uniform(2.0, 3.2, 64))
    assert a.random() == b.random()  # and leaves the generator where it was


def test_a_low_share_puts_that_share_at_the_low_end_and_the_rest_uniform():
    f = draw_frequencies(np.random.default_rng(0), 20000, replace(GALLOP, freq_low_share=0.5))
    low = f == 2.0
    assert 0.48 < low.mean() < 0.52
    rest = f[~low]
    assert rest.min() >= 2.0 and rest.max() <= 3.2 and abs(rest.mean() - 2.6) < 0.02
    assert np.all(draw_frequencies(np.random.default_rng(0), 50, replace(GALLOP, freq_low_share=1.0)) == 2.0)


@pytest.mark.parametrize("share", [-0.1, 1.5])
def test_a_low_share_outside_zero_to_one_is_refused(share):
    with pytest.raises(ValueError, match="freq_low_share"):
        draw_frequencies(np.random.default_rng(0), 4, replace(GALLOP, freq_low_share=share))


def test_commands_stay_under_the_curriculum_top_and_the_standing_share_is_still():
    vx, wz = draw_commands(np.random.default_rng(1), 5000, GALLOP, vx_max=1.2)
    assert vx.min() >= 0.6 and vx.max() <= 1.2 and np.abs(wz).max() <= 0.5
    vx, wz = draw_commands(np.random.default_rng(1), 100, replace(GALLOP, zero_command_prob=1.0), vx_max=1.2)
    assert not vx.any() and not wz.any()
