"""Inputs added to a trained network: the critic's reward state and the actor's gait frequency, seen and widened."""

import numpy as np
import pytest
import torch
from train_testutil import one_update, small_env

from multigait_control.training.config import build, load_config
from multigait_msgs_py.gait_table import THETA_PERIOD


def test_with_the_velocity_filter_the_critic_sees_the_filters_state():
    from multigait_control.training import rewards as R
    from multigait_control.training.critic_layout import PRIVILEGED_DIM, REWARD_STATE_DIM

    plain, env = small_env(), small_env(reward=R.RewardConfig(velocity_filter_periods=1.0))
    for _ in range(5):
        obs, *_ = env.step(torch.zeros(16, 12))
    assert plain.get_observations()["critic"].shape[-1] == 53 + PRIVILEGED_DIM  # as the committed policies
    assert obs["critic"].shape[-1] == 53 + PRIVILEGED_DIM + REWARD_STATE_DIM
    np.testing.assert_allclose(obs["critic"][:, -REWARD_STATE_DIM:].numpy(), env.vel_filtered, rtol=1e-6, atol=1e-7)
    assert np.any(env.vel_filtered != 0.0)


def test_a_critic_trained_without_the_reward_state_is_widened_and_values_as_before():
    from multigait_control.training import rewards as R
    from multigait_control.training.model import widen_critic_inputs

    cfg = load_config("trot", None, ["runner.num_steps_per_env=4", "model.encoder_bf16=false"])
    old_env = small_env()
    old = build(cfg, old_env)
    one_update(old, old_env)  # Adam moments and a moved normaliser, as in a real checkpoint
    state = old.save()
    env = small_env(reward=R.RewardConfig(velocity_filter_periods=1.0))
    new = build(load_config("trot", None, ["runner.num_steps_per_env=4", "model.encoder_bf16=false"]), env)
    n_in = new.critic.state_dict()["mlp.0.weight"].shape[1]
    assert widen_critic_inputs(state, n_in) == 3 and widen_critic_inputs(state, n_in) == 0
    new.load(state, None, strict=True)
    obs = env.get_observations()
    narrow = obs.clone()
    narrow["critic"] = obs["critic"][:, :-3]
    old.critic.eval(), new.critic.eval()
    with torch.no_grad():
        torch.testing.assert_close(new.critic(obs), old.critic(narrow))
    one_update(new, env)  # the widened optimiser state steps
    with pytest.raises(ValueError, match="more than"):
        widen_critic_inputs(new.save(), n_in - 1)


def test_with_the_frequency_input_the_actor_and_the_critic_see_the_gait_frequency():
    from multigait_control.core.observation import ObservationConfig
    from multigait_control.training import rewards as R

    env = small_env(obs=ObservationConfig(frequency_input=True), reward=R.RewardConfig(velocity_filter_periods=1.0))
    for _ in range(3):
        obs, *_ = env.step(torch.zeros(16, 12))
    freq = 1.0 / env.theta[:, THETA_PERIOD]
    assert obs["policy"].shape[-1] == 54 and obs["history"].shape[-1] == 750
    np.testing.assert_allclose(obs["policy"][:, 53].numpy(), freq, rtol=1e-6)
    np.testing.assert_allclose(obs["critic"][:, -1].numpy(), freq, rtol=1e-6)  # after the filter's state
    np.testing.assert_allclose(obs["critic"][:, -4:-1].numpy(), env.vel_filtered, rtol=1e-6, atol=1e-7)
    assert len(np.unique(np.round(freq, 6))) > 1  # drawn per environment over freq_range


def test_an_actor_trained_without_the_frequency_is_widened_and_acts_as_before():
    from multigait_control.core.observation import ObservationConfig
    from multigait_control.training.model import widen_actor_inputs, widen_critic_inputs

    cfg = ["runner.num_steps_per_env=4", "model.encoder_bf16=false"]
    old_env = small_env()
    old = build(load_config("trot", None, cfg), old_env)
    one_update(old, old_env)
    state = old.save()
    obs_cfg = ObservationConfig(frequency_input=True)
    env = small_env(obs=obs_cfg)
    new = build(load_config("trot", None, cfg), env)
    assert widen_actor_inputs(state, obs_cfg.policy_dim, obs_cfg.obs_dim, [1.8], [0.12]) == 1
    assert widen_critic_inputs(state, new.critic.state_dict()["mlp.0.weight"].shape[1]) == 1
    new.load(state, None, strict=True)
    norm = new.actor.state_dict()["obs_normalizer._mean"]
    assert norm.shape[1] == 54 + 750 and float(norm[0, 53]) == pytest.approx(1.8)
    obs = env.get_observations()
    narrow = obs.clone()
    narrow["policy"] = obs["policy"][:, :53]
    old.actor.eval(), new.actor.eval()
    with torch.no_grad():
        torch.testing.assert_close(new.actor(obs), old.actor(narrow))
    one_update(new, env)
    with pytest.raises(ValueError, match="more than"):
        widen_actor_inputs(new.save(), 53, 803)
