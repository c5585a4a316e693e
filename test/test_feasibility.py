"""The batched feasibility evaluation, on an untrained policy for a few seconds."""

import numpy as np

from multigait_control.evaluation.feasibility import evaluate_commands, feasible_range
from multigait_control.policy_core import load_policy
from multigait_control.untrained import write_policy


def test_evaluation_runs_and_measures(tmp_path):
    p = load_policy(write_policy(tmp_path / "trot.pt", "trot"), gait="trot")
    cmds = np.array([0.0, 0.5, 1.0])
    r = evaluate_commands(p.module, "trot", 1.2, cmds, duration=2.0, nthread=1)
    assert r["command"] == [0.0, 0.5, 1.0]
    for key in ("failure_rate", "tracking_rmse", "contact_error", "cot"):
        assert len(r[key]) == 3 and np.all(np.isfinite(r[key])), key
    # An untrained policy stands roughly still: its tracking error grows with the command.
    assert r["tracking_rmse"][2] > r["tracking_rmse"][0] + 0.5
    # Standing on four feet against a trot schedule: about half the contacts are wrong.
    assert 0.3 < np.mean(r["contact_error"]) < 0.7


def test_feasible_range_is_longest_passing_run():
    r = {"command": [0.0, 0.1, 0.2, 0.3, 0.4, 0.5], "failure_rate": [0, 0, 0, 0, 0, 1],
         "tracking_rmse": [0.5, 0.1, 0.1, 0.1, 0.5, 0.1], "contact_error": [0.1] * 6}
    assert feasible_range(r) == (0.1, 0.3)
    r["failure_rate"] = [1] * 6
    assert feasible_range(r) is None
