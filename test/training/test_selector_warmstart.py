"""The selector's FSM warm start: teacher actions, returns, and the fits on hand-made data."""

import numpy as np
import torch

from multigait_control.core.selector_observation import frequency_of
from multigait_control.training.selector_model import make_actor
from multigait_control.training.selector_warmstart import WarmStartConfig, discounted_returns, fit_actor, fsm_actions
from multigait_msgs_py.gait_table import FSM_TABLE, GAIT_NAMES


def test_fsm_actions_decode_to_table_5():
    speeds = np.array([(b.low + b.high) / 2 for b in FSM_TABLE])
    a = fsm_actions(speeds)
    for band, (g, u) in zip(FSM_TABLE, a):
        assert GAIT_NAMES[int(g)] == band.gait
        assert frequency_of(np.array([int(g)]), np.array([u]))[0] == np.float64(band.frequency)
    assert np.array_equal(fsm_actions(-speeds), a)  # Table 5 reads |v_x|


def test_discounted_returns_by_hand():
    r = np.array([[1.0, 1.0], [1.0, 1.0], [1.0, 1.0]])
    terminal = np.array([[False, False], [False, True], [False, False]])
    got = discounted_returns(r, terminal, bootstrap=np.array([10.0, 10.0]), gamma=0.5)
    # env 0, from the end: 1 + .5 * 10 = 6, 1 + .5 * 6 = 4, 1 + .5 * 4 = 3; env 1 falls at
    # t = 1 (its return there is its reward, 1; then 1 + .5 * 1 = 1.5), and t = 2 begins a new
    # episode: 1 + .5 * 10 = 6
    assert np.allclose(got[:, 0], [3.0, 4.0, 6.0])
    assert np.allclose(got[:, 1], [1.5, 1.0, 6.0])


def test_fit_actor_learns_a_command_threshold():
    torch.manual_seed(0)
    dim = 8
    actor = make_actor(dim, hidden_dims=(32, 32))
    x = torch.rand(2000, dim)
    # the teacher: gait by the first input's thirds, u = the second input scaled to [-1, 1]
    gait = (x[:, 0] * 3).floor().clamp(max=2)
    action = torch.stack([gait, 2 * x[:, 1] - 1], 1)
    got = fit_actor(actor, x, action, WarmStartConfig(epochs=40, batch_size=256, label_smoothing=0.1),
                    torch.Generator().manual_seed(0))
    assert got["actor_accuracy"] > 0.95
    with torch.no_grad():
        out = actor.mlp(actor.obs_normalizer(x))
    # smoothing holds the teacher's probability near 1 - 0.1 * 2/3 away from the thresholds,
    # so that PPO still draws the other gaits
    inner = (torch.remainder(x[:, 0] * 3, 1.0) - 0.5).abs() < 0.3
    p = torch.softmax(out[:, :3], 1).gather(1, gait.long()[:, None])[:, 0]
    assert 0.75 < float(p[inner].mean()) < 0.96
    mean = out[:, 3:].gather(1, gait.long()[:, None])[:, 0]
    assert torch.mean((mean - action[:, 1]) ** 2) < 0.02
