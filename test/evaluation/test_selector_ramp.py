"""The trained selector (policies/selector.pt) on the ROS-free core over a ramp: issue 26's
lock-step check that it changes gait on the way up and down and keeps the robots standing."""

from __future__ import annotations

import numpy as np
import pytest

from multigait_control.core.paths import REPO
from multigait_control.core.selection import DEFAULT_DECISION_FILTER
from multigait_control.evaluation.columns import selector_column
from multigait_control.evaluation.controllers import RunSpec

POLICIES = REPO / "policies"
pytestmark = pytest.mark.skipif(not (POLICIES / "selector.pt").exists(), reason="policies/selector.pt not trained yet")


def _ramp(t: np.ndarray, top: float, up_s: float) -> np.ndarray:
    """0 -> top over up_s, then back to 0 over up_s (m/s)."""
    return top * np.clip(np.minimum(t, 2 * up_s - t) / up_s, 0.0, 1.0)


def test_trained_selector_changes_gait_over_a_ramp_without_falling():
    col = selector_column(POLICIES)
    assert col.available, col.reason  # the committed selector matches the committed gait policies
    n, dt, up_s, top = 4, 0.02, 12.0, 2.2
    t = np.arange(0.0, 2 * up_s, dt)
    roll = col.build(RunSpec(commands=np.zeros(n), seed=3, duration=float(t[-1]) + 1.0, nthread=1))
    gaits, fell = [], np.zeros(n, bool)
    for v in _ramp(t, top, up_s):
        out = roll.step(np.full(n, v))
        gaits.append(out["gait"].copy())
        fell |= out["fell"]
    g = np.array(gaits)  # (steps, n) gait index
    switches = np.sum(g[1:] != g[:-1], axis=0)
    assert not fell.any(), f"fell: {np.flatnonzero(fell)}"
    assert np.all(switches >= 2), switches
    assert all(len(set(g[:, i])) >= 2 for i in range(n))
    dwell = round(DEFAULT_DECISION_FILTER.min_dwell_s / dt)
    for i in range(n):  # the stack's decision filter holds every gait between two switches for its dwell
        at = np.flatnonzero(g[1:, i] != g[:-1, i])
        assert np.all(np.diff(at) >= dwell), (i, np.diff(at))
