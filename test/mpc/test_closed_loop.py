"""The convex MPC in closed loop on the 1 kHz simulator core."""

import numpy as np

from multigait_control.mpc.rollout import run_mpc, summarize


def test_trots_forward_at_half_a_metre_per_second_without_falling():
    tr = run_mpc(0.5, 3.0, seed=0)
    assert not tr["fell"]
    assert tr["t"][-1] >= 2.99
    s = summarize(tr, skip=2.0)
    assert 0.35 < s["mean_speed"] < 0.6
    assert np.all(tr["height"][1000:] > 0.22)
    assert s["cot"] > s["cot_net"] > 0  # the summed absolute powers bound eq. 24's net power
    st = tr["stats"]
    assert st.failures == 0
    # 50 Hz plus a solve at each touch-down / lift-off (about 2 per 0.3 s stride).
    assert 150 <= st.solves <= 150 + 2 * 3.0 / 0.3 + 5
    assert np.abs(tr["tau"]).max() <= 33.5 + 1e-9
    # the feet follow the schedule
    assert (tr["contact"] == tr["stance"])[1000:].mean() > 0.85
