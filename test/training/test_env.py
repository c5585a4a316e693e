"""training.env.GaitEnv: step shapes, reward terms, randomisation, resampling and body contact."""

import dataclasses

import numpy as np
import pytest
import torch
from train_testutil import small_env

from multigait_control.training.env import EnvConfig, GaitEnv
from multigait_control.training.rewards import TERMS


def test_env_step_shapes_and_reward_terms():
    env = small_env()
    obs = env.get_observations()
    assert obs["policy"].shape == (16, 53) and obs["history"].shape == (16, 750)
    logs = {}
    for _ in range(30):
        obs, rew, done, extras = env.step(torch.zeros(16, 12))
        logs.update(extras["log"])
        assert torch.isfinite(rew).all()
        assert (rew > 0).all()  # every kernel term is positive
    assert "time_outs" in extras
    assert "/metrics/vel_error" in logs
    assert {"/metrics/speed_ratio_low", "/metrics/speed_ratio_high"} <= logs.keys()
    # the raw errors behind every kernel, for experiments/reward_kernels.py
    errors = extras["eval"]["errors"]
    assert set(errors) == set(TERMS) and all(np.shape(errors[k]) == (16,) for k in TERMS)
    assert np.all(errors["swing"] >= 0.0) and np.all(np.isfinite(errors["energy"]))


def test_rewards_are_all_logged():
    env = small_env(episode_length_s=0.1)
    seen = set()
    for _ in range(10):
        _, _, _, ex = env.step(torch.zeros(16, 12))
        seen |= {k.split("/")[-1] for k in ex["log"] if k.startswith("/reward/")}
    assert seen == set(TERMS)


def test_randomisation_changes_models():
    env = small_env()
    params = env.model_params
    assert params.shape == (2, 4)
    assert np.all((params[:, 0] >= -2) & (params[:, 0] <= 4))
    assert np.all((params[:, 1] >= 0.3) & (params[:, 1] <= 1.7))
    fixed = dataclasses.replace(env.cfg, randomize=False)
    env2 = GaitEnv(fixed)
    np.testing.assert_array_equal(env2.model_params, [[0, 1, 1, 1]] * 2)


def test_each_env_has_its_own_randomised_model_by_default():
    env = GaitEnv(EnvConfig(gait="trot", num_envs=6, nthread=1, terrain_levels=2, tile_size=4.0))
    assert len(env.models) == 6 and list(env.model_of_env) == list(range(6))
    before = env.model_params.copy()
    env.reset_idx(np.array([2]))
    changed = np.any(env.model_params != before, axis=1)
    assert changed[2] and not changed[[0, 1, 3, 4, 5]].any()  # nobody else's dynamics moved
    m = env.models[2]
    assert m.geom_friction[0, 0] == env.model_params[2, 1]


def test_command_resampling_changes_commands_within_episodes_only_when_asked():
    steps = 5  # 0.1 s at 50 Hz
    for resample, expect_change in ((0.0, False), (0.1, True)):
        env = small_env(command_resample_s=resample, zero_command_prob=0.0)
        before = env.command.copy()
        for t in range(steps):
            env.step(torch.zeros(16, 12))
            running = env.episode_length_buf.numpy() == t + 1  # no reset since the start
            if t < steps - 1:
                assert np.array_equal(env.command[running], before[running]), "changed before its time"
        kept = env.episode_length_buf.numpy() == steps
        assert kept.sum() >= 8
        changed = np.any(env.command[kept] != before[kept], axis=1)
        assert changed.all() if expect_change else not changed.any()
        assert np.all(env.command[:, 0] <= env.vx_max + 1e-12) and np.all(env.command[:, 0] >= env.cfg.vx_range[0])
        assert np.all(np.abs(env.command[:, 2]) <= max(abs(v) for v in env.cfg.yaw_range) + 1e-12)
        obs = env.get_observations()["policy"]
        assert obs.shape == (16, 53)


def test_frequency_resampling_changes_the_gait_period_without_a_phase_jump():
    steps = 5
    env = small_env(command_resample_s=0.1, frequency_resample=True, zero_command_prob=0.0)
    before = env.phase.period.copy()
    clock = env.phase.clock.copy()
    for _ in range(steps):
        env.step(torch.zeros(16, 12))
    kept = env.episode_length_buf.numpy() == steps
    assert kept.sum() >= 8
    period = env.phase.period[kept]
    assert np.all(period[:, 0] != before[kept, 0]) and np.all(period == period[:, :1])  # one period per env
    lo, hi = env.cfg.freq_range
    assert np.all((1.0 / period >= lo - 1e-9) & (1.0 / period <= hi + 1e-9))
    np.testing.assert_array_equal(env.theta[kept, 8:12], period)
    # the change came after the 5th step's clock advance, and kept the clock (no phase jump)
    dt = env.cfg.control_dt
    expect = np.mod(clock[kept] + steps * dt / before[kept], 1.0)
    np.testing.assert_allclose(env.phase.clock[kept], expect, atol=1e-9)
    env = small_env(command_resample_s=0.1, zero_command_prob=0.0)  # commands only, by default
    before = env.phase.period.copy()
    for _ in range(steps):
        env.step(torch.zeros(16, 12))
    kept = env.episode_length_buf.numpy() == steps
    np.testing.assert_array_equal(env.phase.period[kept], before[kept])


@pytest.mark.parametrize("terminate", [False, True])
def test_a_robot_folding_onto_its_knees_is_seen_and_can_end_the_episode(terminate):
    """Folding the legs lays the thighs on the ground: the step reports it, and with
    terminate_on_body_contact the episode ends there as a fall; a standing robot neither."""
    from multigait_msgs_py import robot

    env = GaitEnv(EnvConfig(num_envs=2, nthread=1, curriculum=False, randomize=False, projectile_rate=0.0,
                            init_noise=0.0, terminate_on_body_contact=terminate))
    env.reset_idx(np.arange(2), first=True)
    fold = (np.array([0.9, 0.9, 0.9, 0.9]) - robot.DEFAULT_JOINT_POS[1::3]) / 0.25
    act = torch.zeros(2, 12)
    act[0, 1::3] = torch.as_tensor(fold, dtype=torch.float32)
    act[0, 2::3] = (-2.6 + 1.5) / 0.25
    seen = np.zeros(2, bool)
    fell = np.zeros(2, bool)
    for _ in range(40):
        _, _, _, extras = env.step(act)
        seen |= extras["eval"]["body_contact"]
        fell |= extras["eval"]["fell"]
        if seen[0]:
            break
    assert seen[0] and not seen[1]
    assert fell[0] == terminate and not fell[1]
    assert "/metrics/body_contact" in extras["log"]


def test_velocity_filter_scores_the_low_passed_velocity_and_restarts_at_reset():
    from multigait_control.training import rewards as R

    env = small_env(reward=R.RewardConfig(velocity_filter_periods=1.0))
    plain = small_env()
    for _ in range(10):
        _, _, _, extras = env.step(torch.zeros(16, 12))
        _, _, _, ref = plain.step(torch.zeros(16, 12))
    v = env.vel_filtered
    expect = R.velocity_error(env.command, v, v[:, 2], env.cfg.reward.yaw_weight)
    np.testing.assert_allclose(extras["eval"]["errors"]["velocity"], expect)
    # the same robots unfiltered score their instantaneous velocity, which differs
    assert not np.allclose(ref["eval"]["errors"]["velocity"], expect)
    env.reset_idx(np.array([0, 3]))
    assert np.all(env.vel_filtered[[0, 3]] == 0.0) and np.any(env.vel_filtered[1] != 0.0)
