"""Helpers of the training tests: a small GaitEnv, one PPO update."""

import torch

from multigait_control.training.env import EnvConfig, GaitEnv
from multigait_control.training.runner import rollout


def small_env(**kw):
    cfg = EnvConfig(gait="trot", num_envs=16, num_models=2, nthread=1, terrain_levels=2, tile_size=4.0, **kw)
    return GaitEnv(cfg)


def one_update(alg, env, steps=4):
    """One rollout of ``steps`` control steps and one PPO update; returns the losses."""
    rollout(env, alg, env.get_observations(), steps, torch.get_num_threads())
    return alg.update()
