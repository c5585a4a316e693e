"""evaluation.handoff: gait switches at points of a stride, on the ROS-free core."""

import math

import numpy as np
import pytest
from conftest import REPO

from multigait_control.core.policy_file import load_policy, load_policy_dir
from multigait_control.evaluation.handoff import roll_pitch_deg, run

KNEE_FREE_WALK = REPO / "test/data/walk_knee_free.pt"  # falls at a one-hot trot-to-walk handoff


def test_roll_and_pitch_of_hand_made_rotations():
    h = math.radians(10.0) / 2
    assert roll_pitch_deg([math.cos(h), math.sin(h), 0, 0]) == pytest.approx((10.0, 0.0))
    assert roll_pitch_deg([math.cos(h), 0, math.sin(h), 0]) == pytest.approx((0.0, 10.0))  # nose down
    assert roll_pitch_deg([1, 0, 0, 0]) == pytest.approx((0.0, 0.0))


def test_trot_to_walk_handoff_jumps_the_targets_and_a_cross_fade_smooths_them():
    pols = load_policy_dir(REPO / "policies", gaits=("walk", "trot"))
    common = dict(from_gait="trot", from_hz=1.2, to_gait="walk", to_hz=0.8, speeds=[0.3], switch_at=3.0,
                  points=2, after_s=2.5, accel=1.0, trace=False)
    hard = run(pols, **common, blend_s=0.0)["speeds"]["0.3"]  # the paper's one-hot switch
    soft = run(pols, **common)["speeds"]["0.3"]  # the runner's default cross-fade, 0.3 s
    assert hard["handoffs"] == 2 == soft["handoffs"] and soft["falls"] == 0
    for h, s in zip(hard["runs"], soft["runs"]):
        # a one-hot switch moves a target several times a normal tick's step at once
        assert h["target_jump_rad"] > 2.0 * h["target_step_before_rad"]
        assert s["target_jump_rad"] < 0.5 * h["target_jump_rad"]
        assert 0.2 < s["joint_velocity_ratio"] < 5.0 and s["mean_speed_after"] > 0.1
    starts = [r["switch_t"] for r in soft["runs"]]
    assert np.allclose(starts, [3.0, 3.0 + 0.5 / 1.2], atol=1e-3)  # half a trot stride apart


@pytest.mark.skipif(not KNEE_FREE_WALK.exists(), reason="test/data/walk_knee_free.pt is missing")
def test_a_handoff_that_falls_is_timed_and_traced():
    pols = load_policy_dir(REPO / "policies", gaits=("walk", "trot"))
    pols["walk"] = load_policy(KNEE_FREE_WALK, gait="walk")
    res = run(pols, "trot", 1.2, "walk", 0.8, [0.3], switch_at=3.0, points=1, after_s=3.0, accel=1.0, trace=True,
              blend_s=0.0)
    r = res["speeds"]["0.3"]["runs"][0]
    assert res["speeds"]["0.3"]["falls"] == 1 and 0.5 < r["fell_after_s"] < 3.0
    assert r["joint_velocity_ratio"] is None  # it did not stand for two seconds
    last = r["trace"][-1]
    assert last["tilt_deg"] > 60.0 or last["height"] < 0.15
    assert r["trace"][-1]["t_after"] == pytest.approx(r["fell_after_s"], abs=0.011)
