"""From standstill, a step command inside a policy's feasible range reaches 90 % of it within 3 s
(issue 8, item 6) and then holds at least 80 % of it (item 4, the feasibility map's speed
criterion); ROS-free 1 kHz core, the policy's trained joint dynamics."""

import pytest
from conftest import REPO

from multigait_control.core.policy_file import load_policy
from multigait_control.evaluation.step_response import commands_in, missed, respond


def test_commands_cover_the_feasible_range_on_the_step_grid_from_the_lowest_command():
    assert commands_in((0.0, 0.7), 0.1, 0.1) == [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]
    assert commands_in((1.5, 2.0), 0.1, 0.1) == [1.5, 1.6, 1.7, 1.8, 1.9, 2.0]
    assert commands_in((0.25, 0.55), 0.1, 0.1) == [0.3, 0.4, 0.5]
    assert commands_in((0.0, 0.05), 0.1, 0.1) == [] and commands_in(None, 0.1, 0.1) == []


def test_missed_are_the_commands_slower_than_3_s_never_reached_or_fallen():
    row = {"t90_s": 1.0, "fell": False, "held": 0.3, "held_ratio": 1.0}
    rows = [{**row, "command": 0.1}, {**row, "command": 0.2, "t90_s": 3.2}, {**row, "command": 0.3, "t90_s": None},
            {**row, "command": 0.4, "fell": True}, {**row, "command": 0.5, "t90_s": 3.0}]
    assert missed(rows) == [0.2, 0.3, 0.4]


# The 0.8 Hz walk at 0.4 m/s is where a walk that marches in place fails (recipe 3's never reached
# 90 % and ran 75 % of the command; docs/experiments/2026-12-17-pd-rate-sim2sim-step-response.md).
@pytest.mark.parametrize("gait, frequency, speed", [("walk", 0.8, 0.4), ("walk", 1.6, 0.3), ("trot", 2.4, 1.0),
                                                    ("gallop", 3.2, 2.0)])
def test_step_command_from_standstill_reaches_90_percent_within_3_s(gait, frequency, speed):
    path = REPO / "policies" / f"{gait}.pt"
    if not path.exists():
        pytest.skip(f"{path} not trained yet")
    policy = load_policy(path, gait=gait)
    if "joint_dynamics" not in policy.metadata:
        pytest.skip("a first-recipe policy (damped joints): the step-response target is the retrained ones'")
    r = respond(policy, gait, frequency, speed, 6.0)
    assert not missed([r]), r
    assert r["held_ratio"] >= 0.8, r


def test_random_command_steps_on_the_core_are_survived_with_the_slew():
    """Two minutes of the soak's random steps through the FSM, slewed at 1 m/s^2: no fall."""
    from multigait_control.evaluation.command_steps import run

    if not all((REPO / "policies" / f"{g}.pt").exists() for g in ("walk", "trot", "gallop")):
        pytest.skip("no trained policies")
    res = run(2.0, seed=0, accel=1.0, policies=str(REPO / "policies"))
    assert res["commands"] >= 12
    assert res["falls"] == 0, res["fall_log"]
