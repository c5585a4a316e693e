"""evaluation.footfalls on hand-made contact sequences: debouncing, phases, and the gait names."""

import numpy as np

from multigait_control.core.gait_fidelity import debounce
from multigait_control.evaluation import footfalls as F


def pattern(lags, period=40, stance=0.6, steps=400, rates=(1, 1, 1, 1)):
    """Contact (steps, 4): foot i in stance for ``stance`` of its stride, touching down at lag_i strides."""
    t = np.arange(steps)[:, None]
    p = period / np.asarray(rates, float)
    u = np.mod(t / p - np.asarray(lags) * period / p, 1.0)
    return u < stance


def test_phases_and_names_of_the_symmetric_gaits():
    cases = {"trot": (0, 0.5, 0.5, 0), "pace": (0, 0.5, 0, 0.5), "bound": (0, 0, 0.5, 0.5), "pronk": (0, 0, 0, 0)}
    for name, lags in cases.items():
        period, phases, rate = F.relative_phases(pattern(lags))
        assert period == 40 and np.allclose(rate, 1)
        assert np.allclose(np.minimum(np.abs(phases - lags), 1 - np.abs(phases - lags)), 0, atol=0.03), name
        assert F.classify(phases, pattern(lags).mean(0), rate) == name
    walk = pattern((0, 0.75, 0.25, 0.5), stance=0.8)
    _, phases, rate = F.relative_phases(walk)
    assert F.classify(phases, walk.mean(0), rate) == "walk"  # four beats, long stances


def test_a_foot_stepping_twice_per_stride_is_irregular_and_standing_is_stand():
    c = pattern((0, 0.5, 0.5, 0), rates=(1, 2, 1, 1))
    _, phases, rate = F.relative_phases(c)
    assert rate[1] == 2.0 and F.classify(phases, c.mean(0), rate) == "irregular"
    still = np.ones((100, 4), bool)
    _, phases, _ = F.relative_phases(still)
    assert F.classify(phases, still.mean(0)) == "stand"


def test_debounce_at_the_footfall_run_length_removes_short_runs_only():
    x = np.array([1, 1, 1, 0, 1, 1, 1, 0, 0, 0, 0, 1, 0, 0, 0], bool)[:, None].repeat(4, 1)
    got = debounce(x, F.MIN_RUN_STEPS)[:, 0].astype(int).tolist()
    assert got == [1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0]
