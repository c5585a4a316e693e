"""The probe's rate readings (ros_probe): right through a stall of the probe's own process."""

from __future__ import annotations

import numpy as np
import pytest

from ros_probe import median_rate, received_between, sim_window, stamped_rate


def received(period: float, t_end: float, stall_at: float, stall: float, drain: float, seed: int, skip=None):
    """(wall receipt, stamp, None) of a stream sent every ``period`` s from t = 0 (sim time =
    wall time), as a probe gets it that stops for ``stall`` s at ``stall_at`` and then drains
    its backlog over ``drain`` s, up to its reading at wall ``t_end``; ``skip``: a send left out."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(int(t_end / period) + 1):
        if k == skip:
            continue
        sent = k * period
        if stall_at <= sent < stall_at + stall + drain:
            # the backlog of [stall_at, stall_at + stall + drain) arrives in [stall_at + stall, ...)
            wall = stall_at + stall + (sent - stall_at) * drain / (stall + drain)
        else:
            wall = sent + 0.002 + rng.uniform(0.0, 0.004)
        if wall <= t_end:
            out.append((wall, sent, None))
    return sorted(out)


# Measured beside a training: the probe stopped 0.74 s, then took ~0.6 s to catch up; the
# test read its streams before the catch-up ended.
STALL = dict(t_end=4.3, stall_at=3.5, stall=0.6, drain=0.6)


def test_a_stall_at_the_window_end_leaves_the_rates_right():
    js = received(0.005, seed=1, **STALL)
    gc = received(0.2, seed=2, **STALL)
    a, b = sim_window(js)
    rtf = (b[1] - a[1]) / (b[0] - a[0])
    assert rtf == pytest.approx(1.0, abs=0.01)
    assert stamped_rate(js, a, b) == pytest.approx(200.0, rel=0.01)
    assert median_rate(gc) == pytest.approx(5.0, rel=0.02)
    assert abs(received_between(gc, a, b) - 5.0 * (b[1] - a[1])) <= 1.0
    # the first-to-last receipt rate (what test_e2e read before) is off by the backlog's delay
    t = [e[0] for e in gc]
    assert (len(t) - 1) / (t[-1] - t[0]) < 0.95 * 5.0


def test_a_missing_tick_is_still_caught():
    js = received(0.005, seed=1, **STALL)
    gc = received(0.2, seed=2, skip=8, **STALL)
    a, b = sim_window(js)
    assert median_rate(gc) == pytest.approx(5.0, rel=0.02)  # the median alone misses it
    assert abs(received_between(gc, a, b) - 5.0 * (b[1] - a[1])) > 1.0
