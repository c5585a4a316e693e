"""The training benchmark's arithmetic count against a hand count of Table 1's network."""

from multigait_control.training.benchmark import linear_macs, update_flop
from multigait_control.training.config import build, load_config
from multigait_control.training.env import EnvConfig, GaitEnv


def test_update_flop_counts_table_1_network_by_hand():
    env = GaitEnv(EnvConfig(gait="trot", num_envs=8, num_models=1, nthread=1, terrain_levels=2, tile_size=4.0))
    alg = build(load_config("trot", None, ["runner.num_steps_per_env=4"]), env)
    encoder = 750 * 512 + 512 * 128 + 128 * 35  # history -> [z mean, z logvar, v_hat]
    backbone = (16 + 3 + 53) * 256 + 256 * 128 + 128 * 12
    critic = 65 * 256 + 256 * 128 + 128 * 1
    decoder = 19 * 128 + 128 * 64 + 64 * 30
    assert linear_macs(alg._raw_actor.encoder) == encoder and linear_macs(alg._raw_critic) == critic
    n = 6144
    hand = 2 * (3 * 3 * n * (encoder + backbone + critic) + 3 * 1 * n * (encoder + decoder)
                + 2 * (n // 6) * (encoder + backbone))
    assert update_flop(alg, n) == hand  # 3 PPO epochs, 1 estimator epoch (the defaults)
    mirrored = build(load_config("trot", None, ["runner.num_steps_per_env=4", "ppo.symmetry=augment"]), env)
    assert update_flop(mirrored, n) - hand == 2 * 3 * 3 * n * (encoder + backbone + critic)
