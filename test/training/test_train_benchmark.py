"""The training benchmark's arithmetic count against a hand count of Table 1's network."""

from multigait_control.training.config import build, load_config
from multigait_control.training.env import EnvConfig, GaitEnv
from multigait_control.training.train_benchmark import linear_macs, update_flop


def test_update_flop_counts_table_1_network_by_hand():
    env = GaitEnv(EnvConfig(gait="trot", num_envs=8, num_models=1, nthread=1, terrain_levels=2, tile_size=4.0))
    alg = build(load_config("trot", None, ["runner.num_steps_per_env=4"]), env)
    encoder = 750 * 512 + 512 * 128 + 128 * 35  # history -> [z mean, z logvar, v_hat]
    backbone = (16 + 3 + 53) * 256 + 256 * 128 + 128 * 12
    critic = 65 * 256 + 256 * 128 + 128 * 1
    decoder = 19 * 128 + 128 * 64 + 64 * 30
    assert linear_macs(alg._raw_actor.encoder) == encoder and linear_macs(alg._raw_critic) == critic
    n = 6144
    # backward = weight gradient + input gradient, except the first layers of the encoder and
    # the critic, whose inputs (the normalised observations) need no gradient
    enc_train = 3 * encoder - 750 * 512
    ppo = enc_train + 3 * backbone + 3 * critic - 65 * 256
    hand = 2 * (3 * n * ppo + 1 * n * (enc_train + 3 * decoder) + 2 * (n // 6) * (encoder + backbone))
    assert update_flop(alg, n) == hand  # 3 PPO epochs, 1 estimator epoch (the defaults)
    mirrored = build(load_config("trot", None, ["runner.num_steps_per_env=4", "ppo.symmetry=augment"]), env)
    assert update_flop(mirrored, n) - hand == 2 * 3 * n * ppo


def test_update_flop_equals_what_torch_counts_in_a_real_update():
    """torch's own FLOP counter over one EstimatorPPO.update (plain and mirrored) agrees with
    update_flop to the operation: the count leaves nothing out and counts nothing twice."""
    from torch.utils.flop_counter import FlopCounterMode

    from multigait_control.training.runner import rollout

    env = GaitEnv(EnvConfig(gait="trot", num_envs=8, num_models=1, nthread=1, terrain_levels=2, tile_size=4.0))
    for extra in ([], ["ppo.symmetry=augment"]):
        alg = build(load_config("trot", None, ["runner.num_steps_per_env=12", *extra]), env)
        rollout(env, alg, env.get_observations(), 12, 1)
        with FlopCounterMode(display=False) as counter:
            alg.update()
        assert counter.get_total_flops() == update_flop(alg, 8 * 12), extra
