"""Checks on the committed trained policies; skipped until policies/<gait>.pt exist."""

import json
from pathlib import Path

import pytest

from multigait_control.core.policy_file import load_policy

REPO = Path(__file__).resolve().parents[2]
GAITS = ("walk", "trot", "gallop")


def trained(gait):
    p = REPO / "policies" / f"{gait}.pt"
    if not p.exists():
        pytest.skip(f"{p} not trained yet")
    return p


@pytest.mark.parametrize("gait", GAITS)
def test_policy_carries_its_training_record(gait):
    p = load_policy(trained(gait), gait=gait)
    assert not p.metadata.get("untrained")
    t = p.metadata["training"]
    assert t["steps"] > 0 and t["wall_time_s"] > 0 and t["seed"] is not None and t["commits"]
    rec = json.loads((REPO / "policies" / f"{gait}_record.json").read_text())
    assert rec["steps"] == t["steps"]


@pytest.mark.ros
@pytest.mark.parametrize("gait, speed, freq", [("walk", 0.15, 1.6), ("trot", 0.4, 2.4), ("gallop", 1.5, 3.2)])
def test_sim_to_sim_short(gait, speed, freq):
    """The ROS stack at 1 kHz physics against the batched evaluation, 8 s, at a speed inside each
    policy's measured feasible range where it tracks its command (results/feasibility_<gait>.json;
    the trot 2.4 Hz overshoots by about 30 % from 0.5 m/s, where 8 s of two overshooting runs
    differ by up to 0.053 m/s; the full check is 20 s at three speeds per frequency:
    python -m multigait_control.evaluation.sim2sim, results/sim2sim_<gait>.json)."""
    trained(gait)
    from multigait_control.evaluation.sim2sim import check

    r = check(gait, speed, freq, duration=8.0)
    assert not r["fell"], r
    assert r["difference"] <= r["tolerance"], r
