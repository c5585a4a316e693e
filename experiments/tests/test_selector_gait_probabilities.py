"""experiments.selector_gait_probabilities: the action it feeds back, and a held-command run."""

import numpy as np
import torch

from experiments import selector_gait_probabilities as S
from multigait_control.core.paths import REPO
from multigait_control.core.selector_observation import frequency_of


def test_to_action_is_the_arg_max_gait_at_its_own_frequency():
    out = torch.tensor([[0.0, 2.0, 1.0, 1.2, 1.8, 3.0], [5.0, 0.0, 0.0, 0.8, 2.4, 2.0]])
    a = S.to_action(out).numpy()
    assert a[:, 0].tolist() == [1.0, 0.0]
    assert np.allclose(frequency_of(a[:, 0].astype(int), a[:, 1]), [1.8, 0.8])


def test_held_commands_stay_held_and_probabilities_sum_to_one():
    env = S.held_env(np.array([0.2, 1.5]), seed=1)
    for _ in range(3):
        env.step(torch.tensor([[0.0, 0.0], [2.0, 0.0]]))
    assert np.allclose(env.base_command[:, 0], [0.2, 1.5])
    rows = S.measure(str(REPO / "policies" / "selector.pt"), commands=(0.2,), repeats=1, steps=1)
    assert abs(sum(rows[0]["p"].values()) - 1.0) < 1e-3 and abs(sum(rows[0]["argmax_share"].values()) - 1.0) < 1e-6
