"""experiments.critic_inputs: its returns on hand-made records, and a fit that finds a hidden input."""

import numpy as np
import pytest

from experiments import critic_inputs as C


def test_returns_are_discounted_sums_that_stop_at_a_fall_and_leave_out_windows_cut_by_a_time_out():
    r = np.ones((6, 3))
    done = np.zeros((6, 3), bool)
    time_out = np.zeros((6, 3), bool)
    done[1, 1] = True  # env 1 falls at step 1
    done[2, 2] = time_out[2, 2] = True  # env 2's episode times out at step 2
    G, valid = C.horizon_returns(r, done, time_out, gamma=0.5, horizon=3)
    assert G.shape == (6, 3) and not valid[4:].any()  # windows past the record
    np.testing.assert_allclose(G[:4, 0], 1.75)
    assert G[0, 1] == pytest.approx(1.5) and G[1, 1] == pytest.approx(1.0)  # nothing after the fall
    assert valid[0, 1] and valid[1, 1]
    assert valid[0, 2] and G[0, 2] == pytest.approx(1.75)  # the time-out is the window's last step
    assert not valid[1, 2] and not valid[2, 2]  # cut by the time-out before their last step
    assert valid[3, 2] and G[3, 2] == pytest.approx(1.75)  # the next episode


def test_the_fit_scores_an_input_the_return_depends_on():
    rng = np.random.default_rng(0)
    T, N = 40, 64
    seen = rng.normal(size=(T, N, 2))
    hidden = rng.normal(size=(T, N, 1))
    G = seen[..., 0] + 2.0 * hidden[..., 0]
    valid = np.ones((T, N), bool)
    without = C.fit_r2(seen, G, valid, iterations=300, hidden=32)
    with_it = C.fit_r2(np.concatenate([seen, hidden], -1), G, valid, iterations=300, hidden=32)
    assert without["r2"] < 0.4 and with_it["r2"] > 0.9
    assert with_it["n_train"] == T * 48 and with_it["n_test"] == T * 16
    with pytest.raises(ValueError, match="no valid sample"):
        C.fit_r2(seen, G, np.zeros((T, N), bool), hidden=32)


@pytest.mark.parametrize("args", [["--horizon", "0"], ["--steps", "100", "--horizon", "100"]])
def test_bad_arguments_are_refused_before_the_run_loads(args):
    with pytest.raises(SystemExit) as e:
        C.main(["walk", "--run-dir", "/nonexistent", *args])
    assert e.value.code == 2
