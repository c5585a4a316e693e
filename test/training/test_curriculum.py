"""The command curriculum's pooling of finished episodes."""

import numpy as np
import pytest
from train_testutil import small_env


def test_command_curriculum_pools_finished_episodes_across_steps():
    env = small_env(command_curriculum=True, command_curriculum_start=0.5, command_curriculum_episodes=4,
                    command_curriculum_error=0.3)
    top = env.vx_max
    for _ in range(3):  # one episode ends per step, as after falls and resets have spread them
        env._command_curriculum(np.array([0.1]))
    assert env.vx_max == top
    env._command_curriculum(np.array([0.1]))
    assert env.vx_max == pytest.approx(top + 0.1)
    env._command_curriculum(np.array([0.5, 0.5, 0.1, 0.1]))  # pooled mean 0.3: not under the threshold
    assert env.vx_max == pytest.approx(top + 0.1)


def test_command_curriculum_first_recipes_rule_needs_eight_endings_in_one_step():
    env = small_env(command_curriculum=True, command_curriculum_start=0.5, command_curriculum_episodes=0)
    top = env.vx_max
    for _ in range(20):
        env._command_curriculum(np.array([0.1]))
    assert env.vx_max == top
    env._command_curriculum(np.full(8, 0.1))
    assert env.vx_max == pytest.approx(top + 0.1)
