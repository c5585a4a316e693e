"""The stack stands still at a zero command and walks off again (evaluation.standstill, 1 kHz core)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from multigait_control.core.paths import policy_dir
from multigait_control.core.policy_file import PolicyConfig, load_policy_dir
from multigait_control.core.policy_runner import PolicyRunner
from multigait_control.core.selection import fixed_select
from multigait_control.evaluation import standstill
from multigait_msgs_py import robot


@pytest.fixture(scope="module")
def policies():
    return load_policy_dir(policy_dir())


def test_walk_stands_at_zero_and_restarts_within_a_second(policies):
    # issue 29's target: mean |v| at most 0.03 m/s over 10 s at a zero command
    stand = standstill.run(policies, "walk", 0.8, 0.3, PolicyConfig(), hold_s=10.0, restart_s=2.0)
    assert not stand["fell"]
    assert stand["standing_share"] > 0.9
    assert stand["drift_after_walk"] <= 0.03
    assert stand["restart_s"] is not None and stand["restart_s"] <= 1.0
    assert stand["speed_walking"] > 0.2
    # Without the stand mode the committed walk drifts on at a zero command: the check above
    # measures the stack's stand, not a policy that happens to stand.
    alone = standstill.run(policies, "walk", 0.8, 0.3, replace(PolicyConfig(), stand_after_s=0.0),
                           hold_s=3.0, restart_s=0.5)
    assert alone["drift_after_walk"] > 2 * stand["drift_after_walk"]


def test_runner_fades_into_the_stance_and_freezes_the_phase(policies):
    cfg = PolicyConfig()
    runner = PolicyRunner(policies, cfg)
    gait = fixed_select("walk", 0.8)
    q, qd, quat, w = robot.DEFAULT_JOINT_POS.copy(), np.zeros(12), np.array([1.0, 0, 0, 0]), np.zeros(3)
    walking = [runner.tick(q, qd, quat, w, np.array([0.3, 0, 0]), gait) for _ in range(40)]
    assert not any(r.standing for r in walking)
    n_still = int(round(cfg.stand_after_s / cfg.control_dt))
    n_blend = int(round(cfg.stand_blend_s / cfg.control_dt))
    still = [runner.tick(q, qd, quat, w, np.zeros(3), gait) for _ in range(n_still + n_blend + 5)]
    stands_from = n_still - 1 + n_blend - 1  # the fade's first tick is the n_still-th still one
    assert not any(r.standing for r in still[:stands_from]) and all(r.standing for r in still[stands_from:])
    np.testing.assert_allclose(still[stands_from].target, robot.DEFAULT_JOINT_POS)
    # the phase runs through the fade and stops once standing
    assert not np.allclose(still[stands_from - 1].phase, still[stands_from - 2].phase)
    np.testing.assert_allclose(still[-1].phase, still[stands_from + 1].phase)  # a result shows the phase it ran on
    # no jump: a fade tick moves the targets no more than a walking tick plus its share of the fade
    walk_step = max(np.abs(b.target - a.target).max() for a, b in zip(walking[25:], walking[26:]))
    fade = still[n_still - 2:stands_from + 1]
    fade_step = max(np.abs(b.target - a.target).max() for a, b in zip(fade, fade[1:]))
    assert fade_step <= walk_step + np.abs(robot.DEFAULT_JOINT_POS - fade[0].target).max() / n_blend + 1e-9
    back = runner.tick(q, qd, quat, w, np.array([0.3, 0, 0]), gait)
    assert not back.standing
    np.testing.assert_allclose(back.phase, still[-1].phase)  # resumed where it stopped
    # the start ramp from the stance: the first target moves a ramp step's share at most
    n_ramp = int(round(cfg.start_ramp_s / cfg.control_dt))
    assert np.abs(back.target - robot.DEFAULT_JOINT_POS).max() < 2.0 / n_ramp
