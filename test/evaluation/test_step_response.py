"""From standstill, a step command inside a policy's feasible range reaches 90 % of it within 3 s
(issue 8, item 6) and then holds at least 80 % of it (item 4, the feasibility map's speed
criterion); ROS-free 1 kHz core, the policy's trained joint dynamics."""

import pytest
from conftest import REPO

from multigait_control.core.policy_file import load_policy, trained_joint_dynamics
from multigait_control.evaluation.power import rise_time, run_policy


# The 0.8 Hz walk at 0.4 m/s is the case the walk committed until 2026-12-22 failed (it never
# reached 90 % and ran 75 % of the command, marching in place; results/step_response_walk.txt).
@pytest.mark.parametrize("gait, frequency, speed", [("walk", 0.8, 0.4), ("walk", 1.6, 0.3), ("trot", 2.4, 1.0),
                                                    ("gallop", 3.2, 2.0)])
def test_step_command_from_standstill_reaches_90_percent_within_3_s(gait, frequency, speed):
    path = REPO / "policies" / f"{gait}.pt"
    if not path.exists():
        pytest.skip(f"{path} not trained yet")
    policy = load_policy(path, gait=gait)
    if "joint_dynamics" not in policy.metadata:
        pytest.skip("a first-recipe policy (damped joints): the step-response target is the retrained ones'")
    run = run_policy(policy, gait, frequency, speed, 6.0, trained_joint_dynamics(policy.metadata))
    assert not run["fell"]
    t90 = rise_time(run["t"], run["v"], speed)
    assert t90 <= 3.0, t90
    held = run["v"][run["t"] > 3.0].mean()  # 3 s: 2.4 strides of the slowest gait, 0.8 Hz
    assert held >= 0.8 * speed, held


def test_random_command_steps_on_the_core_are_survived_with_the_slew():
    """Two minutes of the soak's random steps through the FSM, slewed at 1 m/s^2: no fall."""
    from multigait_control.evaluation.command_steps import run

    if not all((REPO / "policies" / f"{g}.pt").exists() for g in ("walk", "trot", "gallop")):
        pytest.skip("no trained policies")
    res = run(2.0, seed=0, accel=1.0, policies=str(REPO / "policies"))
    assert res["commands"] >= 12
    assert res["falls"] == 0, res["fall_log"]
